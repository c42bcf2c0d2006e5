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
    double start_time;        /* of the experiment, at fmi2ExitInitializationMode */
    unsigned long samples;    /* fmi2DoStep calls completed since initialization */
    double xi[N_STATE], dxi[N_STATE];
    double q[N_JOINTS], qd[N_JOINTS]; /* of the sample, in the law's units (fmi2_sampled.c) */
    SswParameters p;          /* the law and its switching rule */
    NpidParameters reference; /* the built-in reference (points into r) */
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

/* Why the parameters cannot run the controller, or NULL (the scenario's own bounds). */
static const char *bad_parameters(const double *r)
{
    int i;

    for (i = 0; i < N_VARIABLES; i++) {
        if (controller_variables[i].causality == CAUSALITY_PARAMETER && !isfinite(r[i])) {
            return controller_variables[i].name;
        }
    }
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
    for (i = VR_GAIN_GUARD_MARGIN; i < N_VARIABLES; i++) {
        if (controller_types[i] == MODEL_REAL && r[i] < 0.0) {
            return controller_variables[i].name; /* deployment bounds: >= 0, 0 = none */
        }
    }
    if (!(r[VR_ANTI_WINDUP] >= NPID_AW_NONE && r[VR_ANTI_WINDUP] <= NPID_AW_FREEZE)) {
        return "anti_windup (must be 1, 2 or 3)";
    }
    return sampled_bad_mapping(r);
}

static void set_parameters(ControllerData *cd, const double *r)
{
    SswParameters *p = &cd->p;
    NpidParameters *ref = &cd->reference;

    p->joints = N_JOINTS;
    p->gamma = r[VR_GAMMA];
    p->gain = r[VR_GAIN];
    p->ratio = r[VR_RATIO];
    p->time_constant = r[VR_TIME_CONSTANT];
    p->threshold = r[VR_THRESHOLD];
    p->threshold_growth = r[VR_THRESHOLD_GROWTH];
    ref->joints = N_JOINTS;
    ref->amplitude = r + VR_AMPLITUDE;
    ref->omega = r + VR_OMEGA;
    ref->phase = r + VR_PHASE;
    ref->offset = r + VR_OFFSET;
}

/* The layer's parameters from r: those of the Nussbaum layer that act here, the rest 0. */
static void set_deployment(ControllerData *cd, double *r)
{
    NpidDeployment *d = &cd->d;
    NpidDeploymentState *s = &cd->ds;

    d->u_max = r + VR_U_MAX;
    d->rate_max = r + VR_RATE_MAX;
    d->gain_bound =
        npid_enforced_gain_bound(r[VR_GAIN_GUARD_MARGIN], r[VR_K_MAX], r[VR_GAIN_BOUND]);
    d->anti_windup = (int)r[VR_ANTI_WINDUP];
    d->discretization = NPID_EULER;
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
    for (i = 0; i < N_JOINTS; i++) {
        cd->xi[SSW_X_DIRECTION(N_JOINTS) + i] = inst->r[VR_INITIAL_DIRECTION + i];
    }
    cd->start_time = inst->time; /* fmi2SetupExperiment's startTime */
    cd->samples = 0;
    return NULL;
}

void sampled_clock(const Instance *inst, double *start_time, unsigned long *samples)
{
    const ControllerData *cd = (const ControllerData *)inst->data;

    *start_time = cd->start_time;
    *samples = cd->samples;
}

const NpidParameters *sampled_reference(const Instance *inst)
{
    return &((const ControllerData *)inst->data)->reference;
}

/* ---------------------------------------------------------- the sample */

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    Instance *inst = (Instance *)c;
    ControllerData *cd;
    const double *q, *qd;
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
    q = cd->q;
    qd = cd->qd;
    if (cd->samples == 0) {
        ssw_start(&cd->p, cd->xi, q, qd, terms);
    }
    ssw_step_switches(&cd->p, cd->xi, q, qd, terms); /* the signs due now, before the command */
    if (inst->r[VR_DEPLOYMENT] != 0.0) {
        ssw_deploy(&cd->p, &cd->d, &cd->ds, h, t, cd->xi, q, qd, terms, cd->dxi);
        inst->r[VR_U_CMD + 2 * N_JOINTS] = cd->ds.guard;
        inst->r[VR_U_CMD + 2 * N_JOINTS + 1] = cd->ds.k_applied;
    } else {
        ssw_evaluate(&cd->p, cd->xi, q, qd, terms, cd->dxi);
    }
    npid_advance(N_STATE, h, cd->xi, cd->dxi);
    status = sampled_step_check(inst, t, cd->xi, N_STATE);
    if (status != fmi2OK) {
        return status;
    }
    cd->samples++;
    sampled_step_end(inst, t);
    return fmi2OK;
}
