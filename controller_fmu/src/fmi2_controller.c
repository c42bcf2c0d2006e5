/*
 * fmi2_controller.c - FMI 2.0 Co-Simulation glue of the Nussbaum PID FMU.
 *
 * The FMU is a sampled-data controller with period h (parameter "period"):
 * each fmi2DoStep(t, h) samples the inputs q, qd (and q_d_external,
 * qd_d_external when external_reference is true), computes the command u and
 * every recorded term from them, holds them as outputs until the next
 * fmi2DoStep, and advances the controller's state by forward Euler over h,
 * as fmu_ctrl/sampled.py's loop does.  The outputs do not depend on
 * the inputs of the same instant (ModelStructure dependencies=""), so an
 * importer that steps every FMU and then transfers outputs sees the command
 * one period later: a one-sample computation delay.  Before the first step
 * the outputs are their start values (0).  The communication step must equal
 * the period (canHandleVariableCommunicationStepSize="false").
 *
 * Calling-sequence checks follow the FMI 2.0 Co-Simulation state machine;
 * any call that returns fmi2Error puts the instance in the error state.  The
 * equations are in nussbaum_pid.c and, when the parameter "deployment" is
 * true, npid_deployment.c (the deployment layer: u is then the applied
 * command, u_cmd the one before the limits); nothing here computes the law.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "controller_api.h"
#include "controller_description.h"
#include "fmi2Functions.h"
#include "npid_deployment.h"
#include "nussbaum_pid.h"

typedef enum {
    MODE_INSTANTIATED = 1 << 0,
    MODE_INITIALIZATION = 1 << 1,
    MODE_STEP_COMPLETE = 1 << 2,
    MODE_TERMINATED = 1 << 3,
    MODE_ERROR = 1 << 4
} Mode;

#define MODES_ANY \
    (MODE_INSTANTIATED | MODE_INITIALIZATION | MODE_STEP_COMPLETE | MODE_TERMINATED | MODE_ERROR)
#define MODES_GET (MODE_INITIALIZATION | MODE_STEP_COMPLETE | MODE_TERMINATED | MODE_ERROR)
#define MODES_SET (MODE_INSTANTIATED | MODE_INITIALIZATION | MODE_STEP_COMPLETE)
#define LOG_BUFFER_SIZE 512
/* A communication point or step size this close (relative) is the expected one. */
#define TIME_TOLERANCE 1e-9
#define N_STATE (N_JOINTS + N_NODES + 1)

typedef struct {
    fmi2CallbackFunctions cb; /* a copy: the importer's struct may not outlive the call */
    char name[128];
    Mode mode;
    fmi2Boolean log_calls;
    double start_time;
    unsigned long samples;    /* fmi2DoStep calls completed since initialization */
    double r[N_VARIABLES];    /* every variable, indexed by value reference */
    double xi[N_STATE], dxi[N_STATE], scratch[4 * N_JOINTS + N_NODES];
    NpidParameters p;         /* points into r */
    NpidDeployment d;         /* the deployment layer's parameters (points into r) */
    NpidDeploymentState ds;   /* its state, in the arrays below */
    double u_last[N_JOINTS], e_last[N_JOINTS];
    int integrated[N_JOINTS];
    long saturated[N_JOINTS], rate_limited[N_JOINTS];
} Instance;

/* ---------------------------------------------------------------- logging */

static void emit(const Instance *inst, fmi2Status status, const char *category,
                 const char *fmt, va_list args)
{
    char raw[LOG_BUFFER_SIZE], escaped[2 * LOG_BUFFER_SIZE];
    size_t i, j = 0;

    vsnprintf(raw, sizeof raw, fmt, args);
    for (i = 0; raw[i] != '\0' && j + 2 < sizeof escaped; i++) { /* '%' would be re-formatted */
        escaped[j++] = raw[i];
        if (raw[i] == '%') {
            escaped[j++] = '%';
        }
    }
    escaped[j] = '\0';
    inst->cb.logger(inst->cb.componentEnvironment, inst->name, status, category, escaped);
}

static fmi2Status fail(Instance *inst, const char *fn, const char *fmt, ...)
{
    char what[LOG_BUFFER_SIZE];
    va_list args;

    va_start(args, fmt);
    vsnprintf(what, sizeof what, fmt, args);
    va_end(args);
    inst->mode = MODE_ERROR;
    inst->cb.logger(inst->cb.componentEnvironment, inst->name, fmi2Error, "logStatusError",
                    "%s: %s", fn, what);
    return fmi2Error;
}

