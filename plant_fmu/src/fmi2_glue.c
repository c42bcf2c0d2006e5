/*
 * fmi2_glue.c - model-independent FMI 2.0 Model Exchange glue.
 *
 * Everything FMI-specific lives here: the calling-sequence state machine,
 * argument checks, logging and memory management through the importer's
 * callbacks.  The physics is reached only through model_api.h, so another
 * model (a three-link arm, say) links against this file unchanged.
 *
 * Continuous-state access is factored into get_states / set_states /
 * get_derivatives, so a later Co-Simulation fmi2DoStep can run a fixed-step
 * integrator on top of the same helpers and the same mode machine.
 *
 * Any call that returns fmi2Error puts the instance into the FMI "error"
 * state, from which only getters, fmi2Reset and fmi2FreeInstance are legal.
 * Error messages are always logged (category logStatusError); the
 * per-call trace (category logCalls) only when debug logging is on.
 */
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "fmi2Functions.h"
#include "model_api.h"

typedef enum {
    MODE_INSTANTIATED = 1 << 0,
    MODE_INITIALIZATION = 1 << 1,
    MODE_EVENT = 1 << 2,
    MODE_CONTINUOUS_TIME = 1 << 3,
    MODE_TERMINATED = 1 << 4,
    MODE_ERROR = 1 << 5
} Mode;

/* Legal modes per group of functions (FMI 2.0 ME state machine). */
#define MODES_ANY                                                                        \
    (MODE_INSTANTIATED | MODE_INITIALIZATION | MODE_EVENT | MODE_CONTINUOUS_TIME |      \
     MODE_TERMINATED | MODE_ERROR)
#define MODES_GET (MODE_INITIALIZATION | MODE_EVENT | MODE_CONTINUOUS_TIME | MODE_TERMINATED | MODE_ERROR)
#define MODES_SET (MODE_INSTANTIATED | MODE_INITIALIZATION | MODE_EVENT | MODE_CONTINUOUS_TIME)
#define MODES_NOMINALS (MODE_INSTANTIATED | MODE_EVENT | MODE_CONTINUOUS_TIME | MODE_TERMINATED | MODE_ERROR)
#define MODES_SOLVING (MODE_EVENT | MODE_CONTINUOUS_TIME)

#define LOG_BUFFER_SIZE 512

typedef struct {
    fmi2CallbackFunctions cb; /* a copy: the importer's struct may not outlive the call */
    char *name;
    Mode mode;
    fmi2Boolean log_calls;
    fmi2Real time;
    fmi2Real *r;      /* all real variables, indexed by value reference */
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
        } else if (strcmp(categories[i], "logStatusError") != 0) {
            return fail(inst, "fmi2SetDebugLogging", "unknown log category \"%s\"",
                        categories[i]);
        }
    }
    inst->log_calls = calls;
    return fmi2OK;
}

/* ------------------------------------------------ creation, destruction */

static void free_instance(Instance *inst)
{
    fmi2CallbackFreeMemory free_memory = inst->cb.freeMemory;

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
    if (type != fmi2ModelExchange) {
        log_early(cb, name, "fmi2Instantiate: %s implements Model Exchange only",
                  model_info.model_identifier);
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
    if (inst->name == NULL || inst->r == NULL) {
        log_early(functions, instanceName, "fmi2Instantiate: out of memory");
        free_instance(inst); /* freeMemory(NULL) is a no-op by the standard */
        return NULL;
    }
    strcpy(inst->name, instanceName);
    inst->mode = MODE_INSTANTIATED;
    inst->log_calls = loggingOn;
    inst->time = 0.0;
    model_set_defaults(inst->r);
    inst->stale = 1;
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

    (void)toleranceDefined; /* no internal solver: the importer integrates */
    (void)tolerance;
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
    inst->mode = MODE_EVENT;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c)
{
    Instance *inst = (Instance *)c;

    if (!admit(inst, "fmi2Terminate", MODES_SOLVING)) {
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
    model_set_defaults(inst->r);
    inst->mode = MODE_INSTANTIATED;
    inst->time = 0.0;
    inst->stale = 1;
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

    if (!admit(inst, "fmi2EnterEventMode", MODES_SOLVING)) {
        return fmi2Error;
    }
    inst->mode = MODE_EVENT;
    return fmi2OK;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *eventInfo)
{
    Instance *inst = (Instance *)c;

    if (!admit(inst, "fmi2NewDiscreteStates", MODE_EVENT)) {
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

    if (!admit(inst, "fmi2EnterContinuousTimeMode", MODE_EVENT)) {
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
    if (!admit(inst, "fmi2CompletedIntegratorStep", MODE_CONTINUOUS_TIME)) {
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

    if (!admit(inst, "fmi2SetTime", MODES_SOLVING)) {
        return fmi2Error;
    }
    inst->time = time; /* the arm is autonomous; kept for the log and a later DoStep */
    return fmi2OK;
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx)
{
    Instance *inst = (Instance *)c;

    if (!admit(inst, "fmi2SetContinuousStates", MODE_CONTINUOUS_TIME) ||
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

    if (!admit(inst, "fmi2GetDerivatives", MODES_GET) ||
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

    if (!admit(inst, "fmi2GetEventIndicators", MODES_GET) ||
        !check_state_count(inst, "fmi2GetEventIndicators", eventIndicators, ni,
                           model_info.n_event_indicators, "event indicators")) {
        return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx)
{
    Instance *inst = (Instance *)c;

    if (!admit(inst, "fmi2GetContinuousStates", MODES_GET) ||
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

    if (!admit(inst, "fmi2GetNominalsOfContinuousStates", MODES_NOMINALS) ||
        !check_state_count(inst, "fmi2GetNominalsOfContinuousStates", x_nominal, nx,
                           model_info.n_states, "nominals")) {
        return fmi2Error;
    }
    for (i = 0; i < nx; i++) {
        x_nominal[i] = 1.0; /* angles and rates are O(1) in SI units */
    }
    return fmi2OK;
}
