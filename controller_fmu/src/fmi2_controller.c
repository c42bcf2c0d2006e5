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
    double start_time;        /* of the experiment, at fmi2ExitInitializationMode */
    unsigned long samples;    /* fmi2DoStep calls completed since initialization */
    double xi[N_STATE], dxi[N_STATE], scratch[4 * N_JOINTS + N_NODES];
    double q[N_JOINTS], qd[N_JOINTS]; /* of the sample, in the law's units (fmi2_sampled.c) */
    NpidParameters p;         /* points into r */
    NpidDeployment d;         /* the deployment layer's parameters (points into r) */
    NpidDeploymentState ds;   /* its state, in the arrays below */
    double u_last[N_JOINTS], e_last[N_JOINTS];
    int integrated[N_JOINTS];
    long saturated[N_JOINTS], rate_limited[N_JOINTS];
} ControllerData;

static const char *exit_initialization(void *instance);

const ModelInfo model_info = {
    MODEL_IDENTIFIER, MODEL_GUID, N_VARIABLES, controller_variables,
    0, NULL, NULL, /* no continuous states */
    0,             /* event indicators */
    1,             /* Co-Simulation */
    VR_PERIOD,     /* positive and finite, checked by the glue */
    controller_types,
    1,             /* Co-Simulation only */
    sizeof(ControllerData),
    exit_initialization,
    0,             /* no FMU state (canGetAndSetFMUstate="false") */
};

/* Nothing is computed between samples: outputs change only in fmi2DoStep. */
void model_initialize(double *r)
{
    (void)r;
}

const char *model_compute(double *r)
{
    (void)r;
    return NULL;
}

/* Why the parameters cannot run the controller, or NULL. */
static const char *bad_parameters(const double *r)
{
    int i;

    for (i = 0; i < N_VARIABLES; i++) {
        if (controller_variables[i].causality == CAUSALITY_PARAMETER && !isfinite(r[i])) {
            return controller_variables[i].name;
        }
    }
    if (!(r[VR_WIDTH] > 0.0)) {
        return "rbf_width (must be > 0)";
    }
    if (isnan(npid_nussbaum((int)r[VR_NUSSBAUM], 0.0))) {
        return "nussbaum (must be 1, 2 or 3)";
    }
    for (i = VR_GAIN_GUARD_MARGIN; i < N_VARIABLES; i++) {
        if (controller_types[i] == MODEL_REAL && r[i] < 0.0) {
            return controller_variables[i].name; /* deployment bounds: >= 0, 0 = none */
        }
    }
    if (!(r[VR_ANTI_WINDUP] >= NPID_AW_NONE && r[VR_ANTI_WINDUP] <= NPID_AW_FREEZE)) {
        return "anti_windup (must be 1, 2 or 3)";
    }
    if (!(r[VR_DISCRETIZATION] == NPID_EULER || r[VR_DISCRETIZATION] == NPID_EXACT)) {
        return "discretization (must be 1 or 2)";
    }
    return sampled_bad_mapping(r);
}

static void set_parameters(ControllerData *cd, const double *r)
{
    NpidParameters *p = &cd->p;

    p->joints = N_JOINTS;
    p->nodes = N_NODES;
    p->centres = r + VR_CENTRE;
    p->amplitude = r + VR_AMPLITUDE;
    p->omega = r + VR_OMEGA;
    p->phase = r + VR_PHASE;
    p->offset = r + VR_OFFSET;
    p->nussbaum = (int)r[VR_NUSSBAUM];
    p->gamma = r[VR_GAMMA];
    p->k_delta = r[VR_K_DELTA];
    p->alpha = r[VR_ALPHA];
    p->adaptation_gain = r[VR_ADAPTATION_GAIN];
    p->sigma = r[VR_SIGMA];
    p->width = r[VR_WIDTH];
    /* One dead zone, applied where the Python master applies it: by the layer when it is
       on (after its anti-windup scaling of zeta's rate), else by the law. */
    p->zeta_dead_zone = r[VR_DEPLOYMENT] != 0.0 ? 0.0 : r[VR_ZETA_DEAD_ZONE];
}

