within NussbaumPID;
package Examples "Closed loops of the project's scenarios"
  annotation (Documentation(info="<html>
<p>Each example closes the loop reference &rarr; controller &rarr; arm &rarr; controller
with the values of one scenario file of the fmu-ctrl repository:</p>
<ul>
<li><code>Paper</code>: scenarios/paper.json, the paper's section IV (kappa = I);</li>
<li><code>PaperKappaNeg</code>: scenarios/paper_kappa_neg.json, kappa = -I, the controller unchanged;</li>
<li><code>ThreeLink</code>: scenarios/three_link.json, the same controller on the three-link arm.</li>
</ul>
<p>The tests of the repository (tests/modelica/test_modelica_library.py) simulate each over
20 s and compare q(t) with <code>fmu-ctrl simulate</code> of the scenario
(docs/modelica.md gives the figures).</p>
</html>"));
end Examples;
