/*
 * fmi3_common.c - the FMI 3.0 functions of both interfaces, forwarded to the
 * FMI 2.0 glue (fmi3_glue.h says what is forwarded and what is done here):
 * the helpers, version and logging, freeing, initialization, termination
 * and reset, getters and setters, FMU state, derivatives, and what these
 * models do not offer (clocks, configuration mode, dependencies).
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3_glue.h"

#define LOG_BUFFER_SIZE 1024

/* ---------------------------------------------------------------- helpers */

Instance3 *enter3(fmi3Instance instance, const char *fn)
{
    Instance3 *inst = (Instance3 *)instance;

    if (inst != NULL) {
        inst->fn = fn;
    }
    return inst;
}

fmi3Status status3(fmi2Status status)
{
    switch (status) {
    case fmi2OK:
        return fmi3OK;
    case fmi2Warning:
        return fmi3Warning;
    case fmi2Discard:
        return fmi3Discard;
    case fmi2Fatal:
        return fmi3Fatal;
    default: /* fmi2Error; fmi2Pending is never returned (synchronous fmi2DoStep) */
        return fmi3Error;
    }
}

fmi3Status fail3(Instance3 *inst, const char *fmt, ...)
{
    char what[LOG_BUFFER_SIZE];
    va_list args;

    va_start(args, fmt);
    vsnprintf(what, sizeof what, fmt, args);
    va_end(args);
    return status3(fail((Instance *)inst->inner, inst->fn, "%s", what));
}

int check_sizes3(Instance3 *inst, size_t n_value_references, size_t n_values)
{
    if (n_values != n_value_references) {
        fail3(inst, "%lu values for %lu value references: every variable is a scalar",
              (unsigned long)n_values, (unsigned long)n_value_references);
        return 0;
    }
    return 1;
}

fmi3Status no_variables3(fmi3Instance instance, const char *fn, const char *type, size_t count)
{
    Instance3 *inst = enter3(instance, fn);

    if (inst == NULL) {
        return fmi3Error;
    }
    if (count > 0) {
        return fail3(inst, "this model has no %s variables", type);
    }
    return fmi3OK;
}

fmi3Status unsupported3(fmi3Instance instance, const char *fn, const char *why)
{
    Instance3 *inst = enter3(instance, fn);

    return inst == NULL ? fmi3Error : fail3(inst, "not supported (%s)", why);
}

/* ---------------------------------------------------------------- logging */

/* The FMI 2.0 glue's logger: its message is a printf format with every '%'
 * doubled and no arguments.  The FMI 2.0 function name that heads it (or is
 * all of it, in a logCalls trace) becomes the FMI 3.0 function called. */
static void forward_log(fmi2ComponentEnvironment environment, fmi2String name,
                        fmi2Status status, fmi2String category, fmi2String message, ...)
{
    Instance3 *inst = (Instance3 *)environment;
    char text[LOG_BUFFER_SIZE];
    char renamed[LOG_BUFFER_SIZE];
    const char *out = text;
    size_t head = 0;
    va_list args;

    (void)name;
    if (inst == NULL || inst->log_message == NULL) {
        return;
    }
    va_start(args, message);
    vsnprintf(text, sizeof text, message, args);
    va_end(args);
    if (inst->fn != NULL && strncmp(text, "fmi2", 4) == 0) {
        while (text[head] != '\0' && text[head] != ':' && text[head] != ' ') {
            head++;
        }
        snprintf(renamed, sizeof renamed, "%s%s", inst->fn, text + head);
        out = renamed;
    }
    inst->log_message(inst->environment, status3(status), category, out);
}

static void *allocate(size_t count, size_t size)
{
    return calloc(count, size);
}

/* ------------------------------------------------ creation, destruction */

Instance3 *instantiate3(const char *fn, fmi3String name, fmi2Type type, fmi3String token,
                        fmi3String resource_path, fmi3Boolean visible, fmi3Boolean logging_on,
                        fmi3InstanceEnvironment environment, fmi3LogMessageCallback log_message)
{
    Instance3 *inst = (Instance3 *)calloc(1, sizeof(Instance3));

    if (inst == NULL) {
        if (log_message != NULL) {
            log_message(environment, fmi3Error, "logStatusError", "out of memory");
        }
        return NULL;
    }
    inst->environment = environment;
    inst->log_message = log_message;
    inst->fn = fn;
    inst->callbacks.logger = forward_log;
    inst->callbacks.allocateMemory = allocate;
    inst->callbacks.freeMemory = free;
    inst->callbacks.stepFinished = NULL;
    inst->callbacks.componentEnvironment = inst;
    inst->inner = fmi2Instantiate(name, type, token, resource_path, &inst->callbacks,
                                  visible ? fmi2True : fmi2False,
                                  logging_on ? fmi2True : fmi2False);
    if (inst->inner == NULL) {
        free(inst);
        return NULL;
    }
    return inst;
}

