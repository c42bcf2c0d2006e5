/*
 * fmi2_sampled.h - what the sampled controller FMUs share (fmi2_sampled.c):
 * their per-instance data's common part, fmi2DoStep, initialisation, the
 * parameter checks of the layer and the mapping, and the hooks each FMU's
 * model code (fmi2_controller.c, fmi2_switching.c) gives.  The FMU's
 * controller_description.h (included before this header) supplies N_JOINTS
 * and the value references VR_Q, VR_QD, VR_Q_D (the terms, NPID_T_* layout
 * first), VR_U_PLANT, VR_PERIOD, the external reference's, the mapping's
 * (VR_Q_SCALE, VR_QD_SCALE, VR_U_SCALE) and the deployment layer's.
 */
#ifndef FMI2_SAMPLED_H
#define FMI2_SAMPLED_H

#include "fmi2_instance.h"
#include "npid_deployment.h"
#include "nussbaum_pid.h"

/* The first member of each controller FMU's Instance.data (zeroed by the glue). */
typedef struct {
    double start_time;        /* of the experiment, at fmi2ExitInitializationMode */
    unsigned long samples;    /* fmi2DoStep calls completed since initialization */
    double q[N_JOINTS], qd[N_JOINTS]; /* of the sample, in the law's units */
    NpidDeployment d;         /* the deployment layer's parameters (points into r) */
    NpidDeploymentState ds;   /* its state, in the arrays below */
    double u_last[N_JOINTS], e_last[N_JOINTS];
    int integrated[N_JOINTS];
    long saturated[N_JOINTS], rate_limited[N_JOINTS];
} SampledData;

/* The model description of a sampled controller FMU whose Instance.data is `data_type`. */
#define SAMPLED_MODEL_INFO(data_type)                                                         \
    {                                                                                         \
        MODEL_IDENTIFIER, MODEL_GUID, N_VARIABLES, controller_variables,                      \
        0, NULL, NULL,        /* no continuous states */                                      \
        0,                    /* event indicators */                                          \
        1,                    /* Co-Simulation */                                             \
        VR_PERIOD,            /* positive and finite, checked by the glue */                  \
        controller_types,                                                                     \
        1,                    /* Co-Simulation only */                                        \
        sizeof(data_type),                                                                    \
        sampled_exit_initialization,                                                          \
        0,                    /* no FMU state (canGetAndSetFMUstate="false") */               \
    }

/* ------------------------------------------------ the hooks of each FMU's model code */

/* The built-in reference's parameters (npid_reference reads joints and the cosines). */
const NpidParameters *sampled_reference(const Instance *inst);

/* Why the law's own parameters cannot run it, or NULL (after the finite check). */
const char *sampled_bad_law(const double *r);

/* The law's parameters, the layer's fields of its own, the state at t = start. */
void sampled_setup(Instance *inst);

/* The law's sample at t (the reference already in r[VR_Q_D ...]): every term into
 * r[VR_Q_D ...], the state advanced over h; returns the state, its length in *n_state. */
const double *sampled_law(Instance *inst, double t, double h, int *n_state);

/* ------------------------------------------------ shared (fmi2_sampled.c) */

/* The built-in reference's fields of p (joints and the cosines' arrays, pointing into r). */
void sampled_reference_arrays(NpidParameters *p, const double *r);

/* model_info.exit_initialization: check the parameters, set up, start at t = start. */
const char *sampled_exit_initialization(void *instance);

#endif /* FMI2_SAMPLED_H */
