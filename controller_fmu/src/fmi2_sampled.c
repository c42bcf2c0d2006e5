/*
 * fmi2_sampled.c - what the sampled controller FMUs (fmi2_controller.c, the
 * Nussbaum PID; fmi2_switching.c, the sign-switching PID) share beyond the
 * FMI glue of plant_fmu/src/fmi2_common.c: the capabilities they lack and
 * the status queries of a synchronous fmi2DoStep, the parameter checks and
 * set-up of the deployment layer and the mapping, initialisation, and
 * fmi2DoStep itself: the start of every step (the checks of the call, the
 * reference of the sample, the measured q and qd in the law's units), the
 * law's sample (the FMU's hook, sampled_law), the finite checks and the end
 * (the command in the plant's units).
 *
 * The mapping's unit scales are the FMU's parameters q_scale, qd_scale and
 * u_scale, applied here as the Python master applies them
 * (fmu_ctrl/fmu/plant.py): q = q_scale * (the plant's reading), the plant's
 * input u_plant = u_scale * u.  So an importer connects the plant and this
 * FMU without any transformation on the connections; the law (and every
 * recorded term, u included) is in the controller's units.
 */
#include <math.h>
#include <stddef.h>

#include "controller_api.h"
#include "controller_description.h"
#include "fmi2_instance.h"
#include "fmi2_sampled.h"

/* A communication point or step size this close (relative) is the expected one. */
#define TIME_TOLERANCE 1e-9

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

/* Why the parameters cannot run the controller, or NULL: every parameter finite, the law's
 * own (sampled_bad_law), the layer's bounds >= 0 (0 = none), its anti-windup, the mapping. */
static const char *bad_parameters(const double *r)
{
    const char *bad;
    int i;

    for (i = 0; i < N_VARIABLES; i++) {
        if (controller_variables[i].causality == CAUSALITY_PARAMETER && !isfinite(r[i])) {
            return controller_variables[i].name;
        }
    }
    if ((bad = sampled_bad_law(r)) != NULL) {
        return bad;
    }
    for (i = VR_GAIN_GUARD_MARGIN; i < N_VARIABLES; i++) {
        if (controller_types[i] == MODEL_REAL && r[i] < 0.0) {
            return controller_variables[i].name;
        }
    }
    if (!(r[VR_ANTI_WINDUP] >= NPID_AW_NONE && r[VR_ANTI_WINDUP] <= NPID_AW_FREEZE)) {
        return "anti_windup (must be 1, 2 or 3)";
    }
#ifdef VR_DISCRETIZATION
    if (!(r[VR_DISCRETIZATION] == NPID_EULER || r[VR_DISCRETIZATION] == NPID_EXACT)) {
        return "discretization (must be 1 or 2)";
    }
#endif
    for (i = 0; i < N_JOINTS; i++) {
        if (r[VR_Q_SCALE + i] == 0.0 || r[VR_QD_SCALE + i] == 0.0 || r[VR_U_SCALE + i] == 0.0) {
            return "q_scale, qd_scale and u_scale (must be nonzero)";
        }
    }
    return NULL;
}

/* The deployment layer's parameters from r (npid_deployment.h: 0 = a bound not given), its
 * state reset.  The Nussbaum PID's FMU has the discretisation and zeta's bounds too (its
 * description defines VR_DISCRETIZATION); the sign-switching PID's layer has Euler, no zeta. */
static void set_deployment(SampledData *sd, double *r)
{
    NpidDeployment *d = &sd->d;
    NpidDeploymentState *s = &sd->ds;

    d->u_max = r + VR_U_MAX;
    d->rate_max = r + VR_RATE_MAX;
    d->gain_bound =
        npid_enforced_gain_bound(r[VR_GAIN_GUARD_MARGIN], r[VR_K_MAX], r[VR_GAIN_BOUND]);
    d->anti_windup = (int)r[VR_ANTI_WINDUP];
    d->soft_start = r[VR_SOFT_START];
#ifdef VR_DISCRETIZATION
    d->discretization = (int)r[VR_DISCRETIZATION];
    d->zeta_leak = r[VR_ZETA_LEAK];
    d->zeta_rate_max = r[VR_ZETA_RATE_MAX];
    d->zeta_torque_scale = r[VR_ZETA_TORQUE_SCALE];
    d->zeta_dead_zone = r[VR_ZETA_DEAD_ZONE];
    d->freeze_release = r[VR_FREEZE_RELEASE];
#else
    d->discretization = NPID_EULER;
#endif
    s->u_last = sd->u_last;
    s->e_last = sd->e_last;
    s->integrated = sd->integrated;
    s->u_cmd = r + VR_U_CMD;
    s->at_limit = r + VR_U_CMD + N_JOINTS;
    s->saturated = sd->saturated;
    s->rate_limited = sd->rate_limited;
    npid_deployment_reset(N_JOINTS, s);
}

