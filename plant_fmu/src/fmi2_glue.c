/*
 * fmi2_glue.c - model-independent FMI 2.0 glue: Model Exchange and
 * Co-Simulation.
 *
 * Everything FMI-specific lives here: the calling-sequence state machines,
 * argument checks, logging, memory management through the importer's
 * callbacks and the Co-Simulation integrator.  The physics is reached only
 * through model_api.h, so every model links against this file unchanged.
 *
 * Co-Simulation: fmi2DoStep integrates the model's state derivatives with
 * the classic fourth-order Runge-Kutta method in n equal substeps, n the
 * smallest integer with h / n <= max_internal_step (a Real parameter of the
 * model, model_info.max_step_vr).  Inputs are held constant over the step
 * (canInterpolateInputs="false").  fmi2DoStep is synchronous: it never
 * returns fmi2Pending, so stepInProgress and stepCanceled are never entered
 * and fmi2CancelStep is always an illegal call.  A step whose evaluation
 * fails (M not positive definite, non-finite state or derivative) returns
 * fmi2Discard, leaves the FMU at the start of the step and enters
 * stepFailed, where fmi2GetBooleanStatus(fmi2Terminated) is true.
 *
 * Any call that returns fmi2Error puts the instance into the FMI "error"
 * state, from which only getters, fmi2Reset and fmi2FreeInstance are legal.
 * Error messages are always logged (category logStatusError), as are
 * discarded steps and unavailable status queries (logStatusDiscard); the
 * per-call trace (category logCalls) only when debug logging is on.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "fmi2Functions.h"
#include "model_api.h"

typedef enum {
    MODE_INSTANTIATED = 1 << 0,
    MODE_INITIALIZATION = 1 << 1,
    MODE_EVENT = 1 << 2,            /* Model Exchange */
    MODE_CONTINUOUS_TIME = 1 << 3,  /* Model Exchange */
    MODE_STEP_COMPLETE = 1 << 4,    /* Co-Simulation */
    MODE_STEP_IN_PROGRESS = 1 << 5, /* Co-Simulation; never entered (no fmi2Pending) */
    MODE_STEP_FAILED = 1 << 6,      /* Co-Simulation: fmi2DoStep returned fmi2Discard */
    MODE_STEP_CANCELED = 1 << 7,    /* Co-Simulation; never entered (needs stepInProgress) */
    MODE_TERMINATED = 1 << 8,
    MODE_ERROR = 1 << 9
} Mode;

/* Legal modes per group of functions (FMI 2.0 ME and CS state machines).
 * An ME instance never reaches a CS-only mode and vice versa; functions of
 * one interface also check the instance type (admit_me, admit_cs). */
#define MODES_CS_STEPPED (MODE_STEP_COMPLETE | MODE_STEP_FAILED | MODE_STEP_CANCELED)
#define MODES_ANY                                                                        \
    (MODE_INSTANTIATED | MODE_INITIALIZATION | MODE_EVENT | MODE_CONTINUOUS_TIME |      \
     MODES_CS_STEPPED | MODE_STEP_IN_PROGRESS | MODE_TERMINATED | MODE_ERROR)
#define MODES_GET                                                                        \
    (MODE_INITIALIZATION | MODE_EVENT | MODE_CONTINUOUS_TIME | MODES_CS_STEPPED |        \
     MODE_TERMINATED | MODE_ERROR)
#define MODES_SET                                                                        \
    (MODE_INSTANTIATED | MODE_INITIALIZATION | MODE_EVENT | MODE_CONTINUOUS_TIME |      \
     MODE_STEP_COMPLETE)
#define MODES_NOMINALS (MODE_INSTANTIATED | MODE_EVENT | MODE_CONTINUOUS_TIME | MODE_TERMINATED | MODE_ERROR)
#define MODES_SOLVING (MODE_EVENT | MODE_CONTINUOUS_TIME)
#define MODES_TERMINATE (MODES_SOLVING | MODES_CS_STEPPED)
#define MODES_INPUT_DERIVATIVES (MODE_INSTANTIATED | MODE_INITIALIZATION | MODE_STEP_COMPLETE)
#define MODES_OUTPUT_DERIVATIVES (MODES_CS_STEPPED | MODE_TERMINATED | MODE_ERROR)
#define MODES_STATUS                                                                     \
    (MODE_STEP_COMPLETE | MODE_STEP_IN_PROGRESS | MODE_STEP_FAILED | MODE_TERMINATED)

#define LOG_BUFFER_SIZE 512

/* fmi2DoStep accepts a currentCommunicationPoint this close to the FMU's
 * time (relative to max(1, |time|)): masters compute it as start + k*h. */
#define TIME_TOLERANCE 1e-9
/* Guard against a runaway substep count (h / max_internal_step). */
#define MAX_SUBSTEPS 1e9

