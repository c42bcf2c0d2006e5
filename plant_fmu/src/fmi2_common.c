/*
 * fmi2_common.c - the FMI 2.0 functions and helpers both interfaces share:
 * instantiation and freeing, the initialization calling sequence,
 * termination and reset, getters and setters, debug logging, the FMU
 * state (get, set, serialize; offered when model_info.fmu_state says so) and
 * the directional derivatives, declared "false".  Model Exchange and
 * Co-Simulation only functions are in fmi2_model_exchange.c and
 * fmi2_co_simulation.c.
 *
 * Any call that returns fmi2Error puts the instance into the FMI "error"
 * state, from which only getters, fmi2Reset and fmi2FreeInstance are legal.
 * Error messages are always logged (category logStatusError), as are
 * discarded steps and unavailable status queries (logStatusDiscard); the
 * per-call trace (category logCalls) only when debug logging is on.
 */
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "fmi2_instance.h"

#define LOG_BUFFER_SIZE 512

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

/* Log "fn: what", `what` formatted from `fmt` and `args`: as an error (fail) or,
 * for fmi2Discard, as a discard (discard). */
static void log_outcome(const Instance *inst, fmi2Status status, const char *fn,
                        const char *fmt, va_list args)
{
    char what[LOG_BUFFER_SIZE];

    vsnprintf(what, sizeof what, fmt, args);
    if (status == fmi2Discard) {
        log_discard(inst, "%s: %s", fn, what);
    } else {
        log_early(&inst->cb, inst->name, "%s: %s", fn, what);
    }
}

/* Log an error, move the instance to the error state and return fmi2Error. */
fmi2Status fail(Instance *inst, const char *fn, const char *fmt, ...)
{
    va_list args;

    va_start(args, fmt);
    log_outcome(inst, fmi2Error, fn, fmt, args);
    va_end(args);
    inst->mode = MODE_ERROR;
    return fmi2Error;
}

/* Log a discarded step or an unavailable status query (always logged,
 * category logStatusDiscard) and return fmi2Discard; the mode is kept. */
fmi2Status discard(Instance *inst, const char *fn, const char *fmt, ...)
{
    va_list args;

    va_start(args, fmt);
    log_outcome(inst, fmi2Discard, fn, fmt, args);
    va_end(args);
    return fmi2Discard;
}

/* ------------------------------------------------------- state machine */

const char *mode_name(Mode mode)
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
int admit(Instance *inst, const char *fn, unsigned int modes)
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

int admit_me(Instance *inst, const char *fn, unsigned int modes)
{
    return admit_interface(inst, fn, modes, fmi2ModelExchange);
}

int admit_cs(Instance *inst, const char *fn, unsigned int modes)
{
    return admit_interface(inst, fn, modes, fmi2CoSimulation);
}

fmi2Status enter_mode(fmi2Component c, const char *fn, AdmitCall admit_call,
                      unsigned int modes, Mode next)
{
    Instance *inst = (Instance *)c;

    if (!admit_call(inst, fn, modes)) {
        return fmi2Error;
    }
    inst->mode = next;
    return fmi2OK;
}

/* -------------------------------------------------- model evaluation */

/* Bring outputs and derivatives up to date.  In initialization mode the
 * states are still calculated from their start parameters, so redo that. */
fmi2Status refresh(Instance *inst, const char *fn)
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

static ModelType type_of(unsigned int vr)
{
    return model_info.types != NULL ? model_info.types[vr] : MODEL_REAL;
}

static const char *type_name(ModelType type)
{
    return type == MODEL_INTEGER ? "Integer" : type == MODEL_BOOLEAN ? "Boolean" : "Real";
}

/* Check value references: in range and of the accessed FMI type. */
static int check_vrs(Instance *inst, const char *fn, const fmi2ValueReference vr[], size_t nvr,
                     ModelType type)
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
        if (type_of(vr[i]) != type) {
            fail(inst, fn, "%s (vr %u) is not a %s variable", model_info.reals[vr[i]].name,
                 vr[i], type_name(type));
            return 0;
        }
    }
    return 1;
}

