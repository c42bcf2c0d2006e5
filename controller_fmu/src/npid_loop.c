/*
 * npid_loop.c - chunks of the sampled closed loop (see npid_loop.h).  Each
 * step does, in this order, what CompiledSampledRun.raw_loop does in Python:
 * read, (estimate,) sample, write, record, check, advance (doSteps, or the
 * model-exchange integration of HeldInputIntegration.advance).
 */
#include <math.h>

#include "npid_loop.h"
#include "npid_sampler.h"

#if defined(_WIN32)
#define NPID_LOOP_EXPORT __declspec(dllexport)
#else
#define NPID_LOOP_EXPORT __attribute__((visibility("default")))
#endif

/* fmi2Status values up to fmi2Warning let the run go on. */
#define NPID_LAST_GOOD_STATUS 1

/* The sampled estimators of fmu_ctrl/controllers/estimation.py, element by element. */
static void estimate_velocities(NpidLoop *loop)
{
    const double *q = loop->y;
    double keep = 1.0 - loop->decay;
    int i;

    for (i = 0; i < loop->joints; i++) {
        double difference = (q[i] - loop->q_previous[i]) / loop->period;
        if (loop->estimator == NPID_FILTERED_DERIVATIVE) {
            loop->qd_estimate[i] = loop->decay * loop->qd_estimate[i] + keep * difference;
        } else {
            loop->qd_estimate[i] = difference;
        }
        loop->q_previous[i] = q[i];
    }
}

/* Whether max |row[first..first+n-1]| > bound (Recorder.limit_violation on finite rows). */
static int exceeds(const double *row, int first, int n, double bound)
{
    int i;

    for (i = 0; i < n; i++) {
        if (fabs(row[first + i]) > bound) {
            return 1;
        }
    }
    return 0;
}

/* Copy the row of this step into the buffer; return whether it breaks a limit. */
static int record_row(NpidLoop *loop)
{
    double *row = loop->rows + loop->count * loop->n_columns;
    int i;

    for (i = 0; i < loop->n_columns; i++) {
        row[i] = *loop->columns[i];
    }
    loop->count++;
    if (!npid_finite_all(row, loop->n_columns)) {
        return 1;
    }
    return exceeds(row, loop->q_column, loop->joints, loop->max_abs_q) ||
           exceeds(row, loop->u_column, loop->joints, loop->max_abs_u) ||
           fabs(row[loop->zeta_column]) > loop->max_zeta;
}

/* tau_d(t) of TableDisturbance.at, the same operations: the rows at or before t (bisect_right),
 * the end rows outside the table, else the straight line between the rows around t. */
static void disturbance_at(const NpidLoop *loop, double t, double *tau)
{
    const double *times = loop->disturbance_times, *values = loop->disturbance_values;
    const int n = loop->joints, rows = loop->disturbance_rows;
    int lo = 0, hi = rows, i;

    while (lo < hi) { /* the first row after t */
        int mid = lo + (hi - lo) / 2;
        if (t < times[mid]) {
            hi = mid;
        } else {
            lo = mid + 1;
        }
    }
    if (lo == 0 || lo == rows) {
        const double *row = values + (lo == 0 ? 0 : rows - 1) * n;
        for (i = 0; i < n; i++) {
            tau[i] = row[i];
        }
        return;
    }
    {
        const double *a = values + (lo - 1) * n, *b = values + lo * n;
        double w = (t - times[lo - 1]) / (times[lo] - times[lo - 1]);
        for (i = 0; i < n; i++) {
            tau[i] = a[i] + w * (b[i] - a[i]);
        }
    }
}