/* Co-Simulation work arrays, n_states each, in Instance.work. */
enum { WORK_STEP_START, WORK_SUBSTEP_START, WORK_STAGE_STATE, WORK_SLOPE, WORK_SUM, N_WORK };

typedef struct {
    fmi2CallbackFunctions cb; /* a copy: the importer's struct may not outlive the call */
    char *name;
    fmi2Type type;    /* fmi2ModelExchange or fmi2CoSimulation */
    Mode mode;
    fmi2Boolean log_calls;
    fmi2Real time;    /* ME: last fmi2SetTime; CS: end of the last completed step */
    fmi2Real *r;      /* all real variables, indexed by value reference */
    fmi2Real *work;   /* N_WORK arrays of n_states reals for fmi2DoStep */
    int stale;        /* inputs/states/parameters changed since the last model_compute */
} Instance;

/* ---------------------------------------------------------------- logging */

/* The logger takes a printf format; double every '%' so a message is never
 * re-interpreted, whether or not the importer formats it. */
static void escape_percent(const char *in, char *out, size_t size)
{
    size_t j = 0;

    for (; *in != '\0' && j + 2 < size; in++) {
        out[j++] = *in;
        if (*in == '%') {
            out[j++] = '%';
        }
    }
    out[j] = '\0';
}

static void emit(const fmi2CallbackFunctions *cb, fmi2String name, fmi2Status status,
                 fmi2String category, const char *fmt, va_list args)
{
    char raw[LOG_BUFFER_SIZE];
    char escaped[2 * LOG_BUFFER_SIZE];

    vsnprintf(raw, sizeof raw, fmt, args);
    escape_percent(raw, escaped, sizeof escaped);
    cb->logger(cb->componentEnvironment, name, status, category, escaped);
}

static void log_discard(const Instance *inst, const char *fmt, ...)
{
    va_list args;

    va_start(args, fmt);
    emit(&inst->cb, inst->name, fmi2Discard, "logStatusDiscard", fmt, args);
    va_end(args);
}

/* Log before an instance exists (fmi2Instantiate argument errors). */
static void log_early(const fmi2CallbackFunctions *cb, fmi2String name, const char *fmt, ...)
{
    va_list args;

    va_start(args, fmt);
    emit(cb, name != NULL ? name : "?", fmi2Error, "logStatusError", fmt, args);
    va_end(args);
}

/* Trace a call (category logCalls); function names contain no '%'. */
static void log_call(const Instance *inst, const char *fn)
{
    if (inst->log_calls) {
        inst->cb.logger(inst->cb.componentEnvironment, inst->name, fmi2OK, "logCalls", fn);
    }
}

/* Log an error, move the instance to the error state and return fmi2Error. */
static fmi2Status fail(Instance *inst, const char *fn, const char *fmt, ...)
{
    char what[LOG_BUFFER_SIZE];
    va_list args;

    va_start(args, fmt);
    vsnprintf(what, sizeof what, fmt, args);
    va_end(args);
    log_early(&inst->cb, inst->name, "%s: %s", fn, what);
    inst->mode = MODE_ERROR;
    return fmi2Error;
}

/* Log a discarded step or an unavailable status query (always logged,
 * category logStatusDiscard) and return fmi2Discard; the mode is kept. */
static fmi2Status discard(Instance *inst, const char *fn, const char *fmt, ...)
{
    char what[LOG_BUFFER_SIZE];
    va_list args;

    va_start(args, fmt);
    vsnprintf(what, sizeof what, fmt, args);
    va_end(args);
    log_discard(inst, "%s: %s", fn, what);
    return fmi2Discard;
}

/* ------------------------------------------------------- state machine */

static const char *mode_name(Mode mode)
{
    switch (mode) {
    case MODE_INSTANTIATED:
        return "instantiated";
    case MODE_INITIALIZATION:
        return "initialization mode";
    case MODE_EVENT:
        return "event mode";
    case MODE_CONTINUOUS_TIME:
        return "continuous-time mode";
    case MODE_STEP_COMPLETE:
        return "step complete";
    case MODE_STEP_IN_PROGRESS:
        return "step in progress";
    case MODE_STEP_FAILED:
        return "step failed";
    case MODE_STEP_CANCELED:
        return "step canceled";
    case MODE_TERMINATED:
        return "terminated";
    case MODE_ERROR:
        return "error state";
    }
    return "unknown state";
}

/* Admit a call only in the given modes; a NULL instance cannot be logged. */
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

static const char *interface_name(fmi2Type type)
{
    return type == fmi2CoSimulation ? "Co-Simulation" : "Model Exchange";
}

/* Admit a function of one interface only for an instance of that type. */
static int admit_interface(Instance *inst, const char *fn, unsigned int modes, fmi2Type type)
{
    if (inst != NULL && inst->type != type) {
        fail(inst, fn, "a %s function, but this is a %s instance", interface_name(type),
             interface_name(inst->type));
        return 0;
    }
    return admit(inst, fn, modes);
}