static void log_call(const Instance *inst, const char *fn, ...)
{
    va_list args;

    if (inst->log_calls) {
        va_start(args, fn);
        emit(inst, fmi2OK, "logCalls", fn, args);
        va_end(args);
    }
}

static const char *mode_name(Mode mode)
{
    switch (mode) {
    case MODE_INSTANTIATED:
        return "instantiated";
    case MODE_INITIALIZATION:
        return "initialization mode";
    case MODE_STEP_COMPLETE:
        return "step complete";
    case MODE_TERMINATED:
        return "terminated";
    default:
        return "error state";
    }
}

static int admit(Instance *inst, const char *fn, unsigned int modes)
{
    if (inst == NULL) {
        return 0;
    }
    if (!(inst->mode & modes)) {
        fail(inst, fn, "illegal call in %s", mode_name(inst->mode));
        return 0;
    }
    log_call(inst, fn);
    return 1;
}

/* ----------------------------------------------------- variable access */

static int check_access(Instance *inst, const char *fn, const fmi2ValueReference vr[],
                        size_t nvr, const void *values, VariableType type)
{
    static const char *type_names[] = {"Real", "Integer", "Boolean"};
    size_t i;

    if (nvr > 0 && (vr == NULL || values == NULL)) {
        fail(inst, fn, "NULL array with %lu values", (unsigned long)nvr);
        return 0;
    }
    for (i = 0; i < nvr; i++) {
        if (vr[i] >= N_VARIABLES) {
            fail(inst, fn, "value reference %u is out of range (0 .. %d)", vr[i],
                 N_VARIABLES - 1);
            return 0;
        }
        if (controller_variables[vr[i]].type != type) {
            fail(inst, fn, "%s (value reference %u) is not a %s variable",
                 controller_variables[vr[i]].name, vr[i], type_names[type]);
            return 0;
        }
    }
    return 1;
}

/* Parameters (fixed) before the end of initialization, inputs at any legal time. */
static int check_settable(Instance *inst, const char *fn, const fmi2ValueReference vr[],
                          size_t nvr)
{
    size_t i;

    for (i = 0; i < nvr; i++) {
        const ControllerVariable *v = &controller_variables[vr[i]];
        int ok = v->causality == CAUSALITY_INPUT ||
                 (v->causality == CAUSALITY_PARAMETER && inst->mode != MODE_STEP_COMPLETE);
        if (!ok) {
            fail(inst, fn, "%s cannot be set in %s", v->name, mode_name(inst->mode));
            return 0;
        }
    }
    return 1;
}

static fmi2Status get_values(fmi2Component c, const char *fn, const fmi2ValueReference vr[],
                             size_t nvr, VariableType type, void *values)
{
    Instance *inst = (Instance *)c;
    size_t i;

    if (!admit(inst, fn, MODES_GET) || !check_access(inst, fn, vr, nvr, values, type)) {
        return fmi2Error;
    }
    for (i = 0; i < nvr; i++) {
        double x = inst->r[vr[i]];
        if (type == TYPE_REAL) {
            ((fmi2Real *)values)[i] = x;
        } else if (type == TYPE_INTEGER) {
            ((fmi2Integer *)values)[i] = (fmi2Integer)x;
        } else {
            ((fmi2Boolean *)values)[i] = x != 0.0 ? fmi2True : fmi2False;
        }
    }
    return fmi2OK;
}

static fmi2Status set_values(fmi2Component c, const char *fn, const fmi2ValueReference vr[],
                             size_t nvr, VariableType type, const void *values)
{
    Instance *inst = (Instance *)c;
    size_t i;

    if (!admit(inst, fn, MODES_SET) || !check_access(inst, fn, vr, nvr, values, type) ||
        !check_settable(inst, fn, vr, nvr)) {
        return fmi2Error;
    }
    for (i = 0; i < nvr; i++) {
        if (type == TYPE_REAL) {
            inst->r[vr[i]] = ((const fmi2Real *)values)[i];
        } else if (type == TYPE_INTEGER) {
            inst->r[vr[i]] = (double)((const fmi2Integer *)values)[i];
        } else {
            inst->r[vr[i]] = ((const fmi2Boolean *)values)[i] ? 1.0 : 0.0;
        }
    }
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[])
{
    return get_values(c, "fmi2GetReal", vr, nvr, TYPE_REAL, value);
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[])
{
    return get_values(c, "fmi2GetInteger", vr, nvr, TYPE_INTEGER, value);
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[])
{
    return get_values(c, "fmi2GetBoolean", vr, nvr, TYPE_BOOLEAN, value);
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[])
{
    return set_values(c, "fmi2SetReal", vr, nvr, TYPE_REAL, value);
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[])
{
    return set_values(c, "fmi2SetInteger", vr, nvr, TYPE_INTEGER, value);
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[])
{
    return set_values(c, "fmi2SetBoolean", vr, nvr, TYPE_BOOLEAN, value);
}