void sampled_reference_arrays(NpidParameters *p, const double *r)
{
    p->joints = N_JOINTS;
    p->amplitude = r + VR_AMPLITUDE;
    p->omega = r + VR_OMEGA;
    p->phase = r + VR_PHASE;
    p->offset = r + VR_OFFSET;
}

const char *sampled_exit_initialization(void *instance)
{
    Instance *inst = (Instance *)instance;
    SampledData *sd = (SampledData *)inst->data;
    const char *bad = bad_parameters(inst->r);

    if (bad != NULL) {
        return bad;
    }
    set_deployment(sd, inst->r);
    sampled_setup(inst);
    sd->start_time = inst->time; /* fmi2SetupExperiment's startTime */
    sd->samples = 0;
    return NULL;
}

/* q and qd of the law from the plant's readings; 0 if one of them is not finite. */
static int scaled_inputs(const Instance *inst, double q[], double qd[])
{
    int i;

    for (i = 0; i < N_JOINTS; i++) {
        q[i] = inst->r[VR_Q + i] * inst->r[VR_Q_SCALE + i];
        qd[i] = inst->r[VR_QD + i] * inst->r[VR_QD_SCALE + i];
        if (!isfinite(q[i]) || !isfinite(qd[i])) {
            return 0;
        }
    }
    return 1;
}

/* The end of a successful step at sample t: u_plant = u_scale * u, time t + h. */
static void step_end(Instance *inst, double t)
{
    const double *u = inst->r + VR_Q_D + NPID_T_U(N_JOINTS);
    int i;

    for (i = 0; i < N_JOINTS; i++) {
        inst->r[VR_U_PLANT + i] = u[i] * inst->r[VR_U_SCALE + i];
    }
    inst->time = t + inst->r[VR_PERIOD];
}

/*
 * The start of fmi2DoStep: the call admitted, the communication point and
 * step checked against sample k at start + k h, the law's q and qd (the
 * plant's readings times q_scale, qd_scale) in q, qd and finite, the
 * reference of sample t (*t) in r[VR_Q_D + NPID_T_Q_REF], r[VR_Q_D +
 * NPID_T_QD_REF].  fmi2OK, or fmi2Error with the reason logged.
 */
static fmi2Status step_begin(Instance *inst, fmi2Real current, fmi2Real step, double *t,
                             double q[], double qd[])
{
    const char *fn = "fmi2DoStep";
    double start, h, *terms;
    unsigned long samples;
    int i;

    if (!admit_cs(inst, fn, MODE_STEP_COMPLETE)) {
        return fmi2Error;
    }
    start = ((const SampledData *)inst->data)->start_time;
    samples = ((const SampledData *)inst->data)->samples;
    h = inst->r[VR_PERIOD];
    /* Sample k is at start + k h, as in the Python master (no accumulated drift). */
    *t = start + (double)samples * h;
    if (fabs(step - h) > TIME_TOLERANCE * h) {
        return fail(inst, fn, "communication step %.17g differs from the period %.17g", step, h);
    }
    if (fabs(current - *t) > TIME_TOLERANCE * fmax(1.0, fabs(*t))) {
        return fail(inst, fn, "communication point %.17g, expected %.17g (sample %lu)", current,
                    *t, samples);
    }
    if (!scaled_inputs(inst, q, qd)) {
        return fail(inst, fn, "non-finite q or qd (after q_scale, qd_scale) at t = %g", *t);
    }
    terms = inst->r + VR_Q_D;
    if (inst->r[VR_EXTERNAL_REFERENCE] != 0.0) {
        for (i = 0; i < N_JOINTS; i++) {
            terms[NPID_T_Q_REF(N_JOINTS) + i] = inst->r[VR_Q_D_EXTERNAL + i];
            terms[NPID_T_QD_REF(N_JOINTS) + i] = inst->r[VR_QD_D_EXTERNAL + i];
        }
    } else {
        npid_reference(sampled_reference(inst), *t, terms + NPID_T_Q_REF(N_JOINTS),
                       terms + NPID_T_QD_REF(N_JOINTS));
    }
    return fmi2OK;
}