static int admit_me(Instance *inst, const char *fn, unsigned int modes)
{
    return admit_interface(inst, fn, modes, fmi2ModelExchange);
}

static int admit_cs(Instance *inst, const char *fn, unsigned int modes)
{
    return admit_interface(inst, fn, modes, fmi2CoSimulation);
}

/* -------------------------------------------------- model evaluation */

/* Bring outputs and derivatives up to date.  In initialization mode the
 * states are still calculated from their start parameters, so redo that. */
static fmi2Status refresh(Instance *inst, const char *fn)
{
    const char *why;

    if (!inst->stale) {
        return fmi2OK;
    }
    if (inst->mode == MODE_INITIALIZATION) {
        model_initialize(inst->r);
    }
    why = model_compute(inst->r);
    if (why != NULL) {
        return fail(inst, fn, "%s", why);
    }
    inst->stale = 0;
    return fmi2OK;
}

static int check_vrs(Instance *inst, const char *fn, const fmi2ValueReference vr[], size_t nvr)
{
    size_t i;

    if (nvr > 0 && vr == NULL) {
        fail(inst, fn, "vr is NULL but nvr = %lu", (unsigned long)nvr);
        return 0;
    }
    for (i = 0; i < nvr; i++) {
        if (vr[i] >= model_info.n_reals) {
            fail(inst, fn, "value reference %u is out of range (0 .. %lu)", vr[i],
                 (unsigned long)model_info.n_reals - 1);
            return 0;
        }
    }
    return 1;
}

/* May this variable be set in the current mode (FMI 2.0 rules for
 * parameters with initial="exact", inputs and their variability)? */
static int settable(const Instance *inst, const ModelRealVariable *v)
{
    switch (inst->mode) {
    case MODE_INSTANTIATED:
    case MODE_INITIALIZATION:
        return v->causality == CAUSALITY_PARAMETER || v->causality == CAUSALITY_INPUT;
    case MODE_EVENT:
    case MODE_STEP_COMPLETE:
        return v->causality == CAUSALITY_INPUT ||
               (v->causality == CAUSALITY_PARAMETER && v->variability == VARIABILITY_TUNABLE);
    case MODE_CONTINUOUS_TIME:
        return v->causality == CAUSALITY_INPUT && v->variability == VARIABILITY_CONTINUOUS;
    default:
        return 0;
    }
}

/* Reject a value array that is NULL while values are requested. */
static int check_values(Instance *inst, const char *fn, const void *values, size_t n)
{
    if (n > 0 && values == NULL) {
        fail(inst, fn, "value array is NULL but its length is %lu", (unsigned long)n);
        return 0;
    }
    return 1;
}

/* The model has only real variables; any other typed access is an error
 * unless it asks for nothing. */
static fmi2Status no_variables_of_type(Instance *inst, const char *fn, unsigned int modes,
                                       const char *type, size_t nvr)
{
    if (!admit(inst, fn, modes)) {
        return fmi2Error;
    }
    if (nvr > 0) {
        return fail(inst, fn, "this model has no %s variables", type);
    }
    return fmi2OK;
}

static int check_state_count(Instance *inst, const char *fn, const void *array, size_t n,
                             size_t expected, const char *what)
{
    if (n != expected) {
        fail(inst, fn, "expected %lu %s, got %lu", (unsigned long)expected, what,
             (unsigned long)n);
        return 0;
    }
    return check_values(inst, fn, array, n);
}

static void get_states(const Instance *inst, fmi2Real x[])
{
    size_t i;

    for (i = 0; i < model_info.n_states; i++) {
        x[i] = inst->r[model_info.state_vrs[i]];
    }
}

static void set_states(Instance *inst, const fmi2Real x[])
{
    size_t i;

    for (i = 0; i < model_info.n_states; i++) {
        inst->r[model_info.state_vrs[i]] = x[i];
    }
    inst->stale = 1;
}

static void get_derivatives(const Instance *inst, fmi2Real dx[])
{
    size_t i;

    for (i = 0; i < model_info.n_states; i++) {
        dx[i] = inst->r[model_info.derivative_vrs[i]];
    }
}

/* ------------------------------------- Co-Simulation: the RK4 integrator */

static fmi2Real *work(const Instance *inst, int which)
{
    return inst->work + (size_t)which * model_info.n_states;
}

/* Evaluate the model at state x and return its derivatives in dx.  NULL on
 * success, otherwise why not; the model is left evaluated at x. */
static const char *evaluate(Instance *inst, const fmi2Real x[], fmi2Real dx[])
{
    const char *why;
    size_t i;

    set_states(inst, x);
    why = model_compute(inst->r);
    if (why != NULL) {
        return why;
    }
    inst->stale = 0;
    get_derivatives(inst, dx);
    for (i = 0; i < model_info.n_states; i++) {
        if (!isfinite(x[i]) || !isfinite(dx[i])) {
            return "a state or its derivative is not finite (the solution diverged)";
        }
    }
    return NULL;
}