static fmi2Status no_strings(fmi2Component c, const char *fn, unsigned int modes, size_t nvr)
{
    Instance *inst = (Instance *)c;

    if (!admit(inst, fn, modes)) {
        return fmi2Error;
    }
    return nvr == 0 ? fmi2OK : fail(inst, fn, "this FMU has no String variables");
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[])
{
    (void)vr;
    (void)value;
    return no_strings(c, "fmi2GetString", MODES_GET, nvr);
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[])
{
    (void)vr;
    (void)value;
    return no_strings(c, "fmi2SetString", MODES_SET, nvr);
}

/* ---------------------------------------------- life cycle of an instance */

const char *fmi2GetTypesPlatform(void)
{
    return fmi2TypesPlatform;
}

const char *fmi2GetVersion(void)
{
    return fmi2Version;
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    Instance *inst = (Instance *)c;
    size_t i;

    if (!admit(inst, "fmi2SetDebugLogging", MODES_ANY)) {
        return fmi2Error;
    }
    if (nCategories > 0 && categories == NULL) {
        return fail(inst, "fmi2SetDebugLogging", "categories is NULL");
    }
    for (i = 0; i < nCategories; i++) {
        if (categories[i] == NULL || (strcmp(categories[i], "logCalls") != 0 &&
                                      strcmp(categories[i], "logStatusError") != 0)) {
            return fail(inst, "fmi2SetDebugLogging", "unknown log category");
        }
    }
    inst->log_calls = loggingOn;
    return fmi2OK;
}

static void set_start_values(Instance *inst)
{
    int i;

    for (i = 0; i < N_VARIABLES; i++) {
        inst->r[i] = controller_variables[i].start;
    }
    inst->samples = 0;
    inst->start_time = 0.0;
}

static void point_parameters(Instance *inst)
{
    NpidParameters *p = &inst->p;
    const double *r = inst->r;

    p->joints = N_JOINTS;
    p->nodes = N_NODES;
    p->centres = r + VR_CENTRE;
    p->amplitude = r + VR_AMPLITUDE;
    p->omega = r + VR_OMEGA;
    p->phase = r + VR_PHASE;
    p->offset = r + VR_OFFSET;
    inst->d.u_max = r + VR_U_MAX;
    inst->d.rate_max = r + VR_RATE_MAX;
    inst->ds.u_last = inst->u_last;
    inst->ds.e_last = inst->e_last;
    inst->ds.integrated = inst->integrated;
    inst->ds.u_cmd = inst->r + VR_U_CMD;
    inst->ds.at_limit = inst->r + VR_U_CMD + N_JOINTS;
    inst->ds.saturated = inst->saturated;
    inst->ds.rate_limited = inst->rate_limited;
}

/* The deployment layer's parameters from r (npid_deployment.h: 0 = a bound not given). */
static void set_deployment(Instance *inst)
{
    NpidDeployment *d = &inst->d;
    const double *r = inst->r;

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
    npid_deployment_reset(N_JOINTS, &inst->ds);
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn)
{
    Instance *inst;

    (void)fmuResourceLocation; /* the controller needs no resources */
    (void)visible;
    if (functions == NULL || functions->logger == NULL || functions->allocateMemory == NULL ||
        functions->freeMemory == NULL) {
        return NULL;
    }
    if (instanceName == NULL || instanceName[0] == '\0' || fmuType != fmi2CoSimulation ||
        fmuGUID == NULL || strcmp(fmuGUID, MODEL_GUID) != 0) {
        functions->logger(functions->componentEnvironment, instanceName ? instanceName : "?",
                          fmi2Error, "logStatusError",
                          "fmi2Instantiate: need a non-empty instance name, fmuType "
                          "fmi2CoSimulation and GUID %s (got \"%s\")",
                          MODEL_GUID, fmuGUID != NULL ? fmuGUID : "(NULL)");
        return NULL;
    }
    inst = (Instance *)functions->allocateMemory(1, sizeof(Instance));
    if (inst == NULL) {
        return NULL;
    }
    inst->cb = *functions;
    strncpy(inst->name, instanceName, sizeof inst->name - 1);
    inst->mode = MODE_INSTANTIATED;
    inst->log_calls = loggingOn;
    set_start_values(inst);
    point_parameters(inst);
    log_call(inst, "fmi2Instantiate");
    return inst;
}

