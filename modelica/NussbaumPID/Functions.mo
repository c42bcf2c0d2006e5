within NussbaumPID;
package Functions "Nussbaum functions, the RBF network and the arm dynamics"

  function zeta2Cos "N(zeta) = zeta^2 cos(zeta), the paper's Nussbaum function"
    input Real zeta "Nussbaum argument";
    output Real N "N(zeta)";
  algorithm
    N := zeta*zeta*cos(zeta);
    annotation (Documentation(info="<html>
<p>N(zeta) = zeta<sup>2</sup> cos(zeta); zeros at (k + 1/2) pi; N(0) = 0
(docs/theory.md section 2.5; fmu_ctrl/nussbaum.py <code>zeta2_cos</code>).</p>
</html>"));
  end zeta2Cos;

  function expCos "N(zeta) = exp(zeta^2/2) (zeta^2 + 2) sin(zeta)"
    input Real zeta "Nussbaum argument";
    output Real N "N(zeta)";
  algorithm
    N := exp(0.5*zeta*zeta)*(zeta*zeta + 2.0)*sin(zeta);
    annotation (Documentation(info="<html>
<p>N(zeta) = exp(zeta<sup>2</sup>/2) (zeta<sup>2</sup> + 2) sin(zeta); zeros at k pi; it
grows very fast (docs/theory.md section 2.5; fmu_ctrl/nussbaum.py <code>exp_cos</code>).</p>
</html>"));
  end expCos;

  function zetaCosSqrt "N(zeta) = zeta cos(sqrt(|zeta|))"
    input Real zeta "Nussbaum argument";
    output Real N "N(zeta)";
  algorithm
    N := zeta*cos(sqrt(abs(zeta)));
    annotation (Documentation(info="<html>
<p>N(zeta) = zeta cos(sqrt(|zeta|)); zeros at ((k + 1/2) pi)<sup>2</sup>: it switches
ever more slowly (docs/theory.md section 2.5; fmu_ctrl/nussbaum.py
<code>zeta_cos_sqrt</code>).</p>
</html>"));
  end zetaCosSqrt;

  function nussbaum "N(zeta) of the chosen Nussbaum function"
    input Types.NussbaumFunction choice "which function";
    input Real zeta "Nussbaum argument";
    output Real N "N(zeta)";
  algorithm
    if choice == Types.NussbaumFunction.zeta2_cos then
      N := zeta2Cos(zeta);
    elseif choice == Types.NussbaumFunction.exp_cos then
      N := expCos(zeta);
    else
      N := zetaCosSqrt(zeta);
    end if;
    annotation (Documentation(info="<html>
<p>Evaluates the Nussbaum function named by <code>choice</code>, the registry
<code>NUSSBAUM_FUNCTIONS</code> of fmu_ctrl/nussbaum.py.</p>
</html>"));
  end nussbaum;

  function rbfActivations "Gaussian RBF layer phi(x) with centres c_j 1 and one width"
    input Real x[:] "network input";
    input Real centres[:] "c_j: every component of centre j equals c_j";
    input Real width "common width w (> 0)";
    output Real phi[size(centres, 1)] "activations, in (0, 1]";
  protected
    Real sumSq "||x||^2";
    Real total "sum of the components of x";
    Real scale "-1/(2 w^2)";
  algorithm
    sumSq := 0;
    total := 0;
    for k in 1:size(x, 1) loop
      sumSq := sumSq + x[k]*x[k];
      total := total + x[k];
    end for;
    scale := -0.5/(width*width);
    for j in 1:size(centres, 1) loop
      phi[j] := exp(scale*(sumSq - 2.0*centres[j]*total + size(x, 1)*centres[j]*centres[j]));
    end for;
    annotation (Documentation(info="<html>
<p>phi_j(x) = exp(-||x - c_j 1||<sup>2</sup> / (2 w<sup>2</sup>)), with
||x - c 1||<sup>2</sup> evaluated as ||x||<sup>2</sup> - 2 c sum(x) + m c<sup>2</sup>
(m the length of x), as fmu_ctrl/rbf.py does (docs/theory.md section 2.6).</p>
</html>"));
  end rbfActivations;

  function torqueLimit "Actuator torque after the torque limit (0: no limit)"
    input SI.Torque tau "torque demanded, (kappa u)_i";
    input SI.Torque tauMax "limit (>= 0); 0: none";
    output SI.Torque tauLimited "clip(tau, -tauMax, tauMax)";
  algorithm
    tauLimited := if tauMax > 0 then min(max(tau, -tauMax), tauMax) else tau;
    annotation (Documentation(info="<html>
<p>tau_i = clip((kappa u)_i, -tau_max_i, tau_max_i), tau_max_i = 0 meaning no limit
(plant_fmu/src/joints.c). Inside a function the clip generates no events.</p>
</html>"));
  end torqueLimit;

  function jointFriction "Friction torque of a joint, b qd + fc tanh(qd/vs): it opposes qd"
    input SI.AngularVelocity qd "joint velocity";
    input SI.RotationalDampingConstant b "viscous friction";
    input SI.Torque fc "Coulomb friction torque (>= 0)";
    input SI.AngularVelocity vs "smoothing velocity (> 0)";
    output SI.Torque tauFriction "b qd + fc tanh(qd/vs)";
  algorithm
    tauFriction := b*qd + (if fc > 0 then fc*tanh(qd/vs) else 0.0);
    annotation (Documentation(info="<html>
<p>tau_f = b qd + fc tanh(qd/vs), the joint friction of plant_fmu/src/joints.c
(fc = 0 skips tanh, as the C code does).</p>
</html>"));
  end jointFriction;

  function twoLinkMassMatrix "M(q) of the two-link arm, closed form"
    input SI.Angle q2 "relative angle of link 2";
    input SI.Mass m[2] "link masses";
    input SI.Length l[2] "link lengths";
    input SI.Length lc[2] "joint to centre of mass";
    input SI.MomentOfInertia I[2] "moments of inertia about the joint axes";
    output SI.MomentOfInertia M[2, 2] "inertia matrix";
  protected
    Real a "m2 l1 lc2 cos(q2)";
  algorithm
    a := m[2]*l[1]*lc[2]*cos(q2);
    M[1, 1] := I[1] + I[2] + m[2]*l[1]*l[1] + 2.0*a;
    M[1, 2] := I[2] + a;
    M[2, 1] := M[1, 2];
    M[2, 2] := I[2];
    annotation (Documentation(info="<html>
<p>M11 = I1 + I2 + m2 l1<sup>2</sup> + 2a, M12 = M21 = I2 + a, M22 = I2 with
a = m2 l1 lc2 cos q2 (docs/theory.md section 3.3, plant_fmu/src/two_link_arm.c).</p>
</html>"));
  end twoLinkMassMatrix;

  function twoLinkBias "C(q, qd) qd + G(q) of the two-link arm, closed form"
    input SI.Angle q[2] "joint angles";
    input SI.AngularVelocity qd[2] "joint velocities";
    input SI.Mass m[2] "link masses";
    input SI.Length l[2] "link lengths";
    input SI.Length lc[2] "joint to centre of mass";
    input SI.Acceleration g "gravitational acceleration";
    output SI.Torque h[2] "Coriolis, centrifugal and gravity torque";
  protected
    Real hc "-m2 l1 lc2 sin(q2)";
    SI.Torque link2 "gravity torque of link 2";
  algorithm
    hc := -m[2]*l[1]*lc[2]*sin(q[2]);
    link2 := m[2]*lc[2]*g*cos(q[1] + q[2]);
    h[1] := hc*qd[2]*qd[1] + hc*(qd[1] + qd[2])*qd[2] + (m[1]*lc[1] + m[2]*l[1])*g*cos(q[1])
       + link2;
    h[2] := -hc*qd[1]*qd[1] + link2;
    annotation (Documentation(info="<html>
<p>C = [[h qd2, h (qd1 + qd2)], [-h qd1, 0]] with h = -m2 l1 lc2 sin q2;
G1 = (m1 lc1 + m2 l1) g cos q1 + m2 lc2 g cos(q1 + q2), G2 = m2 lc2 g cos(q1 + q2)
(docs/theory.md section 3.3, plant_fmu/src/two_link_arm.c).</p>
</html>"));
  end twoLinkBias;

  function nLinkMassMatrix "M(q) of the planar n-link arm, Jacobian form"
    input SI.Angle q[:] "relative joint angles";
    input SI.Mass m[size(q, 1)] "link masses";
    input SI.Length l[size(q, 1)] "link lengths";
    input SI.Length lc[size(q, 1)] "joint to centre of mass";
    input SI.MomentOfInertia I[size(q, 1)] "moments of inertia about the joint axes";
    output SI.MomentOfInertia M[size(q, 1), size(q, 1)] "inertia matrix";
  protected
    Real c[size(q, 1)] "cos of the absolute link angles";
    Real s[size(q, 1)] "sin of the absolute link angles";
    Real jx[size(q, 1)] "x row of the centre-of-mass Jacobian";
    Real jy[size(q, 1)] "y row of the centre-of-mass Jacobian";
    Real theta "absolute link angle";
    Real x "lever, x component";
    Real y "lever, y component";
    Real ic "moment of inertia about the centre of mass";
  algorithm
    theta := 0;
    for i in 1:size(q, 1) loop
      theta := theta + q[i];
      c[i] := cos(theta);
      s[i] := sin(theta);
    end for;
    for i in 1:size(q, 1) loop
      for j in 1:size(q, 1) loop
        M[i, j] := 0;
      end for;
      jx[i] := 0;
      jy[i] := 0;
    end for;
    for k in 1:size(q, 1) loop
      ic := I[k] - m[k]*lc[k]*lc[k];
      x := -lc[k]*s[k];
      y := lc[k]*c[k];
      for j in size(q, 1):-1:1 loop
        if j < k then
          x := x - l[j]*s[j];
          y := y + l[j]*c[j];
        end if;
        if j <= k then
          jx[j] := x;
          jy[j] := y;
        end if;
      end for;
      for i in 1:size(q, 1) loop
        for j in 1:size(q, 1) loop
          if i <= k and j <= k then
            M[i, j] := M[i, j] + m[k]*(jx[i]*jx[j] + jy[i]*jy[j]) + ic;
          end if;
        end for;
      end for;
    end for;
    annotation (Documentation(info="<html>
<p>M(q) = sum_k m_k Jv_k<sup>T</sup> Jv_k + (I_k - m_k lc_k<sup>2</sup>) Jw_k<sup>T</sup> Jw_k,
column j &lt;= k of Jv_k the perpendicular of the lever from joint j to the centre
of mass of link k (docs/theory.md section 3.4, plant_fmu/src/nlink_arm.c).</p>
</html>"));
  end nLinkMassMatrix;

  function nLinkBias "C(q, qd) qd + G(q) of the planar n-link arm, recursive Newton-Euler"
    input SI.Angle q[:] "relative joint angles";
    input SI.AngularVelocity qd[size(q, 1)] "joint velocities";
    input SI.Mass m[size(q, 1)] "link masses";
    input SI.Length l[size(q, 1)] "link lengths";
    input SI.Length lc[size(q, 1)] "joint to centre of mass";
    input SI.Acceleration g "gravitational acceleration";
    output SI.Torque h[size(q, 1)] "Coriolis, centrifugal and gravity torque";
  protected
    Real c[size(q, 1)] "cos of the absolute link angles";
    Real s[size(q, 1)] "sin of the absolute link angles";
    Real acx[size(q, 1)] "centre-of-mass acceleration, x";
    Real acy[size(q, 1)] "centre-of-mass acceleration, y";
    Real theta "absolute link angle";
    Real ax "acceleration of the joint, x";
    Real ay "acceleration of the joint, y (gravity as a base lift)";
    Real omega "absolute angular velocity";
    Real w2 "omega^2";
    Real fx "force on the next link, x";
    Real fy "force on the next link, y";
    Real torque "moment about the joint";
    Real fcx "inertial force of the link, x";
    Real fcy "inertial force of the link, y";
  algorithm
    theta := 0;
    for i in 1:size(q, 1) loop
      theta := theta + q[i];
      c[i] := cos(theta);
      s[i] := sin(theta);
    end for;
    ax := 0;
    ay := g;
    omega := 0;
    for i in 1:size(q, 1) loop
      omega := omega + qd[i];
      w2 := omega*omega;
      acx[i] := ax - w2*lc[i]*c[i];
      acy[i] := ay - w2*lc[i]*s[i];
      ax := ax - w2*l[i]*c[i];
      ay := ay - w2*l[i]*s[i];
    end for;
    fx := 0;
    fy := 0;
    torque := 0;
    for i in size(q, 1):-1:1 loop
      fcx := m[i]*acx[i];
      fcy := m[i]*acy[i];
      torque := torque + l[i]*c[i]*fy - l[i]*s[i]*fx + lc[i]*(c[i]*fcy - s[i]*fcx);
      fx := fx + fcx;
      fy := fy + fcy;
      h[i] := torque;
    end for;
    annotation (Documentation(info="<html>
<p>C(q, qd) qd + G(q) by the recursive Newton-Euler algorithm with qdd = 0 and the
base accelerating upwards at g (docs/theory.md section 3.4,
plant_fmu/src/nlink_arm.c).</p>
</html>"));
  end nLinkBias;

  function choleskySolve "Solve M x = b for a symmetric positive definite M (Cholesky)"
    input Real M[:, size(M, 1)] "symmetric positive definite matrix";
    input Real b[size(M, 1)] "right-hand side";
    output Real x[size(M, 1)] "solution";
    output Real minPivot "smallest pivot d_j of the factorisation: > 0 if and only if M is positive definite";
  protected
    Real L[size(M, 1), size(M, 1)] "lower Cholesky factor";
    Real d "pivot";
    Real acc "accumulator";
  algorithm
    for i in 1:size(M, 1) loop
      for j in 1:size(M, 1) loop
        L[i, j] := 0;
      end for;
    end for;
    for j in 1:size(M, 1) loop
      d := M[j, j];
      for k in 1:size(M, 1) loop
        if k < j then
          d := d - L[j, k]*L[j, k];
        end if;
      end for;
      minPivot := if j == 1 then d else min(minPivot, d);
      // Not positive definite: the caller asserts minPivot > 0; 1 keeps x finite until it does.
      L[j, j] := if d > 0 then sqrt(d) else 1.0;
      for i in 1:size(M, 1) loop
        if i > j then
          acc := M[i, j];
          for k in 1:size(M, 1) loop
            if k < j then
              acc := acc - L[i, k]*L[j, k];
            end if;
          end for;
          L[i, j] := acc/L[j, j];
        end if;
      end for;
    end for;
    for i in 1:size(M, 1) loop
      acc := b[i];
      for k in 1:size(M, 1) loop
        if k < i then
          acc := acc - L[i, k]*x[k];
        end if;
      end for;
      x[i] := acc/L[i, i];
    end for;
    for i in size(M, 1):-1:1 loop
      acc := x[i];
      for k in 1:size(M, 1) loop
        if k > i then
          acc := acc - L[k, i]*x[k];
        end if;
      end for;
      x[i] := acc/L[i, i];
    end for;
    annotation (Documentation(info="<html>
<p>M = L L<sup>T</sup>, then L y = b and L<sup>T</sup> x = y; the factorisation is also the
check that M is positive definite, as in plant_fmu/src/nlink_arm.c: M is positive
definite if and only if every pivot d_j = M_jj - sum_k&lt;j L_jk<sup>2</sup> is positive.
The function returns the smallest pivot and leaves the assertion to its caller
(NLinkArm), because rumoca 0.10.2 cannot compile an <code>assert</code> on a local
variable of a function (docs/modelica.md).</p>
</html>"));
  end choleskySolve;

  function armEnergy "Kinetic plus potential energy of a planar arm; V = 0 at q = 0"
    input SI.Angle q[:] "relative joint angles";
    input SI.AngularVelocity qd[size(q, 1)] "joint velocities";
    input SI.MomentOfInertia M[size(q, 1), size(q, 1)] "inertia matrix at q";
    input SI.Mass m[size(q, 1)] "link masses";
    input SI.Length l[size(q, 1)] "link lengths";
    input SI.Length lc[size(q, 1)] "joint to centre of mass";
    input SI.Acceleration g "gravitational acceleration";
    output SI.Energy E "1/2 qd' M qd + g sum_i m_i y_i";
  protected
    Real theta "absolute link angle";
    Real height "height of joint i";
    Real potential "sum of m_i y_i";
  algorithm
    E := 0;
    for i in 1:size(q, 1) loop
      for j in 1:size(q, 1) loop
        E := E + 0.5*qd[i]*M[i, j]*qd[j];
      end for;
    end for;
    theta := 0;
    height := 0;
    potential := 0;
    for i in 1:size(q, 1) loop
      theta := theta + q[i];
      potential := potential + m[i]*(height + lc[i]*sin(theta));
      height := height + l[i]*sin(theta);
    end for;
    E := E + g*potential;
    annotation (Documentation(info="<html>
<p>The output <code>energy</code> of the plant FMUs (docs/theory.md section 3.2): with
u = 0 and no friction it is conserved.</p>
</html>"));
  end armEnergy;

  annotation (Documentation(info="<html>
<p>The pure functions the models call: the Nussbaum functions and their selector
(docs/theory.md section 2.5), the RBF network (section 2.6), the torque limit and
joint friction (plant_fmu/src/joints.c), and the arm dynamics M(q), C(q, qd) qd + G(q)
and its solution (sections 3.3 and 3.4).</p>
</html>"));
end Functions;
