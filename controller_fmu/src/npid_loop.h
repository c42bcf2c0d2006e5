/*
 * npid_loop.h - whole chunks of the sampled closed loop in C, for the Python
 * master's compiled path (fmu_ctrl/sim/sampled_compiled.py, through ctypes).
 *
 * One call runs control steps until the chunk ends or something happens: per
 * step it reads the plant's outputs (fmi2GetReal), estimates the velocities
 * when asked, runs one controller sample (npid_sample or ssw_sample, through
 * a function pointer), writes the command (fmi2SetReal), records a results
 * row when due (into a row buffer, each column copied from the address the
 * Python side computed from the results layout), checks the row and command
 * limits, and advances the plant: by `substeps` calls of fmi2DoStep, or, for
 * a model-exchange plant, by integrating its derivatives over the period
 * (held_dopri5.h) and completing the integrator step as
 * ModelExchangePlant.completed_integrator_step does.  The
 * order of every operation is the per-step loop's (CompiledSampledRun's),
 * so the rows are the same doubles and a run that breaks a limit stops at
 * the same step.  The plant's fmi2 functions and instance are those the
 * Python side's fmu/ package hands over (fmu_ctrl/fmu/raw_fmi.py): this
 * file is the only C that calls a plant FMU.  No allocation, no I/O.
 */
#ifndef NPID_LOOP_H
#define NPID_LOOP_H

#include <stddef.h>

#include "held_dopri5.h"

/* The FMI 2.0 signatures of the three calls (fmi2Component is void *, fmi2ValueReference
 * unsigned int, fmi2Status and fmi2Boolean int), spelled out so no FMI header is needed. */
typedef int (*NpidGetReal)(void *component, const unsigned int *vr, size_t nvr, double *value);
typedef int (*NpidSetReal)(void *component, const unsigned int *vr, size_t nvr,
                           const double *value);
typedef int (*NpidDoStep)(void *component, double t, double h, int no_set_state_prior);
/* The model-exchange calls (fmi2Real is double). */
typedef int (*NpidSetTime)(void *component, double t);
typedef int (*NpidSetStates)(void *component, const double *x, size_t nx);
typedef int (*NpidGetDerivatives)(void *component, double *dx, size_t nx);
typedef int (*NpidCompletedStep)(void *component, int no_set_state_prior, int *enter_event,
                                 int *terminate);
/* npid_sample or ssw_sample, their sampler as void *. */
typedef int (*NpidSampleFunction)(void *sampler, double t);
/* Told of `calls` fmi2DoStep (or fmi2GetDerivatives) calls, the watchdog's beats; nonzero
 * stops the loop. */
typedef int (*NpidBeat)(long calls);

/* What ended a call of npid_loop_run (the step it ended at is in `k`). */
enum {
    NPID_LOOP_CHUNK_DONE = 0,  /* k_end reached or the row buffer full: call again */
    NPID_LOOP_FINISHED = 1,    /* the last step is done: the run reached its stop time */
    NPID_LOOP_ROW_LIMIT = 2,   /* the row just recorded breaks a limit (the recorder words it) */
    NPID_LOOP_COMMAND = 3,     /* the sample broke a limit: `code` is npid_sample's */
    NPID_LOOP_NONFINITE = 4,   /* a measurement not finite: the plant is at fault */
    NPID_LOOP_GET_FAILED = 5,  /* fmi2GetReal returned `status` > fmi2Warning */
    NPID_LOOP_SET_FAILED = 6,  /* fmi2SetReal returned `status` */
    NPID_LOOP_STEP_FAILED = 7, /* fmi2DoStep at `t_failed` returned `status` */
    NPID_LOOP_STOPPED = 8,     /* the beat callback asked to stop (wall time, interrupt) */
    NPID_LOOP_MODEL_FAILED = 9, /* the model-exchange call `failed_call` at `t_failed`
                                 * returned `status` */
    NPID_LOOP_INTEGRATION_FAILED = 10, /* held_dopri5_advance from `t_failed` returned `code` */
    NPID_LOOP_MODEL_ASKED = 11 /* fmi2CompletedIntegratorStep at `t_failed` asked to terminate
                                * (`code` 1) or for an event (`code` 2) */
};

/* The model-exchange calls that can fail (NPID_LOOP_MODEL_FAILED's `failed_call`; its `code`
 * says where: 0 in a right-hand side, 1 while completing the integrator step). */
