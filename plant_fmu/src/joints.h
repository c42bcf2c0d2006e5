/*
 * joints.h - what acts at the joints of either arm besides the rigid-body
 * dynamics: the actuator's torque limit and the joint friction.  Shared by
 * two_link_arm.c and nlink_arm.c, read through the model's ModelData.
 *
 *   tau_i   = clip((kappa u)_i, -tau_max_i, tau_max_i)   (tau_max_i = 0: no limit)
 *   tau_f,i = -(b_i qd_i + fc_i tanh(qd_i / vs_i))
 *
 * The Coulomb term fc sign(qd) is smoothed by tanh with the smoothing
 * velocity vs > 0, so the right-hand side stays Lipschitz and the ODE
 * solvable: below |qd| = vs the Coulomb part acts like a viscous damping
 * fc / vs.  With b = fc = 0 and tau_max = 0 (the defaults) both vanish and
 * the arm is the paper's.
 */
#ifndef JOINTS_H
#define JOINTS_H

#include "model_description.h"

/* NULL if tau_max, fc and vs are admissible, otherwise why not. */
const char *joints_check(const ModelData *p);

/* Actuator torque `tau` of joint i after the torque limit tau_max_i. */
double joints_saturated(const ModelData *p, int i, double tau);

/* Friction torque of joint i, b qd + fc tanh(qd / vs): it opposes qd_i. */
double joints_friction(const ModelData *p, int i);

#endif /* JOINTS_H */
