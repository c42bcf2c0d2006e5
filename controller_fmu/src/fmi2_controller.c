/*
 * fmi2_controller.c - the Nussbaum PID FMU's model code for the shared FMI
 * 2.0 glue (plant_fmu/src/fmi2_common.c: instantiation, logging, the
 * calling-sequence checks, get/set of every type), and its Co-Simulation
 * step.
 *
 * The FMU is a sampled-data controller with period h (parameter "period"):
 * each fmi2DoStep(t, h) samples the inputs q, qd (and q_d_external,
 * qd_d_external when external_reference is true), computes the command u and
 * every recorded term from them, holds them as outputs until the next
 * fmi2DoStep, and advances the controller's state over h, as
 * fmu_ctrl/sim/sampled.py's loop does.  q, qd and the plant's command u_plant
 * are in the plant's units, scaled by fmi2_sampled.c (q_scale, qd_scale,
 * u_scale); every other variable is in the controller's.  The outputs do not depend on
 * the inputs of the same instant (ModelStructure dependencies=""), so an
 * importer that steps every FMU and then transfers outputs sees the command
 * one period later: a one-sample computation delay.  Before the first step
 * the outputs are their start values (0).  The communication step must equal
 * the period (canHandleVariableCommunicationStepSize="false").
 *
 * The equations are in nussbaum_pid.c and, when the parameter "deployment" is
 * true, npid_deployment.c (the deployment layer: u is then the applied
 * command, u_cmd the one before the limits); nothing here computes the law.
 * What both controller FMUs share (fmi2DoStep, the checks of the layer and the
 * mapping, initialisation) is in fmi2_sampled.c; this file gives its hooks.
 */
#include <math.h>
#include <stddef.h>

#include "controller_api.h"
#include "controller_description.h"
#include "fmi2_instance.h"
#include "fmi2_sampled.h"
#include "npid_deployment.h"
#include "nussbaum_pid.h"

#define N_STATE (N_JOINTS + N_NODES + 1)

/* The controller's own per-instance data (Instance.data, zeroed by the glue). */
typedef struct {
    SampledData sampled;      /* first: what fmi2_sampled.c keeps */
    double xi[N_STATE], dxi[N_STATE], scratch[4 * N_JOINTS + N_NODES];
    NpidParameters p;         /* points into r */
} ControllerData;

const ModelInfo model_info = SAMPLED_MODEL_INFO(ControllerData);

const char *sampled_bad_law(const double *r)
{
    if (!(r[VR_WIDTH] > 0.0)) {
        return "rbf_width (must be > 0)";
    }
    if (isnan(npid_nussbaum((int)r[VR_NUSSBAUM], 0.0))) {
        return "nussbaum (must be 1, 2 or 3)";
    }
    return NULL; /* the layer's, the discretization's and the mapping's: fmi2_sampled.c */
}

/* The law's parameters from r (the reference's arrays and the centres point into r).  One
 * dead zone, applied where the Python master applies it: by the layer when it is on (after
 * its anti-windup scaling of zeta's rate), else by the law. */
static void set_parameters(ControllerData *cd, const double *r)
{
    const NpidParameters law = {
        .nodes = N_NODES, .nussbaum = (int)r[VR_NUSSBAUM], .gamma = r[VR_GAMMA],
        .k_delta = r[VR_K_DELTA], .alpha = r[VR_ALPHA], .adaptation_gain = r[VR_ADAPTATION_GAIN],
        .sigma = r[VR_SIGMA], .centres = r + VR_CENTRE, .width = r[VR_WIDTH],
        .zeta_dead_zone = r[VR_DEPLOYMENT] != 0.0 ? 0.0 : r[VR_ZETA_DEAD_ZONE]};

    cd->p = law;
    sampled_reference_arrays(&cd->p, r);
}

void sampled_setup(Instance *inst)
{
    ControllerData *cd = (ControllerData *)inst->data;
    const double *r = inst->r;
    int i;

    set_parameters(cd, r); /* the layer's parameters: fmi2_sampled.c */
    for (i = 0; i < N_STATE; i++) {
        cd->xi[i] = 0.0;
    }
    cd->xi[N_STATE - 1] = r[VR_INITIAL_ZETA];
}

const double *sampled_law(Instance *inst, double t, double h, int *n_state)
{
    ControllerData *cd = (ControllerData *)inst->data;
    SampledData *sd = &cd->sampled;
    double *terms = inst->r + VR_Q_D;

    if (inst->r[VR_DEPLOYMENT] != 0.0) {
        npid_deploy(&cd->p, &sd->d, &sd->ds, h, t, cd->xi, sd->q, sd->qd, terms, cd->dxi,
                    cd->scratch);
        npid_deploy_advance(&cd->p, &sd->d, h, cd->xi, cd->dxi);
    } else {
        npid_evaluate(&cd->p, cd->xi, sd->q, sd->qd, terms, cd->dxi, cd->scratch);
        npid_advance(N_STATE, h, cd->xi, cd->dxi);
    }
    *n_state = N_STATE;
    return cd->xi;
}

const NpidParameters *sampled_reference(const Instance *inst)
{
    return &((const ControllerData *)inst->data)->p;
}
