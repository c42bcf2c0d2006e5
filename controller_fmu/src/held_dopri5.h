/*
 * held_dopri5.h - the integration of a model-exchange plant over one control
 * period with the command held, for the loop in C (npid_loop.c).
 *
 * The Python master integrates that period with scipy's ode("dopri5"),
 * restarted at every sample (fmu_ctrl/sim/sampled.py, HeldInputIntegration):
 * the Dormand-Prince 5(4) pair with Hairer's step-size control, scalar
 * tolerances, a first step given, no dense output.  scipy's integrator calls
 * a Python function for every right-hand side and has no entry point that
 * takes a C function, so the loop in C carries this integrator: the same
 * method, the same defaults (safety 0.9, step ratio within [0.2, 10], Lund
 * stabilisation beta 0.04, unit roundoff 2.22e-16, stiffness test every 1000
 * accepted steps) and the same floating-point operations in the same order,
 * so the states it returns are the same doubles (tests/sim/test_held_dopri5.py
 * holds the two to equality, and docs/performance.md says why it exists).
 * Pure arithmetic: the right-hand side is a callback, no FMI, no allocation.
 */
#ifndef HELD_DOPRI5_H
#define HELD_DOPRI5_H

/* dx = f(t, x) into dx; nonzero stops the integration (HELD_DOPRI5_STOPPED). */
typedef int (*HeldRhs)(void *context, double t, const double *x, double *dx);

/* What held_dopri5_advance returns: 1 as scipy's dopri5 on success, its codes < 0 else. */
enum {
    HELD_DOPRI5_DONE = 1,
    HELD_DOPRI5_TOO_MANY_STEPS = -2, /* more than max_steps steps ("larger nsteps is needed") */
    HELD_DOPRI5_STEP_TOO_SMALL = -3, /* "step size becomes too small" */
    HELD_DOPRI5_STIFF = -4,          /* "problem is probably stiff (interrupted)" */
    HELD_DOPRI5_STOPPED = -100       /* the right-hand side returned nonzero */
};

typedef struct {
    int n;              /* states */
    double rtol, atol;  /* scalar tolerances */
    double first_step;  /* the first step's size (scipy's first_step) */
    long max_steps;     /* scipy's nsteps */
    double *work;       /* 10 n doubles: two trial states, seven stages, the error */
    long evaluations;   /* right-hand sides evaluated so far (never reset here) */
} HeldDopri5;

/* Integrate x (n states, in place) from t to t_end; return a code above. */
int held_dopri5_advance(HeldDopri5 *s, HeldRhs rhs, void *context, double t, double t_end,
                        double *x);

#endif /* HELD_DOPRI5_H */