void fmi3FreeInstance(fmi3Instance instance)
{
    Instance3 *inst = enter3(instance, "fmi3FreeInstance");

    if (inst == NULL) {
        return;
    }
    fmi2FreeInstance(inst->inner);
    free(inst);
}

fmi3Instance fmi3InstantiateScheduledExecution(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
    fmi3Boolean visible, fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
    fmi3LockPreemptionCallback lockPreemption, fmi3UnlockPreemptionCallback unlockPreemption)
{
    (void)instanceName;
    (void)instantiationToken;
    (void)resourcePath;
    (void)visible;
    (void)loggingOn;
    (void)clockUpdate;
    (void)lockPreemption;
    (void)unlockPreemption;
    if (logMessage != NULL) {
        logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                   "fmi3InstantiateScheduledExecution: this FMU offers Model Exchange and "
                   "Co-Simulation, not Scheduled Execution");
    }
    return NULL;
}

/* ------------------------------------------------- version and logging */

const char *fmi3GetVersion(void)
{
    return fmi3Version;
}

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[])
{
    Instance3 *inst = enter3(instance, "fmi3SetDebugLogging");

    if (inst == NULL) {
        return fmi3Error;
    }
    return status3(fmi2SetDebugLogging(inst->inner, loggingOn ? fmi2True : fmi2False,
                                       nCategories, categories));
}

/* ------------------------------------- initialization, termination, reset */

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime)
{
    Instance3 *inst = enter3(instance, "fmi3EnterInitializationMode");
    fmi2Status status;

    if (inst == NULL) {
        return fmi3Error;
    }
    status = fmi2SetupExperiment(inst->inner, toleranceDefined ? fmi2True : fmi2False, tolerance,
                                 startTime, stopTimeDefined ? fmi2True : fmi2False, stopTime);
    if (status > fmi2Warning) {
        return status3(status);
    }
    return status3(fmi2EnterInitializationMode(inst->inner));
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance)
{
    Instance3 *inst = enter3(instance, "fmi3ExitInitializationMode");

    return inst == NULL ? fmi3Error : status3(fmi2ExitInitializationMode(inst->inner));
}

fmi3Status fmi3Terminate(fmi3Instance instance)
{
    Instance3 *inst = enter3(instance, "fmi3Terminate");

    return inst == NULL ? fmi3Error : status3(fmi2Terminate(inst->inner));
}

fmi3Status fmi3Reset(fmi3Instance instance)
{
    Instance3 *inst = enter3(instance, "fmi3Reset");

    return inst == NULL ? fmi3Error : status3(fmi2Reset(inst->inner));
}

/* ------------------------------------------- Float64: time and the reals */

static int has_time(const fmi3ValueReference vr[], size_t nvr)
{
    size_t i;

    for (i = 0; vr != NULL && i < nvr; i++) {
        if (vr[i] == VR_TIME) {
            return 1;
        }
    }
    return 0;
}

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, fmi3Float64 values[], size_t nValues)
{
    Instance3 *inst = enter3(instance, "fmi3GetFloat64");
    size_t i;

    if (inst == NULL || !check_sizes3(inst, nValueReferences, nValues)) {
        return fmi3Error;
    }
    if (!has_time(valueReferences, nValueReferences)) {
        return status3(fmi2GetReal(inst->inner, valueReferences, nValueReferences, values));
    }
    if (values == NULL) {
        return fail3(inst, "value array is NULL but its length is %lu",
                     (unsigned long)nValues);
    }
    for (i = 0; i < nValueReferences; i++) {
        if (valueReferences[i] == VR_TIME) {
            if (!admit((Instance *)inst->inner, "fmi3GetFloat64", MODES_GET)) {
                return fmi3Error;
            }
            values[i] = ((Instance *)inst->inner)->time;
        } else {
            fmi2Status status = fmi2GetReal(inst->inner, &valueReferences[i], 1, &values[i]);

            if (status > fmi2Warning) {
                return status3(status);
            }
        }
    }
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, const fmi3Float64 values[], size_t nValues)
{
    Instance3 *inst = enter3(instance, "fmi3SetFloat64");

    if (inst == NULL || !check_sizes3(inst, nValueReferences, nValues)) {
        return fmi3Error;
    }
    if (has_time(valueReferences, nValueReferences)) {
        return fail3(inst, "variable \"time\" (vr %u) is the independent variable and cannot "
                     "be set", (unsigned int)VR_TIME);
    }
    return status3(fmi2SetReal(inst->inner, valueReferences, nValueReferences, values));
}