/* x = base + a * slope */
static void axpy(fmi2Real x[], const fmi2Real base[], fmi2Real a, const fmi2Real slope[])
{
    size_t i;

    for (i = 0; i < model_info.n_states; i++) {
        x[i] = base[i] + a * slope[i];
    }
}

/* One classic RK4 substep of length dt, inputs held.  Precondition: the
 * model is evaluated at the current state (its derivatives are k1).  On
 * success the model is evaluated at the new state. */
static const char *rk4_substep(Instance *inst, fmi2Real dt)
{
    fmi2Real *x0 = work(inst, WORK_SUBSTEP_START);
    fmi2Real *x = work(inst, WORK_STAGE_STATE);
    fmi2Real *k = work(inst, WORK_SLOPE);
    fmi2Real *sum = work(inst, WORK_SUM);
    const char *why;
    size_t i;

    get_states(inst, x0);
    get_derivatives(inst, k); /* k1 */
    for (i = 0; i < model_info.n_states; i++) {
        sum[i] = k[i];
    }
    axpy(x, x0, 0.5 * dt, k);
    if ((why = evaluate(inst, x, k)) != NULL) { /* k2 */
        return why;
    }
    for (i = 0; i < model_info.n_states; i++) {
        sum[i] += 2.0 * k[i];
    }
    axpy(x, x0, 0.5 * dt, k);
    if ((why = evaluate(inst, x, k)) != NULL) { /* k3 */
        return why;
    }
    for (i = 0; i < model_info.n_states; i++) {
        sum[i] += 2.0 * k[i];
    }
    axpy(x, x0, dt, k);
    if ((why = evaluate(inst, x, k)) != NULL) { /* k4 */
        return why;
    }
    for (i = 0; i < model_info.n_states; i++) {
        sum[i] += k[i];
    }
    axpy(x, x0, dt / 6.0, sum);
    return evaluate(inst, x, k);
}

/* Number of equal substeps for a communication step h: the smallest n with
 * h / n <= max_step, allowing for rounding in h (h = max_step gives 1).
 * Returns 0 if n would exceed MAX_SUBSTEPS. */
static unsigned long substeps(fmi2Real h, fmi2Real max_step)
{
    const double n = ceil(h / max_step * (1.0 - 1e-12));

    if (!(n <= MAX_SUBSTEPS)) {
        return 0;
    }
    return n < 1.0 ? 1UL : (unsigned long)n;
}

/* Integrate from the current state over h in n substeps.  On failure the
 * FMU is put back to the state it had at the start. */
static const char *integrate(Instance *inst, fmi2Real h, unsigned long n)
{
    fmi2Real *start = work(inst, WORK_STEP_START);
    const char *why;
    unsigned long i;

    get_states(inst, start);
    why = evaluate(inst, start, work(inst, WORK_SLOPE));
    for (i = 0; i < n && why == NULL; i++) {
        why = rk4_substep(inst, h / (fmi2Real)n);
    }
    if (why != NULL) {
        set_states(inst, start); /* stale: GetReal re-evaluates at the start */
    }
    return why;
}

/* -------------------------------------------- inquiry and logging setup */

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
    fmi2Boolean calls;

    if (!admit(inst, "fmi2SetDebugLogging", MODES_ANY)) {
        return fmi2Error;
    }
    if (!check_values(inst, "fmi2SetDebugLogging", categories, nCategories)) {
        return fmi2Error;
    }
    /* No categories: switch all; otherwise only the listed ones change. */
    calls = nCategories == 0 ? loggingOn : inst->log_calls;
    for (i = 0; i < nCategories; i++) {
        if (categories[i] == NULL) {
            return fail(inst, "fmi2SetDebugLogging", "category %lu is NULL", (unsigned long)i);
        }
        if (strcmp(categories[i], "logCalls") == 0) {
            calls = loggingOn;
        } else if (strcmp(categories[i], "logStatusError") != 0 &&
                   strcmp(categories[i], "logStatusDiscard") != 0) {
            return fail(inst, "fmi2SetDebugLogging", "unknown log category \"%s\"",
                        categories[i]);
        }
    }
    inst->log_calls = calls;
    return fmi2OK;
}

/* ------------------------------------------------ creation, destruction */

static void set_start_values(Instance *inst)
{
    size_t i;

    for (i = 0; i < model_info.n_reals; i++) {
        inst->r[i] = model_info.reals[i].start;
    }
    inst->stale = 1;
}

static void free_instance(Instance *inst)
{
    fmi2CallbackFreeMemory free_memory = inst->cb.freeMemory;

    free_memory(inst->work);
    free_memory(inst->r);
    free_memory(inst->name);
    free_memory(inst);
}