void fmi2FreeInstance(fmi2Component c)
{
    Instance *inst = (Instance *)c;

    if (inst != NULL) {
        log_call(inst, "fmi2FreeInstance");
        inst->cb.freeMemory(inst);
    }
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    Instance *inst = (Instance *)c;

    (void)toleranceDefined; /* a sampled controller has no tolerance */
    (void)tolerance;
    if (!admit(inst, "fmi2SetupExperiment", MODE_INSTANTIATED)) {
        return fmi2Error;
    }
    if (stopTimeDefined && stopTime < startTime) {
        return fail(inst, "fmi2SetupExperiment", "stopTime %g is before startTime %g", stopTime,
                    startTime);
    }
    inst->start_time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    Instance *inst = (Instance *)c;

    if (!admit(inst, "fmi2EnterInitializationMode", MODE_INSTANTIATED)) {
        return fmi2Error;
    }
    inst->mode = MODE_INITIALIZATION;
    return fmi2OK;
}

/* Why the parameters cannot run the controller, or NULL. */
static const char *bad_parameters(Instance *inst)
{
    const double *r = inst->r;
    int i;

    for (i = 0; i < N_VARIABLES; i++) {
        if (controller_variables[i].causality == CAUSALITY_PARAMETER && !isfinite(r[i])) {
            return controller_variables[i].name;
        }
    }
    if (!(r[VR_PERIOD] > 0.0)) {
        return "period (must be > 0)";
    }
    if (!(r[VR_WIDTH] > 0.0)) {
        return "rbf_width (must be > 0)";
    }
    if (isnan(npid_nussbaum((int)r[VR_NUSSBAUM], 0.0))) {
        return "nussbaum (must be 1, 2 or 3)";
    }
    for (i = VR_GAIN_GUARD_MARGIN; i < N_VARIABLES; i++) {
        if (controller_variables[i].type == TYPE_REAL && r[i] < 0.0) {
            return controller_variables[i].name; /* deployment bounds: >= 0, 0 = none */
        }
    }
    if (!(r[VR_ANTI_WINDUP] >= NPID_AW_NONE && r[VR_ANTI_WINDUP] <= NPID_AW_FREEZE)) {
        return "anti_windup (must be 1, 2 or 3)";
    }
    if (!(r[VR_DISCRETIZATION] == NPID_EULER || r[VR_DISCRETIZATION] == NPID_EXACT)) {
        return "discretization (must be 1 or 2)";
    }
    return NULL;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    Instance *inst = (Instance *)c;
    const char *bad;
    NpidParameters *p;
    int i;

    if (!admit(inst, "fmi2ExitInitializationMode", MODE_INITIALIZATION)) {
        return fmi2Error;
    }
    bad = bad_parameters(inst);
    if (bad != NULL) {
        return fail(inst, "fmi2ExitInitializationMode", "bad parameter %s", bad);
    }
    p = &inst->p;
    p->nussbaum = (int)inst->r[VR_NUSSBAUM];
    p->gamma = inst->r[VR_GAMMA];
    p->k_delta = inst->r[VR_K_DELTA];
    p->alpha = inst->r[VR_ALPHA];
    p->adaptation_gain = inst->r[VR_ADAPTATION_GAIN];
    p->sigma = inst->r[VR_SIGMA];
    p->width = inst->r[VR_WIDTH];
    for (i = 0; i < N_STATE; i++) {
        inst->xi[i] = 0.0;
    }
    inst->xi[N_STATE - 1] = inst->r[VR_INITIAL_ZETA];
    set_deployment(inst);
    inst->samples = 0;
    inst->mode = MODE_STEP_COMPLETE;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c)
{
    Instance *inst = (Instance *)c;

    if (!admit(inst, "fmi2Terminate", MODE_STEP_COMPLETE)) {
        return fmi2Error;
    }
    inst->mode = MODE_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c)
{
    Instance *inst = (Instance *)c;

    if (!admit(inst, "fmi2Reset", MODES_ANY)) {
        return fmi2Error;
    }
    set_start_values(inst);
    inst->mode = MODE_INSTANTIATED;
    return fmi2OK;
}

/* ---------------------------------------------------------- the sample */