/* Every output and the n_state values of the next state finite at sample t.  Finite but
 * extreme inputs can overflow the law (u = NaN): that is fmi2Error, never fmi2OK. */
static fmi2Status step_check(Instance *inst, double t, const double *state, int n_state)
{
    size_t i;
    int k;

    for (i = 0; i < N_VARIABLES; i++) {
        if (controller_variables[i].causality == CAUSALITY_OUTPUT && !isfinite(inst->r[i])) {
            return fail(inst, "fmi2DoStep", "output %s is not finite at t = %g (q = %g, qd = %g: "
                        "inputs this large overflow the controller)", controller_variables[i].name,
                        t, inst->r[VR_Q], inst->r[VR_QD]);
        }
    }
    for (k = 0; k < n_state; k++) {
        if (!isfinite(state[k])) {
            return fail(inst, "fmi2DoStep", "controller state %d is not finite after t = %g "
                        "(inputs this large overflow the controller)", k + 1, t);
        }
    }
    return fmi2OK;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    Instance *inst = (Instance *)c;
    SampledData *sd;
    const double *state;
    double t;
    int n_state;
    fmi2Status status;

    (void)noSetFMUStatePriorToCurrentPoint;
    if (inst == NULL) {
        return fmi2Error;
    }
    sd = (SampledData *)inst->data;
    status = step_begin(inst, currentCommunicationPoint, communicationStepSize, &t, sd->q, sd->qd);
    if (status != fmi2OK) {
        return status;
    }
    state = sampled_law(inst, t, inst->r[VR_PERIOD], &n_state);
    if (inst->r[VR_DEPLOYMENT] != 0.0) {
        inst->r[VR_U_CMD + 2 * N_JOINTS] = sd->ds.guard;
        inst->r[VR_U_CMD + 2 * N_JOINTS + 1] = sd->ds.k_applied;
    }
    status = step_check(inst, t, state, n_state);
    if (status != fmi2OK) {
        return status;
    }
    sd->samples++;
    step_end(inst, t);
    return fmi2OK;
}

static fmi2Status unsupported(fmi2Component c, const char *fn)
{
    Instance *inst = (Instance *)c;

    if (inst == NULL) {
        return fmi2Error;
    }
    return fail(inst, fn, "not supported by this FMU (see modelDescription.xml)");
}


fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                       size_t nvr, const fmi2Integer order[],
                                       const fmi2Real value[])
{
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    return unsupported(c, "fmi2SetRealInputDerivatives");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                        size_t nvr, const fmi2Integer order[], fmi2Real value[])
{
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    return unsupported(c, "fmi2GetRealOutputDerivatives");
}

fmi2Status fmi2CancelStep(fmi2Component c)
{
    return unsupported(c, "fmi2CancelStep (fmi2DoStep never returns fmi2Pending)");
}

/* fmi2DoStep is synchronous: only the last successful time can be asked. */
static fmi2Status no_status(fmi2Component c, const char *fn)
{
    Instance *inst = (Instance *)c;

    if (!admit(inst, fn, MODE_STEP_COMPLETE | MODE_TERMINATED)) {
        return fmi2Error;
    }
    return fmi2Discard;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    (void)s;
    (void)value;
    return no_status(c, "fmi2GetStatus");
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    Instance *inst = (Instance *)c;

    if (s == fmi2LastSuccessfulTime && value != NULL && inst != NULL &&
        admit(inst, "fmi2GetRealStatus", MODE_STEP_COMPLETE | MODE_TERMINATED)) {
        const SampledData *sd = (const SampledData *)inst->data;
        *value = sd->start_time + (double)sd->samples * inst->r[VR_PERIOD];
        return fmi2OK;
    }
    return no_status(c, "fmi2GetRealStatus");
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    (void)s;
    (void)value;
    return no_status(c, "fmi2GetIntegerStatus");
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    (void)s;
    (void)value;
    return no_status(c, "fmi2GetBooleanStatus");
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    (void)s;
    (void)value;
    return no_status(c, "fmi2GetStringStatus");
}