/* ------------------------------------- the types these models have none of */

#define NO_VARIABLES(type, fmi3type)                                                       \
    fmi3Status fmi3Get##type(fmi3Instance instance, const fmi3ValueReference vr[],         \
                             size_t nvr, fmi3type values[], size_t nValues)               \
    {                                                                                      \
        (void)vr;                                                                          \
        (void)values;                                                                      \
        (void)nValues;                                                                     \
        return no_variables3(instance, "fmi3Get" #type, #type, nvr);                        \
    }                                                                                      \
    fmi3Status fmi3Set##type(fmi3Instance instance, const fmi3ValueReference vr[],         \
                             size_t nvr, const fmi3type values[], size_t nValues)         \
    {                                                                                      \
        (void)vr;                                                                          \
        (void)values;                                                                      \
        (void)nValues;                                                                     \
        return no_variables3(instance, "fmi3Set" #type, #type, nvr);                        \
    }

NO_VARIABLES(Float32, fmi3Float32)
NO_VARIABLES(Int8, fmi3Int8)
NO_VARIABLES(UInt8, fmi3UInt8)
NO_VARIABLES(Int16, fmi3Int16)
NO_VARIABLES(UInt16, fmi3UInt16)
NO_VARIABLES(UInt32, fmi3UInt32)
NO_VARIABLES(Int64, fmi3Int64)
NO_VARIABLES(UInt64, fmi3UInt64)
NO_VARIABLES(String, fmi3String)
#ifndef FMI3_TYPED_INT32_BOOLEAN /* defined: controller_fmu/src/fmi3_typed.c has them */
NO_VARIABLES(Int32, fmi3Int32)
NO_VARIABLES(Boolean, fmi3Boolean)
#endif

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         size_t valueSizes[], fmi3Binary values[], size_t nValues)
{
    (void)vr;
    (void)valueSizes;
    (void)values;
    (void)nValues;
    return no_variables3(instance, "fmi3GetBinary", "Binary", nvr);
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         const size_t valueSizes[], const fmi3Binary values[], size_t nValues)
{
    (void)vr;
    (void)valueSizes;
    (void)values;
    (void)nValues;
    return no_variables3(instance, "fmi3SetBinary", "Binary", nvr);
}

fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                        fmi3Clock values[])
{
    (void)vr;
    (void)values;
    return no_variables3(instance, "fmi3GetClock", "Clock", nvr);
}

fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                        const fmi3Clock values[])
{
    (void)vr;
    (void)values;
    return no_variables3(instance, "fmi3SetClock", "Clock", nvr);
}

/* ------------------------------------------ FMU state: the FMI 2.0 glue's */

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    Instance3 *inst = enter3(instance, "fmi3GetFMUState");

    return inst == NULL ? fmi3Error : status3(fmi2GetFMUstate(inst->inner, FMUState));
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState)
{
    Instance3 *inst = enter3(instance, "fmi3SetFMUState");

    return inst == NULL ? fmi3Error : status3(fmi2SetFMUstate(inst->inner, FMUState));
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    Instance3 *inst = enter3(instance, "fmi3FreeFMUState");

    return inst == NULL ? fmi3Error : status3(fmi2FreeFMUstate(inst->inner, FMUState));
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState,
                                      size_t *size)
{
    Instance3 *inst = enter3(instance, "fmi3SerializedFMUStateSize");

    return inst == NULL ? fmi3Error
                        : status3(fmi2SerializedFMUstateSize(inst->inner, FMUState, size));
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState,
                                 fmi3Byte serializedState[], size_t size)
{
    Instance3 *inst = enter3(instance, "fmi3SerializeFMUState");

    return inst == NULL ? fmi3Error
                        : status3(fmi2SerializeFMUstate(inst->inner, FMUState,
                                                        (fmi2Byte *)serializedState, size));
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[],
                                   size_t size, fmi3FMUState *FMUState)
{
    Instance3 *inst = enter3(instance, "fmi3DeserializeFMUState");

    return inst == NULL ? fmi3Error
                        : status3(fmi2DeSerializeFMUstate(inst->inner,
                                                          (const fmi2Byte *)serializedState,
                                                          size, FMUState));
}