static int finite_inputs(const Instance *inst)
{
    int i;

    for (i = 0; i < N_JOINTS; i++) {
        if (!isfinite(inst->r[VR_Q + i]) || !isfinite(inst->r[VR_QD + i])) {
            return 0;
        }
    }
    return 1;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    Instance *inst = (Instance *)c;
    const char *fn = "fmi2DoStep";
    double h, t, *terms;
    int i;

    (void)noSetFMUStatePriorToCurrentPoint;
    if (!admit(inst, fn, MODE_STEP_COMPLETE)) {
        return fmi2Error;
    }
    h = inst->r[VR_PERIOD];
    /* Sample k is at start + k h, as in the Python master (no accumulated drift). */
    t = inst->start_time + (double)inst->samples * h;
    if (fabs(communicationStepSize - h) > TIME_TOLERANCE * h) {
        return fail(inst, fn, "communication step %.17g differs from the period %.17g",
                    communicationStepSize, h);
    }
    if (fabs(currentCommunicationPoint - t) > TIME_TOLERANCE * fmax(1.0, fabs(t))) {
        return fail(inst, fn, "communication point %.17g, expected %.17g (sample %lu)",
                    currentCommunicationPoint, t, inst->samples);
    }
    if (!finite_inputs(inst)) {
        return fail(inst, fn, "non-finite q or qd at t = %g", t);
    }
    terms = inst->r + VR_Q_D;
    if (inst->r[VR_EXTERNAL_REFERENCE] != 0.0) {
        for (i = 0; i < N_JOINTS; i++) {
            terms[NPID_T_Q_REF(N_JOINTS) + i] = inst->r[VR_Q_D_EXTERNAL + i];
            terms[NPID_T_QD_REF(N_JOINTS) + i] = inst->r[VR_QD_D_EXTERNAL + i];
        }
    } else {
        npid_reference(&inst->p, t, terms + NPID_T_Q_REF(N_JOINTS),
                       terms + NPID_T_QD_REF(N_JOINTS));
    }
    if (inst->r[VR_DEPLOYMENT] != 0.0) {
        npid_deploy(&inst->p, &inst->d, &inst->ds, h, t, inst->xi, inst->r + VR_Q,
                    inst->r + VR_QD, terms, inst->dxi, inst->scratch);
        npid_deploy_advance(&inst->p, &inst->d, h, inst->xi, inst->dxi);
        inst->r[VR_U_CMD + 2 * N_JOINTS] = inst->ds.guard;
        inst->r[VR_U_CMD + 2 * N_JOINTS + 1] = inst->ds.k_applied;
    } else {
        npid_evaluate(&inst->p, inst->xi, inst->r + VR_Q, inst->r + VR_QD, terms, inst->dxi,
                      inst->scratch);
        npid_advance(N_STATE, h, inst->xi, inst->dxi);
    }
    inst->samples++;
    return fmi2OK;
}

/* ------------------------------------------ capabilities this FMU lacks */

static fmi2Status unsupported(fmi2Component c, const char *fn)
{
    Instance *inst = (Instance *)c;

    if (inst == NULL) {
        return fmi2Error;
    }
    return fail(inst, fn, "not supported by this FMU (see modelDescription.xml)");
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    (void)FMUstate;
    return unsupported(c, "fmi2GetFMUstate");
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate)
{
    (void)FMUstate;
    return unsupported(c, "fmi2SetFMUstate");
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    (void)FMUstate;
    return unsupported(c, "fmi2FreeFMUstate");
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size)
{
    (void)FMUstate;
    (void)size;
    return unsupported(c, "fmi2SerializedFMUstateSize");
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate,
                                 fmi2Byte serializedState[], size_t size)
{
    (void)FMUstate;
    (void)serializedState;
    (void)size;
    return unsupported(c, "fmi2SerializeFMUstate");
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[],
                                   size_t size, fmi2FMUstate *FMUstate)
{
    (void)serializedState;
    (void)size;
    (void)FMUstate;
    return unsupported(c, "fmi2DeSerializeFMUstate");
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[],
                                        size_t nUnknown, const fmi2ValueReference vKnown_ref[],
                                        size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[])
{
    (void)vUnknown_ref;
    (void)nUnknown;
    (void)vKnown_ref;
    (void)nKnown;
    (void)dvKnown;
    (void)dvUnknown;
    return unsupported(c, "fmi2GetDirectionalDerivative");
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
        *value = inst->start_time + (double)inst->samples * inst->r[VR_PERIOD];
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