/* Hand the FMU the command: u itself, or u + tau_d(t) with a disturbance; the status. */
static int write_command(NpidLoop *loop, double t)
{
    int i;

    if (loop->disturbance_rows == 0) {
        return loop->set_real(loop->component, loop->vr_u, loop->n_u, loop->u);
    }
    disturbance_at(loop, t, loop->u_plant);
    for (i = 0; i < loop->joints; i++) {
        loop->u_plant[i] = loop->u[i] + loop->u_plant[i];
    }
    return loop->set_real(loop->component, loop->vr_u, loop->n_u, loop->u_plant);
}

/* Count one call toward the beat; return whether the beat callback asked to stop. */
static int beat_stops(NpidLoop *loop)
{
    if (++loop->since_beat >= loop->beat_every && loop->beat != NULL) {
        long calls = loop->since_beat;
        loop->since_beat = 0;
        return loop->beat(calls);
    }
    return 0;
}

/* fmi2DoStep `substeps` times over [t, t + h]; return an event or CHUNK_DONE. */
static int advance_plant(NpidLoop *loop, double t)
{
    int j, status;

    for (j = 0; j < loop->substeps; j++) {
        double start = t + (double)j * loop->step;
        if (loop->disturbance_rows != 0) { /* tau_d at the doStep's start, u held */
            status = write_command(loop, start);
            if (status > NPID_LAST_GOOD_STATUS) {
                loop->status = status;
                return NPID_LOOP_SET_FAILED;
            }
            loop->t_input = start + loop->step;
        }
        status = loop->do_step(loop->component, start, loop->step, 1);
        if (beat_stops(loop)) {
            return NPID_LOOP_STOPPED;
        }
        if (status > NPID_LAST_GOOD_STATUS) {
            loop->status = status;
            loop->t_failed = start;
            return NPID_LOOP_STEP_FAILED;
        }
    }
    return NPID_LOOP_CHUNK_DONE;
}

/* Keep why model-exchange call `call` failed (`code`: 0 in a right-hand side, 1 while
 * completing a step); return the event. */
static int model_failed(NpidLoop *loop, int call, int code, int status, double t)
{
    loop->failed_call = call;
    loop->code = code;
    loop->status = status;
    loop->t_failed = t;
    return NPID_LOOP_MODEL_FAILED;
}

/* Set the FMU's time and states (ModelExchangePlant.set_time_and_states); return 0, or the
 * NPID_CALL_* that failed with its status in *status. */
static int set_point(NpidLoop *loop, double t, const double *x, int *status)
{
    *status = loop->set_time(loop->component, t);
    if (*status > NPID_LAST_GOOD_STATUS) {
        return NPID_CALL_SET_TIME;
    }
    *status = loop->set_states(loop->component, x, (size_t)loop->integrator->n);
    return *status > NPID_LAST_GOOD_STATUS ? NPID_CALL_SET_STATES : 0;
}

/* The held-input right-hand side: the FMU's derivatives at (t, x), the command as last set
 * (HeldInputIntegration._plant_derivative); nonzero stops the integration, the event kept. */
static int model_derivatives(void *context, double t, const double *x, double *dx)
{
    NpidLoop *loop = context;
    int status, call;

    if (loop->disturbance_rows != 0) { /* u held, tau_d(t) (DisturbedPlant.set_time_and_states) */
        status = write_command(loop, t);
        if (status > NPID_LAST_GOOD_STATUS) {
            loop->status = status;
            loop->pending = NPID_LOOP_SET_FAILED;
            return 1;
        }
    }
    call = set_point(loop, t, x, &status);
    if (call != 0) {
        loop->pending = model_failed(loop, call, 0, status, t);
        return 1;
    }
    if (beat_stops(loop)) {
        loop->pending = NPID_LOOP_STOPPED;
        return 1;
    }
    status = loop->get_derivatives(loop->component, dx, (size_t)loop->integrator->n);
    if (status > NPID_LAST_GOOD_STATUS) {
        loop->pending = model_failed(loop, NPID_CALL_DERIVATIVES, 0, status, t);
        return 1;
    }
    return 0;
}