/* The deployment layer's parameters from r (npid_deployment.h: 0 = a bound not given). */
static void set_deployment(ControllerData *cd, double *r)
{
    NpidDeployment *d = &cd->d;
    NpidDeploymentState *s = &cd->ds;

    d->u_max = r + VR_U_MAX;
    d->rate_max = r + VR_RATE_MAX;
    d->gain_bound =
        npid_enforced_gain_bound(r[VR_GAIN_GUARD_MARGIN], r[VR_K_MAX], r[VR_GAIN_BOUND]);
    d->anti_windup = (int)r[VR_ANTI_WINDUP];
    d->discretization = (int)r[VR_DISCRETIZATION];
    d->zeta_leak = r[VR_ZETA_LEAK];
    d->zeta_rate_max = r[VR_ZETA_RATE_MAX];
    d->zeta_torque_scale = r[VR_ZETA_TORQUE_SCALE];
    d->zeta_dead_zone = r[VR_ZETA_DEAD_ZONE];
    d->freeze_release = r[VR_FREEZE_RELEASE];
    d->soft_start = r[VR_SOFT_START];
    s->u_last = cd->u_last;
    s->e_last = cd->e_last;
    s->integrated = cd->integrated;
    s->u_cmd = r + VR_U_CMD;
    s->at_limit = r + VR_U_CMD + N_JOINTS;
    s->saturated = cd->saturated;
    s->rate_limited = cd->rate_limited;
    npid_deployment_reset(N_JOINTS, s);
}

/* model_info.exit_initialization: check the parameters, start the state at t = start. */
static const char *exit_initialization(void *instance)
{
    Instance *inst = (Instance *)instance;
    ControllerData *cd = (ControllerData *)inst->data;
    const char *bad = bad_parameters(inst->r);
    int i;

    if (bad != NULL) {
        return bad;
    }
    set_parameters(cd, inst->r);
    set_deployment(cd, inst->r);
    for (i = 0; i < N_STATE; i++) {
        cd->xi[i] = 0.0;
    }
    cd->xi[N_STATE - 1] = inst->r[VR_INITIAL_ZETA];
    cd->start_time = inst->time; /* fmi2SetupExperiment's startTime */
    cd->samples = 0;
    return NULL;
}

/* ---------------------------------------------------------- the sample */

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    Instance *inst = (Instance *)c;
    ControllerData *cd;
    double h, t, *terms;
    fmi2Status status;

    (void)noSetFMUStatePriorToCurrentPoint;
    if (inst == NULL) {
        return fmi2Error;
    }
    cd = (ControllerData *)inst->data;
    status = sampled_step_begin(inst, currentCommunicationPoint, communicationStepSize, &t,
                                cd->q, cd->qd);
    if (status != fmi2OK) {
        return status;
    }
    h = inst->r[VR_PERIOD];
    terms = inst->r + VR_Q_D;
    if (inst->r[VR_DEPLOYMENT] != 0.0) {
        npid_deploy(&cd->p, &cd->d, &cd->ds, h, t, cd->xi, cd->q, cd->qd, terms, cd->dxi,
                    cd->scratch);
        npid_deploy_advance(&cd->p, &cd->d, h, cd->xi, cd->dxi);
        inst->r[VR_U_CMD + 2 * N_JOINTS] = cd->ds.guard;
        inst->r[VR_U_CMD + 2 * N_JOINTS + 1] = cd->ds.k_applied;
    } else {
        npid_evaluate(&cd->p, cd->xi, cd->q, cd->qd, terms, cd->dxi, cd->scratch);
        npid_advance(N_STATE, h, cd->xi, cd->dxi);
    }
    status = sampled_step_check(inst, t, cd->xi, N_STATE);
    if (status != fmi2OK) {
        return status;
    }
    cd->samples++;
    sampled_step_end(inst, t);
    return fmi2OK;
}

void sampled_clock(const Instance *inst, double *start_time, unsigned long *samples)
{
    const ControllerData *cd = (const ControllerData *)inst->data;

    *start_time = cd->start_time;
    *samples = cd->samples;
}

const NpidParameters *sampled_reference(const Instance *inst)
{
    return &((const ControllerData *)inst->data)->p;
}
