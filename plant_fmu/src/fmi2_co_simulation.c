/*
 * fmi2_co_simulation.c - the FMI 2.0 functions of Co-Simulation only.
 *
 * fmi2DoStep integrates the model's state derivatives with the classic
 * fourth-order Runge-Kutta method in n equal substeps, n the smallest
 * integer with h / n <= max_internal_step (a Real parameter of the model,
 * model_info.max_step_vr).  Inputs are held constant over the step
 * (canInterpolateInputs="false").  fmi2DoStep is synchronous: it never
 * returns fmi2Pending, so stepInProgress and stepCanceled are never entered
 * and fmi2CancelStep is always an illegal call.  A step whose evaluation
 * fails (M not positive definite, non-finite state or derivative) returns
 * fmi2Discard, leaves the FMU at the start of the step and enters
 * stepFailed, where fmi2GetBooleanStatus(fmi2Terminated) is true.
 */
#include <math.h>

#include "fmi2_instance.h"


/* fmi2DoStep accepts a currentCommunicationPoint this close to the FMU's
 * time (relative to max(1, |time|)): masters compute it as start + k*h. */
#define TIME_TOLERANCE 1e-9
/* Guard against a runaway substep count (h / max_internal_step). */
#define MAX_SUBSTEPS 1e9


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

    (void)noSetFMUStatePriorToCurrentPoint; /* FMU states are whole copies: no history kept */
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

/* Why the status queries but lastSuccessfulTime and terminated have no answer. */
#define NOT_AVAILABLE \
    "status kind %d is not available: fmi2DoStep is synchronous and never returns fmi2Pending"

/* A status query with no answer here: admitted, then discarded (`fmt` says why, of `s`). */
static fmi2Status unanswered_status(fmi2Component c, const char *fn, fmi2StatusKind s,
                                    const void *value, const char *fmt)
{
    Instance *inst = (Instance *)c;

    if (!admit_status(inst, fn, value)) {
        return fmi2Error;
    }
    return discard(inst, fn, fmt, (int)s);
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    return unanswered_status(c, "fmi2GetStatus", s, value, NOT_AVAILABLE);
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
    return unanswered_status(c, "fmi2GetIntegerStatus", s, value,
                             "status kind %d is not an Integer status");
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
    return unanswered_status(c, "fmi2GetStringStatus", s, value, NOT_AVAILABLE);
}

/* ------------------------- Co-Simulation: input and output derivatives */

/* modelDescription.xml declares canInterpolateInputs="false" and
 * maxOutputDerivativeOrder="0": only empty requests succeed; `why` a longer one fails. */
static fmi2Status empty_derivative_request(fmi2Component c, const char *fn, unsigned int modes,
                                           size_t nvr, const char *why)
{
    Instance *inst = (Instance *)c;

    if (!admit_cs(inst, fn, modes)) {
        return fmi2Error;
    }
    if (nvr > 0) {
        return fail(inst, fn, "%s", why);
    }
    return fmi2OK;
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                       size_t nvr, const fmi2Integer order[],
                                       const fmi2Real value[])
{
    (void)vr;
    (void)order;
    (void)value;
    return empty_derivative_request(c, "fmi2SetRealInputDerivatives", MODES_INPUT_DERIVATIVES,
                                    nvr, "not supported (canInterpolateInputs=\"false\" in "
                                    "modelDescription.xml): inputs are held constant over a step");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                        size_t nvr, const fmi2Integer order[],
                                        fmi2Real value[])
{
    (void)vr;
    (void)order;
    (void)value;
    return empty_derivative_request(c, "fmi2GetRealOutputDerivatives", MODES_OUTPUT_DERIVATIVES,
                                    nvr, "not supported (maxOutputDerivativeOrder=\"0\" in "
                                    "modelDescription.xml)");
}
