within;
package NussbaumPID "Nussbaum-function PID control of planar robot arms (the fmu-ctrl models in Modelica)"
  annotation (
    version="0.1.0",
    Documentation(info="<html>
<p>The models of the fmu-ctrl project written in Modelica: the built-in planar
arms of its plant FMUs, the Nussbaum-function PID of Rahimi Nohooji and Voos
with its RBF network and adaptive laws, the sinusoid reference, and the closed
loops of the project's scenarios.</p>
<ul>
<li><b>Arms</b>: <code>TwoLinkArm</code> and <code>ThreeLinkArm</code> (and the general
<code>NLinkArm</code>), M(q) qdd + C(q, qd) qd + G(q) = sat(kappa u, tau_max) - b qd - fc tanh(qd/vs),
the equations of plant_fmu/src/two_link_arm.c and nlink_arm.c;</li>
<li><b>Controllers</b>: <code>NussbaumPIDController</code>,
u = -(k_delta + kappa_delta) N(zeta) Psi, the continuous law of fmu_ctrl/controller.py;</li>
<li><b>Sources</b>: <code>SinusoidReference</code>, q_d = offset + amplitude cos(omega t + phase);</li>
<li><b>Examples</b>: <code>Paper</code>, <code>PaperKappaNeg</code>, <code>ThreeLink</code>,
the scenarios scenarios/paper.json, paper_kappa_neg.json and three_link.json.</li>
</ul>
<p>The library is self-contained: it declares its own SI types (<code>SI</code>) and
signal connectors (<code>Interfaces</code>) and uses no other library, so it loads
without the Modelica Standard Library. The mathematics, the conventions and the
choices made where the paper leaves details open are in docs/theory.md of the
fmu-ctrl repository; how the library is checked, in docs/modelica.md.</p>
</html>"));
end NussbaumPID;
