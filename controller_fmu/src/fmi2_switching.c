/*
 * fmi2_switching.c - the sign-switching PID FMU's model code for the shared
 * FMI 2.0 glue (plant_fmu/src/fmi2_common.c, and fmi2_sampled.c, the part
 * both controller FMUs share), and its Co-Simulation step.
 *
 * A sampled-data controller with period h, stepped as the Nussbaum PID FMU
 * is (fmi2_controller.c; docs/fmi-component.md): each fmi2DoStep(t, h)
 * samples q, qd, makes the sign switches due at t (at the first step Vbar
 * starts at Psi^2), computes u and every recorded term, holds them as
 * outputs until the next step and advances the state by forward Euler, as
 * fmu_ctrl/sim/sampled.py's loop does.  The equations are in
 * sign_switching.c and, with the parameter "deployment" true,
 * switching_deployment.c; nothing here computes the law.  q, qd and u_plant
 * are in the plant's units (fmi2_sampled.c applies the mapping's scales).
 * fmi2DoStep, the checks of the layer and the mapping and initialisation are
 * fmi2_sampled.c's; this file gives its hooks.
 */
#include <math.h>
#include <stddef.h>

#include "controller_api.h"
#include "controller_description.h"
#include "fmi2_instance.h"
#include "fmi2_sampled.h"
#include "switching_deployment.h"

#define N_STATE SSW_STATE(N_JOINTS)

/* The controller's own per-instance data (Instance.data, zeroed by the glue). */
typedef struct {
    SampledData sampled;      /* first: what fmi2_sampled.c keeps */
    double xi[N_STATE], dxi[N_STATE];
    SswParameters p;          /* the law and its switching rule */
    NpidParameters reference; /* the built-in reference (points into r) */
} ControllerData;

const ModelInfo model_info = SAMPLED_MODEL_INFO(ControllerData);

/* The scenario's own bounds of the law. */
const char *sampled_bad_law(const double *r)
{
    int i;

    if (!(r[VR_GAMMA] > 0.0) || !(r[VR_GAIN] > 0.0)) {
        return "gamma and gain (must be > 0)";
    }
    if (!(r[VR_RATIO] > 1.0) || !(r[VR_TIME_CONSTANT] > 0.0) || !(r[VR_THRESHOLD] > 0.0) ||
        !(r[VR_THRESHOLD_GROWTH] >= 1.0)) {
        return "ratio > 1, time_constant > 0, threshold > 0, threshold_growth >= 1";
    }
    for (i = 0; i < N_JOINTS; i++) {
        if (fabs(r[VR_INITIAL_DIRECTION + i]) != 1.0) {
            return "initial_direction (must be 1 or -1)";
        }
    }
    return NULL;
}

void sampled_setup(Instance *inst)
{
    ControllerData *cd = (ControllerData *)inst->data;
    const double *r = inst->r;
    const SswParameters law = {
        .joints = N_JOINTS, .gamma = r[VR_GAMMA], .gain = r[VR_GAIN], .ratio = r[VR_RATIO],
        .time_constant = r[VR_TIME_CONSTANT], .threshold = r[VR_THRESHOLD],
        .threshold_growth = r[VR_THRESHOLD_GROWTH]};
    int i;

    cd->p = law;
    sampled_reference_arrays(&cd->reference, r);
    for (i = 0; i < N_STATE; i++) {
        cd->xi[i] = 0.0;
    }
    for (i = 0; i < N_JOINTS; i++) {
        cd->xi[SSW_X_DIRECTION(N_JOINTS) + i] = r[VR_INITIAL_DIRECTION + i];
    }
}

const NpidParameters *sampled_reference(const Instance *inst)
{
    return &((const ControllerData *)inst->data)->reference;
}

const double *sampled_law(Instance *inst, double t, double h, int *n_state)
{
    ControllerData *cd = (ControllerData *)inst->data;
    SampledData *sd = &cd->sampled;
    const double *q = sd->q, *qd = sd->qd;
    double *terms = inst->r + VR_Q_D;

    if (sd->samples == 0) {
        ssw_start(&cd->p, cd->xi, q, qd, terms);
    }
    ssw_step_switches(&cd->p, cd->xi, q, qd, terms); /* the signs due now, before the command */
    if (inst->r[VR_DEPLOYMENT] != 0.0) {
        ssw_deploy(&cd->p, &sd->d, &sd->ds, h, t, cd->xi, q, qd, terms, cd->dxi);
    } else {
        ssw_evaluate(&cd->p, cd->xi, q, qd, terms, cd->dxi);
    }
    npid_advance(N_STATE, h, cd->xi, cd->dxi);
    *n_state = N_STATE;
    return cd->xi;
}