/* ------------------------------------------------- partial derivatives */

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[],
                                        size_t nUnknowns, const fmi3ValueReference knowns[],
                                        size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                        fmi3Float64 sensitivity[], size_t nSensitivity)
{
    Instance3 *inst = enter3(instance, "fmi3GetDirectionalDerivative");

    if (inst == NULL || !check_sizes3(inst, nKnowns, nSeed) ||
        !check_sizes3(inst, nUnknowns, nSensitivity)) {
        return fmi3Error;
    }
    return status3(fmi2GetDirectionalDerivative(inst->inner, unknowns, nUnknowns, knowns,
                                                nKnowns, seed, sensitivity));
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[],
                                    size_t nUnknowns, const fmi3ValueReference knowns[],
                                    size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                    fmi3Float64 sensitivity[], size_t nSensitivity)
{
    (void)unknowns;
    (void)nUnknowns;
    (void)knowns;
    (void)nKnowns;
    (void)seed;
    (void)nSeed;
    (void)sensitivity;
    (void)nSensitivity;
    return unsupported3(instance, "fmi3GetAdjointDerivative",
                        "providesAdjointDerivatives=\"false\" in modelDescription.xml");
}

/* ------------------------------------- what these models do not offer */

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance,
                                               fmi3ValueReference valueReference,
                                               size_t *nDependencies)
{
    (void)valueReference;
    (void)nDependencies;
    return unsupported3(instance, "fmi3GetNumberOfVariableDependencies",
                        "providesPerElementDependencies=\"false\": read ModelStructure");
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[],
                                       fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[],
                                       fmi3DependencyKind dependencyKinds[],
                                       size_t nDependencies)
{
    (void)dependent;
    (void)elementIndicesOfDependent;
    (void)independents;
    (void)elementIndicesOfIndependents;
    (void)dependencyKinds;
    (void)nDependencies;
    return unsupported3(instance, "fmi3GetVariableDependencies",
                        "providesPerElementDependencies=\"false\": read ModelStructure");
}

fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance)
{
    return unsupported3(instance, "fmi3EnterConfigurationMode", "no structural parameters");
}

fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance)
{
    return unsupported3(instance, "fmi3ExitConfigurationMode", "no structural parameters");
}

fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[],
                                  size_t nvr, fmi3Float64 intervals[],
                                  fmi3IntervalQualifier qualifiers[])
{
    (void)vr;
    (void)intervals;
    (void)qualifiers;
    return no_variables3(instance, "fmi3GetIntervalDecimal", "Clock", nvr);
}

fmi3Status fmi3GetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[],
                                   size_t nvr, fmi3UInt64 counters[], fmi3UInt64 resolutions[],
                                   fmi3IntervalQualifier qualifiers[])
{
    (void)vr;
    (void)counters;
    (void)resolutions;
    (void)qualifiers;
    return no_variables3(instance, "fmi3GetIntervalFraction", "Clock", nvr);
}

fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                               fmi3Float64 shifts[])
{
    (void)vr;
    (void)shifts;
    return no_variables3(instance, "fmi3GetShiftDecimal", "Clock", nvr);
}

fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                fmi3UInt64 counters[], fmi3UInt64 resolutions[])
{
    (void)vr;
    (void)counters;
    (void)resolutions;
    return no_variables3(instance, "fmi3GetShiftFraction", "Clock", nvr);
}

fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[],
                                  size_t nvr, const fmi3Float64 intervals[])
{
    (void)vr;
    (void)intervals;
    return no_variables3(instance, "fmi3SetIntervalDecimal", "Clock", nvr);
}

fmi3Status fmi3SetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[],
                                   size_t nvr, const fmi3UInt64 counters[],
                                   const fmi3UInt64 resolutions[])
{
    (void)vr;
    (void)counters;
    (void)resolutions;
    return no_variables3(instance, "fmi3SetIntervalFraction", "Clock", nvr);
}

fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                               const fmi3Float64 shifts[])
{
    (void)vr;
    (void)shifts;
    return no_variables3(instance, "fmi3SetShiftDecimal", "Clock", nvr);
}

fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
{
    (void)vr;
    (void)counters;
    (void)resolutions;
    return no_variables3(instance, "fmi3SetShiftFraction", "Clock", nvr);
}

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance)
{
    return unsupported3(instance, "fmi3EvaluateDiscreteStates",
                        "providesEvaluateDiscreteStates=\"false\" in modelDescription.xml");
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime)
{
    (void)clockReference;
    (void)activationTime;
    return unsupported3(instance, "fmi3ActivateModelPartition", "not a Scheduled Execution FMU");
}
