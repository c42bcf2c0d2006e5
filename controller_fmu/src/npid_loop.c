/*
 * npid_loop.c - chunks of the sampled closed loop (see npid_loop.h).  Each
 * step does, in this order, what CompiledSampledRun.raw_loop does in Python:
 * read, (estimate,) sample, write, record, check, advance.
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
        if (++loop->since_beat >= loop->beat_every && loop->beat != NULL) {
            long calls = loop->since_beat;
            loop->since_beat = 0;
            if (loop->beat(calls)) {
                return NPID_LOOP_STOPPED;
            }
        }
        if (status > NPID_LAST_GOOD_STATUS) {
            loop->status = status;
            loop->t_failed = start;
            return NPID_LOOP_STEP_FAILED;
        }
    }
    return NPID_LOOP_CHUNK_DONE;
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
    return advance_plant(loop, t);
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