enum {
    NPID_CALL_SET_TIME = 1,
    NPID_CALL_SET_STATES = 2,
    NPID_CALL_DERIVATIVES = 3,
    NPID_CALL_GET_REAL = 4,
    NPID_CALL_COMPLETED = 5
};

/* Velocity estimators (the scenario's plant.velocity_estimator). */
enum { NPID_MEASURED = 0, NPID_BACKWARD_DIFFERENCE = 1, NPID_FILTERED_DERIVATIVE = 2 };

typedef struct {
    /* the plant, handed over by fmu/ */
    void *component;
    NpidGetReal get_real;
    NpidSetReal set_real;
    NpidDoStep do_step;
    const unsigned int *vr_y;
    size_t n_y;
    double *y;                  /* measured outputs: q, qd if mapped, torques if mapped */
    const unsigned int *vr_u;
    size_t n_u;
    const double *u;            /* the command buffer the sampler writes */
    int torques;                /* 1: read the outputs again before a row (tau follows u) */
    /* the controller */
    NpidSampleFunction sample;
    void *sampler;
    int *advance;               /* the sampler's advance flag, cleared at the last step */
    int joints;
    /* velocity estimation (estimator != NPID_MEASURED): qd_estimate from y[0..n-1];
     * the caller starts q_previous at the positions before the first step, at rest */
    int estimator;
    double decay;               /* the filtered derivative's exp(-2 pi f_c h) */
    double *q_previous;         /* n */
    double *qd_estimate;        /* n, the sampler reads its qd here */
    /* the time grid */
    double period;              /* h */
    double step;                /* h / substeps */
    int substeps;
    long total;                 /* the last step's index: round(stop_time / h) */
    long record_every;
    /* the rows */
    double t;                   /* the time of the current step (the rows' time column) */
    int n_columns;
    const double *const *columns; /* n_columns addresses, copied in this order */
    double *rows;               /* capacity rows of n_columns */
    long capacity;
    long count;                 /* rows written since the caller last emptied the buffer */
    /* the row limits (columns of q, u, zeta in a row, from the results layout) */
    int q_column, u_column, zeta_column;
    double max_abs_q, max_abs_u, max_zeta;
    /* where and why it stopped */
    long k;                     /* the next step to run; after an event, the step it came at */
    int code;                   /* NPID_LOOP_COMMAND: npid_sample's return code */
    int status;                 /* the failed FMI call's status */
    double t_failed;            /* NPID_LOOP_STEP_FAILED: the doStep's start time */
    /* the beats: after each fmi2DoStep and before each fmi2GetDerivatives, as the per-step loop
     * beats */
    NpidBeat beat;              /* NULL: none; called once beat_every calls are due */
    long beat_every;            /* the caller tunes it (1 for a slow FMU) */
    long since_beat;            /* calls not yet told (the caller takes the rest) */
    /* the disturbance tau_d(t) at the plant input (fmu_ctrl/sim/disturbance.py), none when
     * disturbance_rows is 0: the FMU is then handed u + tau_d(t) (the raw path's mapping
     * scales nothing), t the doStep's start or the right-hand side's time, or at a sample the
     * last doStep's or integrator step's end (0 first) */
    int disturbance_rows;       /* k >= 2 rows of the table */
    const double *disturbance_times;  /* k non-decreasing times, a time twice is a step */
    const double *disturbance_values; /* [row][joint], in the FMU input's unit */
    double *u_plant;            /* n: u + tau_d(t), what fmi2SetReal is given */
    double t_input;             /* the time of tau_d at the next sample's write */
    /* a model-exchange plant when set_time is not NULL (do_step is then unused): each period
     * integrated by held_dopri5_advance over the FMU's derivatives with the command held */
    NpidSetTime set_time;
    NpidSetStates set_states;
    NpidGetDerivatives get_derivatives;
    NpidCompletedStep completed_step;
    HeldDopri5 *integrator;
    double *x;                  /* the continuous states, integrator->n (the caller's start) */
    int failed_call;            /* NPID_LOOP_MODEL_FAILED: an NPID_CALL_* */
    int pending;                /* the event a right-hand side stopped the integration with */
} NpidLoop;

/* Run steps loop->k .. k_end - 1, or up to the first event; return the event. */
int npid_loop_run(NpidLoop *loop, long k_end);

#endif /* NPID_LOOP_H */