/* End the integrator step at (t, x) as ModelExchangePlant.completed_integrator_step does:
 * the outputs evaluated there, then fmi2CompletedIntegratorStep; return an event. */
static int complete_step(NpidLoop *loop, double t)
{
    int enter_event = 0, terminate = 0, status, call = set_point(loop, t, loop->x, &status);

    if (call == 0) {
        status = loop->get_real(loop->component, loop->vr_y, loop->n_y, loop->y);
        call = status > NPID_LAST_GOOD_STATUS ? NPID_CALL_GET_REAL : 0;
    }
    if (call != 0) {
        return model_failed(loop, call, 1, status, t);
    }
    if (beat_stops(loop)) { /* the plant's _call beats before the call */
        return NPID_LOOP_STOPPED;
    }
    status = loop->completed_step(loop->component, 1, &enter_event, &terminate);
    if (status > NPID_LAST_GOOD_STATUS) {
        return model_failed(loop, NPID_CALL_COMPLETED, 1, status, t);
    }
    if (terminate || enter_event) {
        loop->code = terminate ? 1 : 2;
        loop->t_failed = t;
        return NPID_LOOP_MODEL_ASKED;
    }
    loop->t_input = t; /* the next sample's command carries tau_d at the step's end */
    return NPID_LOOP_CHUNK_DONE;
}

/* Integrate the model-exchange plant over [t, t + h], u held; return an event or CHUNK_DONE. */
static int advance_model(NpidLoop *loop, double t)
{
    const double t_end = t + loop->period;
    int code = held_dopri5_advance(loop->integrator, model_derivatives, loop, t, t_end, loop->x);

    if (code == HELD_DOPRI5_STOPPED) {
        return loop->pending;
    }
    if (code != HELD_DOPRI5_DONE) {
        loop->code = code;
        loop->t_failed = t;
        return NPID_LOOP_INTEGRATION_FAILED;
    }
    return complete_step(loop, t_end);
}

/* One control step at loop->k; return an event, or CHUNK_DONE to go on. */
static int one_step(NpidLoop *loop)
{
    const long k = loop->k;
    const double t = (double)k * loop->period;
    const int last = k == loop->total;
    int status, code;

    loop->t = t;
    status = loop->get_real(loop->component, loop->vr_y, loop->n_y, loop->y);
    if (status > NPID_LAST_GOOD_STATUS) {
        loop->status = status;
        return NPID_LOOP_GET_FAILED;
    }
    if (loop->estimator != NPID_MEASURED) {
        estimate_velocities(loop);
    }
    if (last) {
        *loop->advance = 0;
    }
    code = loop->sample(loop->sampler, t);
    if (code == NPID_NONFINITE_MEASUREMENT) {
        return NPID_LOOP_NONFINITE;
    }
    status = write_command(loop, loop->t_input);
    if (status > NPID_LAST_GOOD_STATUS) {
        loop->status = status;
        return NPID_LOOP_SET_FAILED;
    }
    if (k % loop->record_every == 0) {
        if (loop->torques) { /* the status is not checked, as the per-step loop does not */
            loop->get_real(loop->component, loop->vr_y, loop->n_y, loop->y);
        }
        if (record_row(loop)) {
            return NPID_LOOP_ROW_LIMIT;
        }
    }
    if (code != NPID_OK) {
        loop->code = code;
        return NPID_LOOP_COMMAND;
    }
    if (last) {
        return NPID_LOOP_FINISHED;
    }
    return loop->set_time != NULL ? advance_model(loop, t) : advance_plant(loop, t);
}

NPID_LOOP_EXPORT int npid_loop_run(NpidLoop *loop, long k_end)
{
    while (loop->k < k_end && loop->count < loop->capacity) {
        int event = one_step(loop);
        if (event != NPID_LOOP_CHUNK_DONE) {
            return event;
        }
        loop->k++;
    }
    return NPID_LOOP_CHUNK_DONE;
}
