/*
 * fmi2_sampled.h - the start of a sampled controller FMU's step
 * (fmi2_sampled.c), and the hooks it needs from each FMU's model code.
 * The FMU's controller_description.h supplies N_JOINTS and the value
 * references VR_Q, VR_QD, VR_Q_D (the terms, NPID_T_* layout first),
 * VR_U_PLANT, VR_PERIOD, the external reference's and the mapping's
 * (VR_Q_SCALE, VR_QD_SCALE, VR_U_SCALE).
 */
#ifndef FMI2_SAMPLED_H
#define FMI2_SAMPLED_H

#include "fmi2_instance.h"
#include "nussbaum_pid.h"

/* The experiment's start and the fmi2DoStep calls completed since initialisation. */
void sampled_clock(const Instance *inst, double *start_time, unsigned long *samples);

/* The built-in reference's parameters (npid_reference reads joints and the cosines). */
const NpidParameters *sampled_reference(const Instance *inst);

/* Why the mapping's scales cannot run the controller (a zero scale), or NULL. */
const char *sampled_bad_mapping(const double *r);

/*
 * The start of fmi2DoStep: the call admitted, the communication point and
 * step checked against sample k at start + k h, the law's q and qd (the
 * plant's readings times q_scale, qd_scale; N_JOINTS each) in q, qd and
 * finite, the reference of sample t (*t) in r[VR_Q_D + NPID_T_Q_REF],
 * r[VR_Q_D + NPID_T_QD_REF].  fmi2OK, or fmi2Error with the reason logged.
 */
fmi2Status sampled_step_begin(Instance *inst, fmi2Real current, fmi2Real step, double *t,
                              double q[], double qd[]);

/* The end of a successful fmi2DoStep at sample t: u_plant = u_scale * u, time t + h. */
void sampled_step_end(Instance *inst, double t);

/*
 * The check before sampled_step_end at sample t: every output and the n_state
 * values of the next state finite.  Finite but extreme inputs can overflow the
 * law (u = NaN): that is fmi2Error with the reason logged, never fmi2OK.
 */
fmi2Status sampled_step_check(Instance *inst, double t, const double *state, int n_state);

#endif /* FMI2_SAMPLED_H */
