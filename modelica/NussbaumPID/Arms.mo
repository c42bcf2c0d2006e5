within NussbaumPID;
package Arms "The built-in planar arms of the plant FMUs"

  partial model PartialArm "Joints, actuators and state of a planar n-link arm"
    parameter Integer n(min=1) "number of links (and joints)" annotation (Dialog(group="Structure"));
    parameter SI.Mass m[n] "link masses" annotation (Dialog(group="Links"));
    parameter SI.Length l[n] "link lengths (l[n] does not enter the dynamics)"
      annotation (Dialog(group="Links"));
    parameter SI.Length lc[n] "joint i to the centre of mass of link i"
      annotation (Dialog(group="Links"));
    parameter SI.MomentOfInertia I[n] "moments of inertia about the joint axes"
      annotation (Dialog(group="Links"));
    parameter SI.Acceleration g = 9.81 "gravitational acceleration (along -y)"
      annotation (Dialog(group="Links"));
    parameter Real kappa[n, n] = identity(n) "control direction, tau = kappa u"
      annotation (Dialog(group="Actuators"));
    parameter SI.Torque tau_max[n] = zeros(n) "torque limit, |tau| <= tau_max; 0: no limit"
      annotation (Dialog(group="Actuators"));
    parameter SI.RotationalDampingConstant b[n] = zeros(n) "viscous friction"
      annotation (Dialog(group="Friction"));
    parameter SI.Torque fc[n] = zeros(n) "Coulomb friction torque, smoothed: fc tanh(qd/vs)"
      annotation (Dialog(group="Friction"));
    parameter SI.AngularVelocity vs[n] = fill(0.01, n)
      "smoothing velocity of the Coulomb friction (> 0)" annotation (Dialog(group="Friction"));
    parameter SI.Angle q0[n] "initial joint angles" annotation (Dialog(group="Initialization"));
    parameter SI.AngularVelocity qd0[n] = zeros(n) "initial joint velocities"
      annotation (Dialog(group="Initialization"));

    Interfaces.TorqueInput u[n] "control command";
    Interfaces.AngleOutput q[n] "joint angles: q[1] from the horizontal, q[i] relative to link i-1";
    Interfaces.AngularVelocityOutput qd[n] "joint velocities";
    Interfaces.TorqueOutput tau[n] "actuator torque (kappa u) after the torque limit, without friction";
    Interfaces.EnergyOutput energy "kinetic plus potential energy; V = 0 at q = 0";
    SI.MomentOfInertia M[n, n] "inertia matrix M(q)";
    SI.Torque h[n] "C(q, qd) qd + G(q)";
    SI.Torque rhs[n] "tau - friction - h";
    SI.AngularAcceleration qdd[n] "joint accelerations, M qdd = rhs";
  initial equation
    q = q0;
    qd = qd0;
  equation
    for i in 1:n loop
      tau[i] = Functions.torqueLimit(kappa[i, :]*u, tau_max[i]);
      rhs[i] = tau[i] - Functions.jointFriction(qd[i], b[i], fc[i], vs[i]) - h[i];
    end for;
    der(q) = qd;
    der(qd) = qdd;
    energy = Functions.armEnergy(q, qd, M, m, l, lc, g);
    annotation (Documentation(info="<html>
<p>What every arm shares (plant_fmu/src/joints.h): the actuator torque
tau_i = clip((kappa u)_i, -tau_max_i, tau_max_i), the friction
b qd + fc tanh(qd/vs), the states q and qd with q(0) = q0, qd(0) = qd0, and the
energy output. An extending model gives M(q), h = C(q, qd) qd + G(q) and
qdd from M qdd = rhs. Conventions: docs/theory.md section 3.2.</p>
</html>"));
  end PartialArm;

  model TwoLinkArm "Two-link arm of the paper (plant_fmu/src/two_link_arm.c)"
    extends PartialArm(
      final n=2,
      m={5.0, 2.0},
      l={1.0, 0.75},
      lc={0.5, 0.375},
      I={1.66, 0.37},
      q0={1.5707963267948966, -1.5707963267948966});
  protected
    Real det "det M";
  equation
    M = Functions.twoLinkMassMatrix(q[2], m, l, lc, I);
    h = Functions.twoLinkBias(q, qd, m, l, lc, g);
    det = M[1, 1]*M[2, 2] - M[1, 2]*M[1, 2];
    assert(M[1, 1] > 0 and det > 0,
      "mass matrix M(q) is not positive definite: check m, l, lc and I parameters");
    qdd[1] = (M[2, 2]*rhs[1] - M[1, 2]*rhs[2])/det;
    qdd[2] = (M[1, 1]*rhs[2] - M[1, 2]*rhs[1])/det;
    annotation (Documentation(info="<html>
<p>M(q) qdd + C(q, qd) qd + G(q) = sat(kappa u, tau_max) - b qd - fc tanh(qd/vs)
with the closed form of docs/theory.md section 3.3: a = m2 l1 lc2 cos q2,
M11 = I1 + I2 + m2 l1<sup>2</sup> + 2a, M12 = I2 + a, M22 = I2, h = -m2 l1 lc2 sin q2,
C = [[h qd2, h (qd1 + qd2)], [-h qd1, 0]], G1 = (m1 lc1 + m2 l1) g cos q1 + m2 lc2 g cos(q1 + q2),
G2 = m2 lc2 g cos(q1 + q2); M qdd = rhs solved by the explicit 2x2 inverse after the
Sylvester check, as the C code does. Defaults: the paper's section IV, m = (5, 2) kg,
l = (1, 0.75) m, lc = l/2, I = (1.66, 0.37) kg.m2, q(0) = (pi/2, -pi/2).</p>
</html>"));
  end TwoLinkArm;

  model NLinkArm "Planar n-link arm (plant_fmu/src/nlink_arm.c)"
    extends PartialArm(
      n=2,
      m={5.0, 2.0},
      l={1.0, 0.75},
      lc={0.5, 0.375},
      I={1.66, 0.37},
      q0={1.5707963267948966, -1.5707963267948966});
  protected
    Real minPivot "smallest Cholesky pivot of M(q)";
  equation
    M = Functions.nLinkMassMatrix(q, m, l, lc, I);
    h = Functions.nLinkBias(q, qd, m, l, lc, g);
    (qdd, minPivot) = Functions.choleskySolve(M, rhs);
    assert(minPivot > 0,
      "mass matrix M(q) is not positive definite: check m, l, lc and I parameters");
    annotation (Documentation(info="<html>
<p>Any number of links (docs/theory.md section 3.4): M(q) in Jacobian form,
C(q, qd) qd + G(q) by recursive Newton-Euler, M qdd = rhs by Cholesky, which is also
the check that M is positive definite. At n = 2 it is the TwoLinkArm to rounding; its
defaults are the paper's two-link arm, those of TwoLinkArm.</p>
</html>"));
  end NLinkArm;

  model ThreeLinkArm "Three-link arm of uniform slender rods (builtin:ThreeLinkArm)"
    extends NLinkArm(
      final n=3,
      m={5.0, 2.0, 1.0},
      l={1.0, 0.75, 0.5},
      lc={1.0/2, 0.75/2, 0.5/2},
      I={5.0*1.0^2/3, 2.0*0.75^2/3, 1.0*0.5^2/3},
      q0={1.5707963267948966, -1.5707963267948966, 0.0});
    annotation (Documentation(info="<html>
<p>The NLinkArm with n = 3 and the defaults of fmu_ctrl/arm_catalogue.py: rods
m = (5, 2, 1) kg, l = (1, 0.75, 0.5) m, lc = l/2, I = m l<sup>2</sup>/3 exactly,
q(0) = (pi/2, -pi/2, 0).</p>
</html>"));
  end ThreeLinkArm;

  annotation (Documentation(info="<html>
<p>The arms of the plant FMUs the project builds (<code>fmu-ctrl build-plant</code>),
the same equations, parameters, friction and torque limit (docs/theory.md
section 3). The arm applies tau = kappa u, kappa a parameter matrix.</p>
</html>"));
end Arms;