static int valid_callbacks(const fmi2CallbackFunctions *cb, fmi2String name)
{
    if (cb == NULL || cb->logger == NULL) {
        return 0; /* nobody to tell */
    }
    if (cb->allocateMemory == NULL || cb->freeMemory == NULL) {
        log_early(cb, name, "fmi2Instantiate: allocateMemory and freeMemory must not be NULL");
        return 0;
    }
    return 1;
}

static int valid_instantiation(const fmi2CallbackFunctions *cb, fmi2String name,
                               fmi2Type type, fmi2String guid)
{
    if (name == NULL || name[0] == '\0') {
        log_early(cb, name, "fmi2Instantiate: instanceName must be a non-empty string");
        return 0;
    }
    if (type != fmi2ModelExchange && !(type == fmi2CoSimulation && model_info.co_simulation)) {
        log_early(cb, name, "fmi2Instantiate: %s does not implement fmuType %d (%s)",
                  model_info.model_identifier, (int)type,
                  model_info.co_simulation ? "Model Exchange and Co-Simulation only"
                                           : "Model Exchange only");
        return 0;
    }
    if (guid == NULL || strcmp(guid, model_info.guid) != 0) {
        log_early(cb, name, "fmi2Instantiate: wrong GUID \"%s\", expected \"%s\"",
                  guid != NULL ? guid : "(NULL)", model_info.guid);
        return 0;
    }
    return 1;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn)
{
    Instance *inst;

    (void)fmuResourceLocation; /* the model needs no resources */
    (void)visible;
    if (!valid_callbacks(functions, instanceName) ||
        !valid_instantiation(functions, instanceName, fmuType, fmuGUID)) {
        return NULL;
    }
    inst = (Instance *)functions->allocateMemory(1, sizeof(Instance));
    if (inst == NULL) {
        log_early(functions, instanceName, "fmi2Instantiate: out of memory");
        return NULL;
    }
    inst->cb = *functions;
    inst->name = (char *)functions->allocateMemory(strlen(instanceName) + 1, 1);
    inst->r = (fmi2Real *)functions->allocateMemory(model_info.n_reals, sizeof(fmi2Real));
    inst->work = (fmi2Real *)functions->allocateMemory(N_WORK * model_info.n_states + 1,
                                                       sizeof(fmi2Real));
    if (inst->name == NULL || inst->r == NULL || inst->work == NULL) {
        log_early(functions, instanceName, "fmi2Instantiate: out of memory");
        free_instance(inst); /* freeMemory(NULL) is a no-op by the standard */
        return NULL;
    }
    strcpy(inst->name, instanceName);
    inst->type = fmuType;
    inst->mode = MODE_INSTANTIATED;
    inst->log_calls = loggingOn;
    inst->time = 0.0;
    set_start_values(inst);
    log_call(inst, "fmi2Instantiate");
    return inst;
}

void fmi2FreeInstance(fmi2Component c)
{
    Instance *inst = (Instance *)c;

    if (inst == NULL) {
        return;
    }
    log_call(inst, "fmi2FreeInstance");
    free_instance(inst);
}