static int has_variables_of_type(ModelType type)
{
    size_t i;

    for (i = 0; i < model_info.n_reals; i++) {
        if (type_of((unsigned int)i) == type) {
            return 1;
        }
    }
    return 0;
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

/* Check every reference before writing any, so a rejected call leaves the model unchanged. */
static int check_settable(Instance *inst, const char *fn, const fmi2ValueReference vr[],
                          size_t nvr)
{
    size_t i;

    for (i = 0; i < nvr; i++) {
        const ModelRealVariable *v = &model_info.reals[vr[i]];
        if (!settable(inst, v)) {
            fail(inst, fn, "variable \"%s\" (vr %u) cannot be set in %s", v->name, vr[i],
                 mode_name(inst->mode));
            return 0;
        }
    }
    return 1;
}

/* Reject a value array that is NULL while values are requested. */
int check_values(Instance *inst, const char *fn, const void *values, size_t n)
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

int check_state_count(Instance *inst, const char *fn, const void *array, size_t n,
                             size_t expected, const char *what)
{
    if (n != expected) {
        fail(inst, fn, "expected %lu %s, got %lu", (unsigned long)expected, what,
             (unsigned long)n);
        return 0;
    }
    return check_values(inst, fn, array, n);
}

void get_states(const Instance *inst, fmi2Real x[])
{
    size_t i;

    for (i = 0; i < model_info.n_states; i++) {
        x[i] = inst->r[model_info.state_vrs[i]];
    }
}

void set_states(Instance *inst, const fmi2Real x[])
{
    size_t i;

    for (i = 0; i < model_info.n_states; i++) {
        inst->r[model_info.state_vrs[i]] = x[i];
    }
    inst->stale = 1;
}

void get_derivatives(const Instance *inst, fmi2Real dx[])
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

static void free_states(Instance *inst); /* with the FMU state, below */

static void free_instance(Instance *inst)
{
    fmi2CallbackFreeMemory free_memory = inst->cb.freeMemory;

    free_states(inst);
    free_memory(inst->data);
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
    if (!(type == fmi2ModelExchange && !model_info.co_simulation_only) &&
        !(type == fmi2CoSimulation && model_info.co_simulation)) {
        log_early(cb, name, "fmi2Instantiate: %s does not implement fmuType %d (%s)",
                  model_info.model_identifier, (int)type,
                  model_info.co_simulation_only ? "Co-Simulation only"
                  : model_info.co_simulation    ? "Model Exchange and Co-Simulation only"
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
    inst->states = NULL;
    inst->name = (char *)functions->allocateMemory(strlen(instanceName) + 1, 1);
    inst->r = (fmi2Real *)functions->allocateMemory(model_info.n_reals, sizeof(fmi2Real));
    inst->work = (fmi2Real *)functions->allocateMemory(N_WORK * model_info.n_states + 1,
                                                       sizeof(fmi2Real));
    inst->data = model_info.data_size > 0 ? functions->allocateMemory(1, model_info.data_size)
                                          : NULL;
    if (inst->name == NULL || inst->r == NULL || inst->work == NULL ||
        (model_info.data_size > 0 && inst->data == NULL)) {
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
    const fmi2Status status = enter_mode(c, "fmi2EnterInitializationMode", admit,
                                         MODE_INSTANTIATED, MODE_INITIALIZATION);

    if (status == fmi2OK) {
        ((Instance *)c)->stale = 1;
    }
    return status;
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
    }
    if (model_info.exit_initialization != NULL) {
        const char *why = model_info.exit_initialization(inst);

        if (why != NULL) {
            return fail(inst, "fmi2ExitInitializationMode", "%s", why);
        }
    }
    inst->mode = inst->type == fmi2CoSimulation ? MODE_STEP_COMPLETE : MODE_EVENT;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c)
{
    return enter_mode(c, "fmi2Terminate", admit, MODES_TERMINATE, MODE_TERMINATED);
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

    if (!admit(inst, "fmi2GetReal", MODES_GET) ||
        !check_vrs(inst, "fmi2GetReal", vr, nvr, MODEL_REAL) ||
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

    if (!admit(inst, "fmi2SetReal", MODES_SET) ||
        !check_vrs(inst, "fmi2SetReal", vr, nvr, MODEL_REAL) ||
        !check_values(inst, "fmi2SetReal", value, nvr) || !check_settable(inst, "fmi2SetReal", vr, nvr)) {
        return fmi2Error;
    }
    for (i = 0; i < nvr; i++) {
        inst->r[vr[i]] = value[i];
    }
    inst->stale = 1;
    return fmi2OK;
}

/* ------------------------- integer and boolean variables (kept as doubles) */

/* Admit a typed access: with no variable of the type, only an empty one. */
static int admit_typed(Instance *inst, const char *fn, unsigned int modes,
                       const fmi2ValueReference vr[], size_t nvr, const void *values,
                       ModelType type)
{
    if (!has_variables_of_type(type)) {
        return no_variables_of_type(inst, fn, modes, type_name(type), nvr) == fmi2OK;
    }
    return admit(inst, fn, modes) && check_vrs(inst, fn, vr, nvr, type) &&
           check_values(inst, fn, values, nvr);
}

static fmi2Status get_typed(fmi2Component c, const char *fn, const fmi2ValueReference vr[],
                            size_t nvr, ModelType type, void *values)
{
    Instance *inst = (Instance *)c;
    size_t i;

    if (!admit_typed(inst, fn, MODES_GET, vr, nvr, values, type)) {
        return fmi2Error;
    }
    for (i = 0; i < nvr; i++) {
        double x = inst->r[vr[i]];
        if (type == MODEL_INTEGER) {
            ((fmi2Integer *)values)[i] = (fmi2Integer)x;
        } else {
            ((fmi2Boolean *)values)[i] = x != 0.0 ? fmi2True : fmi2False;
        }
    }
    return fmi2OK;
}

static fmi2Status set_typed(fmi2Component c, const char *fn, const fmi2ValueReference vr[],
                            size_t nvr, ModelType type, const void *values)
{
    Instance *inst = (Instance *)c;
    size_t i;

    if (!admit_typed(inst, fn, MODES_SET, vr, nvr, values, type) ||
        (has_variables_of_type(type) && !check_settable(inst, fn, vr, nvr))) {
        return fmi2Error;
    }
    for (i = 0; i < nvr; i++) {
        inst->r[vr[i]] = type == MODEL_INTEGER ? (double)((const fmi2Integer *)values)[i]
                         : ((const fmi2Boolean *)values)[i] ? 1.0
                                                            : 0.0;
    }
    inst->stale = inst->stale || nvr > 0;
    return fmi2OK;
}

/* ------------------------------------ integer, boolean, string: none here */

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[])
{
    return get_typed(c, "fmi2GetInteger", vr, nvr, MODEL_INTEGER, value);
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[])
{
    return get_typed(c, "fmi2GetBoolean", vr, nvr, MODEL_BOOLEAN, value);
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
    return set_typed(c, "fmi2SetInteger", vr, nvr, MODEL_INTEGER, value);
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[])
{
    return set_typed(c, "fmi2SetBoolean", vr, nvr, MODEL_BOOLEAN, value);
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[])
{
    (void)vr;
    (void)value;
    return no_variables_of_type((Instance *)c, "fmi2SetString", MODES_SET, "String", nvr);
}

/* ------------------------------------------ directional derivatives: none */

/* modelDescription.xml declares providesDirectionalDerivative="false", and
 * for a model without model_info.fmu_state canGetAndSetFMUstate="false" and
 * canSerializeFMUstate="false". */
static fmi2Status unsupported(fmi2Component c, const char *fn, const char *capability)
{
    Instance *inst = (Instance *)c;

    if (!admit(inst, fn, MODES_ANY)) {
        return fmi2Error;
    }
    return fail(inst, fn, "not supported (%s=\"false\" in modelDescription.xml)", capability);
}

/* ------------------------------------------------------------ FMU state */

/* An FMU state is a copy of everything an instance's future depends on:
 * every real variable (states, inputs, parameters and the calculated values,
 * so nothing needs re-evaluating), the time, the mode of the calling
 * sequence, and whether the calculated values are up to date.  The
 * Co-Simulation integrator keeps nothing between steps (its work arrays are
 * rewritten before they are read in every fmi2DoStep), and Model Exchange
 * has no event state beyond the mode.  Debug logging is the importer's
 * setting, not the model's, and is not copied.  Setting a state restores its
 * mode, so a state saved in step complete brings an instance back from step
 * failed or the error state (FMI 2.0: restart after fmi2Error).
 *
 * Each instance keeps the states it made in a list: a state handed back is
 * looked up there by address before it is used (a freed or foreign pointer
 * is refused, never read), and fmi2FreeInstance frees what the importer did
 * not. */
struct SavedState {
    SavedState *next;
    Mode mode;
    int stale;
    fmi2Real time;
    fmi2Real r[]; /* model_info.n_reals */
};

static int fmu_state_offered(void)
{
    return model_info.fmu_state && model_info.data_size == 0;
}

/* Admit an FMU-state call, or say it is not supported. */
static int admit_fmu_state(Instance *inst, const char *fn, const char *capability)
{
    if (!fmu_state_offered()) {
        unsupported(inst, fn, capability);
        return 0;
    }
    return admit(inst, fn, MODES_FMU_STATE);
}

/* The address of the list link pointing at `state`, or NULL when `state` is
 * not one of this instance's live states (it is compared, not read). */
static SavedState **find_state(Instance *inst, fmi2FMUstate state)
{
    SavedState **link;

    for (link = &inst->states; *link != NULL; link = &(*link)->next) {
        if ((void *)*link == state) {
            return link;
        }
    }
    return NULL;
}

static SavedState *owned_state(Instance *inst, const char *fn, fmi2FMUstate state)
{
    SavedState **link;

    if (state == NULL) {
        fail(inst, fn, "FMUstate is NULL");
        return NULL;
    }
    link = find_state(inst, state);
    if (link == NULL) {
        fail(inst, fn, "FMUstate is not a state of this instance (freed, or made by another)");
        return NULL;
    }
    return *link;
}

static SavedState *new_state(Instance *inst, const char *fn)
{
    SavedState *s = (SavedState *)inst->cb.allocateMemory(
        1, sizeof(SavedState) + model_info.n_reals * sizeof(fmi2Real));

    if (s == NULL) {
        fail(inst, fn, "out of memory");
        return NULL;
    }
    s->next = inst->states;
    inst->states = s;
    return s;
}

/* The state fmi2GetFMUstate or fmi2DeSerializeFMUstate fills: a non-NULL
 * *FMUstate is one made earlier, overwritten in place; NULL asks for a new one. */
static SavedState *state_to_fill(Instance *inst, const char *fn, fmi2FMUstate state)
{
    return state != NULL ? owned_state(inst, fn, state) : new_state(inst, fn);
}

static void free_states(Instance *inst)
{
    while (inst->states != NULL) {
        SavedState *next = inst->states->next;

        inst->cb.freeMemory(inst->states);
        inst->states = next;
    }
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    Instance *inst = (Instance *)c;
    SavedState *s;

    if (!admit_fmu_state(inst, "fmi2GetFMUstate", "canGetAndSetFMUstate")) {
        return fmi2Error;
    }
    if (FMUstate == NULL) {
        return fail(inst, "fmi2GetFMUstate", "FMUstate is NULL");
    }
    if ((s = state_to_fill(inst, "fmi2GetFMUstate", *FMUstate)) == NULL) {
        return fmi2Error;
    }
    s->mode = inst->mode;
    s->stale = inst->stale;
    s->time = inst->time;
    memcpy(s->r, inst->r, model_info.n_reals * sizeof(fmi2Real));
    *FMUstate = s;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate)
{
    Instance *inst = (Instance *)c;
    const SavedState *s;

    if (!admit_fmu_state(inst, "fmi2SetFMUstate", "canGetAndSetFMUstate") ||
        (s = owned_state(inst, "fmi2SetFMUstate", FMUstate)) == NULL) {
        return fmi2Error;
    }
    inst->mode = s->mode;
    inst->stale = s->stale;
    inst->time = s->time;
    memcpy(inst->r, s->r, model_info.n_reals * sizeof(fmi2Real));
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    Instance *inst = (Instance *)c;
    SavedState **link;
    SavedState *s;

    if (!admit_fmu_state(inst, "fmi2FreeFMUstate", "canGetAndSetFMUstate")) {
        return fmi2Error;
    }
    if (FMUstate == NULL || *FMUstate == NULL) {
        return fmi2OK; /* nothing to free: ignored, as the standard asks */
    }
    link = find_state(inst, *FMUstate);
    if (link == NULL) {
        return fail(inst, "fmi2FreeFMUstate",
                    "FMUstate is not a state of this instance (freed, or made by another)");
    }
    s = *link;
    *link = s->next;
    inst->cb.freeMemory(s);
    *FMUstate = NULL;
    return fmi2OK;
}

/* -------------------------------------------- FMU state: serialization */

/* Serialized layout, format STATE_FORMAT (integers unsigned and doubles as
 * their IEEE 754 bits, all little-endian, whatever the platform):
 *
 *   offset      size   content
 *   0           8      STATE_MAGIC, "fmu-ctrl"
 *   8           4      STATE_FORMAT
 *   12          4      L = length of the model's GUID
 *   16          L      the GUID (no terminating NUL)
 *   16+L        4      interface (fmi2Type: 0 Model Exchange, 1 Co-Simulation)
 *   20+L        4      mode (the Mode bit of fmi2_instance.h)
 *   24+L        4      calculated values stale (0 or 1)
 *   28+L        4      N = number of real variables (model_info.n_reals)
 *   32+L        8      time
 *   40+L        8 N    r[0 .. N-1], by value reference
 *
 * fmi2DeSerializeFMUstate checks every header field against this model and
 * instance and the size against 40 + L + 8 N exactly, so a buffer of another
 * model or interface, of another format, truncated or padded is refused
 * (fmi2Error, logged) before anything is read from beyond its end. */
#define STATE_MAGIC "fmu-ctrl"
#define STATE_MAGIC_SIZE 8
#define STATE_FORMAT 1u
#define STATE_PREFIX_SIZE 16 /* magic, format, GUID length */
#define STATE_HEADER_SIZE 40 /* everything but the GUID and r */

static size_t serialized_size(void)
{
    return STATE_HEADER_SIZE + strlen(model_info.guid) + 8 * model_info.n_reals;
}

static unsigned char *put_u32(unsigned char *p, unsigned long v)
{
    int i;

    for (i = 0; i < 4; i++) {
        *p++ = (unsigned char)((v >> (8 * i)) & 0xffu);
    }
    return p;
}

static unsigned char *put_f64(unsigned char *p, double x)
{
    uint64_t bits;
    int i;

    memcpy(&bits, &x, sizeof bits);
    for (i = 0; i < 8; i++) {
        *p++ = (unsigned char)((bits >> (8 * i)) & 0xffu);
    }
    return p;
}

static unsigned long get_u32(const unsigned char *p)
{
    unsigned long v = 0;
    int i;

    for (i = 3; i >= 0; i--) {
        v = (v << 8) | p[i];
    }
    return v;
}

static double get_f64(const unsigned char *p)
{
    uint64_t bits = 0;
    double x;
    int i;

    for (i = 7; i >= 0; i--) {
        bits = (bits << 8) | p[i];
    }
    memcpy(&x, &bits, sizeof x);
    return x;
}

/* Is `mode` a single mode an instance of `type` can be in? */
static int valid_mode(fmi2Type type, unsigned long mode)
{
    const unsigned long both = MODE_INSTANTIATED | MODE_INITIALIZATION | MODE_TERMINATED | MODE_ERROR;
    const unsigned long own = type == fmi2CoSimulation
                                  ? (unsigned long)(MODE_STEP_COMPLETE | MODE_STEP_FAILED)
                                  : (unsigned long)(MODE_EVENT | MODE_CONTINUOUS_TIME);

    return mode != 0 && (mode & (mode - 1)) == 0 && (mode & (both | own)) != 0;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size)
{
    Instance *inst = (Instance *)c;

    if (!admit_fmu_state(inst, "fmi2SerializedFMUstateSize", "canSerializeFMUstate") ||
        owned_state(inst, "fmi2SerializedFMUstateSize", FMUstate) == NULL) {
        return fmi2Error;
    }
    if (size == NULL) {
        return fail(inst, "fmi2SerializedFMUstateSize", "size is NULL");
    }
    *size = serialized_size();
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate,
                                 fmi2Byte serializedState[], size_t size)
{
    Instance *inst = (Instance *)c;
    const size_t guid_size = strlen(model_info.guid);
    const SavedState *s;
    unsigned char *p;
    size_t i;

    if (!admit_fmu_state(inst, "fmi2SerializeFMUstate", "canSerializeFMUstate") ||
        (s = owned_state(inst, "fmi2SerializeFMUstate", FMUstate)) == NULL) {
        return fmi2Error;
    }
    if (serializedState == NULL) {
        return fail(inst, "fmi2SerializeFMUstate", "serializedState is NULL");
    }
    if (size != serialized_size()) {
        return fail(inst, "fmi2SerializeFMUstate",
                    "size is %lu bytes, fmi2SerializedFMUstateSize gives %lu",
                    (unsigned long)size, (unsigned long)serialized_size());
    }
    p = (unsigned char *)serializedState;
    memcpy(p, STATE_MAGIC, STATE_MAGIC_SIZE);
    p = put_u32(p + STATE_MAGIC_SIZE, STATE_FORMAT);
    p = put_u32(p, (unsigned long)guid_size);
    memcpy(p, model_info.guid, guid_size);
    p = put_u32(p + guid_size, (unsigned long)inst->type);
    p = put_u32(p, (unsigned long)s->mode);
    p = put_u32(p, s->stale ? 1UL : 0UL);
    p = put_u32(p, (unsigned long)model_info.n_reals);
    p = put_f64(p, s->time);
    for (i = 0; i < model_info.n_reals; i++) {
        p = put_f64(p, s->r[i]);
    }
    return fmi2OK;
}

/* Why `buffer` (size bytes) is not a serialized state this instance can
 * take, or NULL; `why` receives the message. */
static const char *refuse_buffer(const Instance *inst, const unsigned char *buffer, size_t size,
                                 char *why, size_t why_size)
{
    const size_t guid_size = strlen(model_info.guid);
    const unsigned char *tail;
    unsigned long n_reals, type, mode, stale;

    if (size < STATE_PREFIX_SIZE || memcmp(buffer, STATE_MAGIC, STATE_MAGIC_SIZE) != 0) {
        snprintf(why, why_size, "not a serialized state of this FMU (%lu bytes, no \"%s\" header)",
                 (unsigned long)size, STATE_MAGIC);
        return why;
    }
    if (get_u32(buffer + 8) != STATE_FORMAT) {
        snprintf(why, why_size, "serialized in format %lu, this FMU reads format %u",
                 get_u32(buffer + 8), STATE_FORMAT);
        return why;
    }
    if (size < STATE_HEADER_SIZE + guid_size) {
        snprintf(why, why_size, "truncated: %lu bytes, expected %lu", (unsigned long)size,
                 (unsigned long)serialized_size());
        return why;
    }
    if (get_u32(buffer + 12) != guid_size ||
        memcmp(buffer + STATE_PREFIX_SIZE, model_info.guid, guid_size) != 0) {
        snprintf(why, why_size, "the state of another model (not GUID %s)", model_info.guid);
        return why;
    }
    tail = buffer + STATE_PREFIX_SIZE + guid_size;
    type = get_u32(tail);
    mode = get_u32(tail + 4);
    stale = get_u32(tail + 8);
    n_reals = get_u32(tail + 12);
    if (n_reals != model_info.n_reals) {
        snprintf(why, why_size, "has %lu real variables, this model %lu", n_reals,
                 (unsigned long)model_info.n_reals);
        return why;
    }
    if (size != serialized_size()) {
        snprintf(why, why_size, "%s: %lu bytes, expected %lu",
                 size < serialized_size() ? "truncated" : "trailing bytes", (unsigned long)size,
                 (unsigned long)serialized_size());
        return why;
    }
    if (type != (unsigned long)inst->type) {
        snprintf(why, why_size, "the state of a %s instance, this is a %s instance",
                 interface_name(type == fmi2CoSimulation ? fmi2CoSimulation : fmi2ModelExchange),
                 interface_name(inst->type));
        return why;
    }
    if (!valid_mode(inst->type, mode) || stale > 1) {
        snprintf(why, why_size, "invalid mode %lu or flag %lu", mode, stale);
        return why;
    }
    return NULL;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[],
                                   size_t size, fmi2FMUstate *FMUstate)
{
    Instance *inst = (Instance *)c;
    const unsigned char *buffer = (const unsigned char *)serializedState;
    char why[LOG_BUFFER_SIZE];
    const unsigned char *p;
    SavedState *s;
    size_t i;

    if (!admit_fmu_state(inst, "fmi2DeSerializeFMUstate", "canSerializeFMUstate")) {
        return fmi2Error;
    }
    if (FMUstate == NULL || (serializedState == NULL && size > 0)) {
        return fail(inst, "fmi2DeSerializeFMUstate", "%s is NULL",
                    FMUstate == NULL ? "FMUstate" : "serializedState");
    }
    if (refuse_buffer(inst, buffer, size, why, sizeof why) != NULL) {
        return fail(inst, "fmi2DeSerializeFMUstate", "%s", why);
    }
    if ((s = state_to_fill(inst, "fmi2DeSerializeFMUstate", *FMUstate)) == NULL) {
        return fmi2Error;
    }
    p = buffer + STATE_PREFIX_SIZE + strlen(model_info.guid);
    s->mode = (Mode)get_u32(p + 4);
    s->stale = (int)get_u32(p + 8);
    s->time = get_f64(p + 16);
    for (i = 0; i < model_info.n_reals; i++) {
        s->r[i] = get_f64(p + 24 + 8 * i);
    }
    *FMUstate = s;
    return fmi2OK;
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
