/*
 * fmi2_model_exchange.c - the FMI 2.0 functions of Model Exchange only:
 * event and continuous-time modes, time, continuous states, derivatives.
 * The models have no events: the event iteration ends at once, and the
 * importer's integrator does the rest.
 */
#include "fmi2_instance.h"

/* ------------------------------------------------ Model Exchange: modes */

fmi2Status fmi2EnterEventMode(fmi2Component c)
{
    return enter_mode(c, "fmi2EnterEventMode", admit_me, MODES_SOLVING, MODE_EVENT);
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
    return enter_mode(c, "fmi2EnterContinuousTimeMode", admit_me, MODE_EVENT,
                      MODE_CONTINUOUS_TIME);
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c,
                                       fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode,
                                       fmi2Boolean *terminateSimulation)
{
    Instance *inst = (Instance *)c;

    (void)noSetFMUStatePriorToCurrentPoint; /* FMU states are whole copies: no history kept */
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

/* fmi2GetDerivatives and fmi2GetContinuousStates: admit, check the count (`what` the
 * values are), refresh the model, then `get` the n_states values into `out`. */
static fmi2Status get_state_vector(fmi2Component c, const char *fn, fmi2Real out[], size_t nx,
                                   const char *what,
                                   void (*get)(const Instance *inst, fmi2Real out[]))
{
    Instance *inst = (Instance *)c;

    if (!admit_me(inst, fn, MODES_GET) ||
        !check_state_count(inst, fn, out, nx, model_info.n_states, what)) {
        return fmi2Error;
    }
    if (refresh(inst, fn) != fmi2OK) {
        return fmi2Error;
    }
    get(inst, out);
    return fmi2OK;
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx)
{
    return get_state_vector(c, "fmi2GetDerivatives", derivatives, nx, "derivatives",
                            get_derivatives);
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
    return get_state_vector(c, "fmi2GetContinuousStates", x, nx, "states", get_states);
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