/* ------------------------------------- initialization, termination, reset */

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    Instance *inst = (Instance *)c;

    (void)toleranceDefined; /* ME: the importer integrates; CS: fixed-step RK4, */
    (void)tolerance;        /* accuracy set by max_internal_step, not a tolerance */
    if (!admit(inst, "fmi2SetupExperiment", MODE_INSTANTIATED)) {
        return fmi2Error;
    }
    if (stopTimeDefined && stopTime < startTime) {
        return fail(inst, "fmi2SetupExperiment", "stopTime %g is before startTime %g",
                    stopTime, startTime);
    }
    inst->time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    Instance *inst = (Instance *)c;

    if (!admit(inst, "fmi2EnterInitializationMode", MODE_INSTANTIATED)) {
        return fmi2Error;
    }
    inst->mode = MODE_INITIALIZATION;
    inst->stale = 1;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    Instance *inst = (Instance *)c;

    if (!admit(inst, "fmi2ExitInitializationMode", MODE_INITIALIZATION)) {
        return fmi2Error;
    }
    inst->stale = 1; /* states take their final initial values now */
    if (refresh(inst, "fmi2ExitInitializationMode") != fmi2OK) {
        return fmi2Error;
    }
    if (inst->type == fmi2CoSimulation) {
        const fmi2Real max_step = inst->r[model_info.max_step_vr];

        if (!(max_step > 0.0 && isfinite(max_step))) {
            return fail(inst, "fmi2ExitInitializationMode", "%s must be positive and finite, got %g",
                        model_info.reals[model_info.max_step_vr].name, max_step);
        }
        inst->mode = MODE_STEP_COMPLETE;
    } else {
        inst->mode = MODE_EVENT;
    }
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c)
{
    Instance *inst = (Instance *)c;

    if (!admit(inst, "fmi2Terminate", MODES_TERMINATE)) {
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
    inst->time = 0.0;
    return fmi2OK;
}

/* ------------------------------------------------------ real variables */

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[])
{
    Instance *inst = (Instance *)c;
    size_t i;

    if (!admit(inst, "fmi2GetReal", MODES_GET) || !check_vrs(inst, "fmi2GetReal", vr, nvr) ||
        !check_values(inst, "fmi2GetReal", value, nvr)) {
        return fmi2Error;
    }
    if (refresh(inst, "fmi2GetReal") != fmi2OK) {
        return fmi2Error;
    }
    for (i = 0; i < nvr; i++) {
        value[i] = inst->r[vr[i]];
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[])
{
    Instance *inst = (Instance *)c;
    size_t i;

    if (!admit(inst, "fmi2SetReal", MODES_SET) || !check_vrs(inst, "fmi2SetReal", vr, nvr) ||
        !check_values(inst, "fmi2SetReal", value, nvr)) {
        return fmi2Error;
    }
    /* Check every reference before writing any, so a rejected call
     * leaves the model unchanged. */
    for (i = 0; i < nvr; i++) {
        const ModelRealVariable *v = &model_info.reals[vr[i]];
        if (!settable(inst, v)) {
            return fail(inst, "fmi2SetReal", "variable \"%s\" (vr %u) cannot be set in %s",
                        v->name, vr[i], mode_name(inst->mode));
        }
    }
    for (i = 0; i < nvr; i++) {
        inst->r[vr[i]] = value[i];
    }
    inst->stale = 1;
    return fmi2OK;
}

/* ------------------------------------ integer, boolean, string: none here */

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[])
{
    (void)vr;
    (void)value;
    return no_variables_of_type((Instance *)c, "fmi2GetInteger", MODES_GET, "Integer", nvr);
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[])
{
    (void)vr;
    (void)value;
    return no_variables_of_type((Instance *)c, "fmi2GetBoolean", MODES_GET, "Boolean", nvr);
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[])
{
    (void)vr;
    (void)value;
    return no_variables_of_type((Instance *)c, "fmi2GetString", MODES_GET, "String", nvr);
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[])
{
    (void)vr;
    (void)value;
    return no_variables_of_type((Instance *)c, "fmi2SetInteger", MODES_SET, "Integer", nvr);
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[])
{
    (void)vr;
    (void)value;
    return no_variables_of_type((Instance *)c, "fmi2SetBoolean", MODES_SET, "Boolean", nvr);
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[])
{
    (void)vr;
    (void)value;
    return no_variables_of_type((Instance *)c, "fmi2SetString", MODES_SET, "String", nvr);
}

/* ------------------- FMU state and directional derivatives: not offered */

/* modelDescription.xml declares canGetAndSetFMUstate="false",
 * canSerializeFMUstate="false" and providesDirectionalDerivative="false". */
static fmi2Status unsupported(fmi2Component c, const char *fn, const char *capability)
{
    Instance *inst = (Instance *)c;

    if (!admit(inst, fn, MODES_ANY)) {
        return fmi2Error;
    }
    return fail(inst, fn, "not supported (%s=\"false\" in modelDescription.xml)", capability);
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    (void)FMUstate;
    return unsupported(c, "fmi2GetFMUstate", "canGetAndSetFMUstate");
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate)
{
    (void)FMUstate;
    return unsupported(c, "fmi2SetFMUstate", "canGetAndSetFMUstate");
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    (void)FMUstate;
    return unsupported(c, "fmi2FreeFMUstate", "canGetAndSetFMUstate");
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size)
{
    (void)FMUstate;
    (void)size;
    return unsupported(c, "fmi2SerializedFMUstateSize", "canSerializeFMUstate");
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate,
                                 fmi2Byte serializedState[], size_t size)
{
    (void)FMUstate;
    (void)serializedState;
    (void)size;
    return unsupported(c, "fmi2SerializeFMUstate", "canSerializeFMUstate");
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[],
                                   size_t size, fmi2FMUstate *FMUstate)
{
    (void)serializedState;
    (void)size;
    (void)FMUstate;
    return unsupported(c, "fmi2DeSerializeFMUstate", "canSerializeFMUstate");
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
    return unsupported(c, "fmi2GetDirectionalDerivative", "providesDirectionalDerivative");
}

/* ------------------------------------------------ Model Exchange: modes */

fmi2Status fmi2EnterEventMode(fmi2Component c)
{
    Instance *inst = (Instance *)c;

    if (!admit_me(inst, "fmi2EnterEventMode", MODES_SOLVING)) {
        return fmi2Error;
    }
    inst->mode = MODE_EVENT;
    return fmi2OK;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *eventInfo)
{
    Instance *inst = (Instance *)c;

    if (!admit_me(inst, "fmi2NewDiscreteStates", MODE_EVENT)) {
        return fmi2Error;
    }
    if (eventInfo == NULL) {
        return fail(inst, "fmi2NewDiscreteStates", "eventInfo is NULL");
    }
    /* No discrete states, no time events: the event iteration ends at once. */
    eventInfo->newDiscreteStatesNeeded = fmi2False;
    eventInfo->terminateSimulation = fmi2False;
    eventInfo->nominalsOfContinuousStatesChanged = fmi2False;
    eventInfo->valuesOfContinuousStatesChanged = fmi2False;
    eventInfo->nextEventTimeDefined = fmi2False;
    eventInfo->nextEventTime = 0.0;
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c)
{
    Instance *inst = (Instance *)c;

    if (!admit_me(inst, "fmi2EnterContinuousTimeMode", MODE_EVENT)) {
        return fmi2Error;
    }
    inst->mode = MODE_CONTINUOUS_TIME;
    return fmi2OK;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c,
                                       fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode,
                                       fmi2Boolean *terminateSimulation)
{
    Instance *inst = (Instance *)c;

    (void)noSetFMUStatePriorToCurrentPoint;
    if (!admit_me(inst, "fmi2CompletedIntegratorStep", MODE_CONTINUOUS_TIME)) {
        return fmi2Error;
    }
    if (enterEventMode == NULL || terminateSimulation == NULL) {
        return fail(inst, "fmi2CompletedIntegratorStep",
                    "enterEventMode and terminateSimulation must not be NULL");
    }
    *enterEventMode = fmi2False;
    *terminateSimulation = fmi2False;
    return fmi2OK;
}

/* --------------------------------------- Model Exchange: time and states */

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time)
{
    Instance *inst = (Instance *)c;

    if (!admit_me(inst, "fmi2SetTime", MODES_SOLVING)) {
        return fmi2Error;
    }
    inst->time = time; /* the models are autonomous: kept, not used */
    return fmi2OK;
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx)
{
    Instance *inst = (Instance *)c;

    if (!admit_me(inst, "fmi2SetContinuousStates", MODE_CONTINUOUS_TIME) ||
        !check_state_count(inst, "fmi2SetContinuousStates", x, nx, model_info.n_states,
                           "states")) {
        return fmi2Error;
    }
    set_states(inst, x);
    return fmi2OK;
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx)
{
    Instance *inst = (Instance *)c;

    if (!admit_me(inst, "fmi2GetDerivatives", MODES_GET) ||
        !check_state_count(inst, "fmi2GetDerivatives", derivatives, nx, model_info.n_states,
                           "derivatives")) {
        return fmi2Error;
    }
    if (refresh(inst, "fmi2GetDerivatives") != fmi2OK) {
        return fmi2Error;
    }
    get_derivatives(inst, derivatives);
    return fmi2OK;
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[], size_t ni)
{
    Instance *inst = (Instance *)c;

    if (!admit_me(inst, "fmi2GetEventIndicators", MODES_GET) ||
        !check_state_count(inst, "fmi2GetEventIndicators", eventIndicators, ni,
                           model_info.n_event_indicators, "event indicators")) {
        return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx)
{
    Instance *inst = (Instance *)c;

    if (!admit_me(inst, "fmi2GetContinuousStates", MODES_GET) ||
        !check_state_count(inst, "fmi2GetContinuousStates", x, nx, model_info.n_states,
                           "states")) {
        return fmi2Error;
    }
    if (refresh(inst, "fmi2GetContinuousStates") != fmi2OK) {
        return fmi2Error;
    }
    get_states(inst, x);
    return fmi2OK;
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx)
{
    Instance *inst = (Instance *)c;
    size_t i;

    if (!admit_me(inst, "fmi2GetNominalsOfContinuousStates", MODES_NOMINALS) ||
        !check_state_count(inst, "fmi2GetNominalsOfContinuousStates", x_nominal, nx,
                           model_info.n_states, "nominals")) {
        return fmi2Error;
    }
    for (i = 0; i < nx; i++) {
        x_nominal[i] = 1.0; /* angles and rates are O(1) in SI units */
    }
    return fmi2OK;
}

/* ------------------------------------------------- Co-Simulation: steps */

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    Instance *inst = (Instance *)c;
    const fmi2Real t = currentCommunicationPoint;
    const fmi2Real h = communicationStepSize;
    unsigned long n;
    const char *why;

    (void)noSetFMUStatePriorToCurrentPoint; /* no FMU state get/set: nothing to keep */
    if (!admit_cs(inst, "fmi2DoStep", MODE_STEP_COMPLETE)) {
        return fmi2Error;
    }
    if (!(h > 0.0 && isfinite(h))) {
        return fail(inst, "fmi2DoStep", "communicationStepSize must be positive and finite, got %g",
                    h);
    }
    if (!(fabs(t - inst->time) <= TIME_TOLERANCE * fmax(1.0, fabs(inst->time)))) {
        return fail(inst, "fmi2DoStep",
                    "currentCommunicationPoint %.17g is not the FMU's time %.17g", t, inst->time);
    }
    n = substeps(h, inst->r[model_info.max_step_vr]);
    if (n == 0) {
        return fail(inst, "fmi2DoStep", "step %g needs more than %g substeps of %s = %g", h,
                    MAX_SUBSTEPS, model_info.reals[model_info.max_step_vr].name,
                    inst->r[model_info.max_step_vr]);
    }
    why = integrate(inst, h, n);
    if (why != NULL) {
        inst->mode = MODE_STEP_FAILED;
        return discard(inst, "fmi2DoStep", "step from t = %.17g discarded, FMU left at t: %s",
                       t, why);
    }
    inst->time = t + h;
    return fmi2OK;
}

/* fmi2DoStep never returns fmi2Pending, so stepInProgress is never entered
 * and this call is always illegal (logged as such by admit_cs). */
fmi2Status fmi2CancelStep(fmi2Component c)
{
    return admit_cs((Instance *)c, "fmi2CancelStep", MODE_STEP_IN_PROGRESS) ? fmi2OK : fmi2Error;
}

/* ------------------------------------------------ Co-Simulation: status */

static int admit_status(Instance *inst, const char *fn, const void *value)
{
    if (!admit_cs(inst, fn, MODES_STATUS)) {
        return 0;
    }
    if (value == NULL) {
        fail(inst, fn, "value is NULL");
        return 0;
    }
    return 1;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    Instance *inst = (Instance *)c;

    if (!admit_status(inst, "fmi2GetStatus", value)) {
        return fmi2Error;
    }
    return discard(inst, "fmi2GetStatus", "status kind %d is not available: fmi2DoStep is "
                   "synchronous and never returns fmi2Pending", (int)s);
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    Instance *inst = (Instance *)c;

    if (!admit_status(inst, "fmi2GetRealStatus", value)) {
        return fmi2Error;
    }
    if (s != fmi2LastSuccessfulTime) {
        return discard(inst, "fmi2GetRealStatus", "status kind %d is not a Real status", (int)s);
    }
    *value = inst->time;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    Instance *inst = (Instance *)c;

    if (!admit_status(inst, "fmi2GetIntegerStatus", value)) {
        return fmi2Error;
    }
    return discard(inst, "fmi2GetIntegerStatus", "status kind %d is not an Integer status",
                   (int)s);
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    Instance *inst = (Instance *)c;

    if (!admit_status(inst, "fmi2GetBooleanStatus", value)) {
        return fmi2Error;
    }
    if (s != fmi2Terminated) {
        return discard(inst, "fmi2GetBooleanStatus", "status kind %d is not a Boolean status",
                       (int)s);
    }
    /* after a discarded step the FMU cannot continue: it wants to terminate */
    *value = inst->mode == MODE_STEP_FAILED ? fmi2True : fmi2False;
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    Instance *inst = (Instance *)c;

    if (!admit_status(inst, "fmi2GetStringStatus", value)) {
        return fmi2Error;
    }
    return discard(inst, "fmi2GetStringStatus", "status kind %d is not available: fmi2DoStep "
                   "is synchronous and never returns fmi2Pending", (int)s);
}

/* ------------------------- Co-Simulation: input and output derivatives */

/* modelDescription.xml declares canInterpolateInputs="false" and
 * maxOutputDerivativeOrder="0": only empty requests succeed. */
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                       size_t nvr, const fmi2Integer order[],
                                       const fmi2Real value[])
{
    Instance *inst = (Instance *)c;

    (void)vr;
    (void)order;
    (void)value;
    if (!admit_cs(inst, "fmi2SetRealInputDerivatives", MODES_INPUT_DERIVATIVES)) {
        return fmi2Error;
    }
    if (nvr > 0) {
        return fail(inst, "fmi2SetRealInputDerivatives",
                    "not supported (canInterpolateInputs=\"false\" in modelDescription.xml): "
                    "inputs are held constant over a step");
    }
    return fmi2OK;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                        size_t nvr, const fmi2Integer order[],
                                        fmi2Real value[])
{
    Instance *inst = (Instance *)c;

    (void)vr;
    (void)order;
    (void)value;
    if (!admit_cs(inst, "fmi2GetRealOutputDerivatives", MODES_OUTPUT_DERIVATIVES)) {
        return fmi2Error;
    }
    if (nvr > 0) {
        return fail(inst, "fmi2GetRealOutputDerivatives",
                    "not supported (maxOutputDerivativeOrder=\"0\" in modelDescription.xml)");
    }
    return fmi2OK;
}
