/*
 * held_dopri5.c - one control period of a model-exchange plant, Dormand-Prince 5(4)
 * (see held_dopri5.h).  Every expression keeps the operand order of scipy's dopri5
 * (scipy/integrate/src/dop.c, itself Hairer's DOPRI5): reordering a sum or
 * folding h into a coefficient changes the last bit, and the states are held equal
 * to scipy's by the tests.  The library is built with -ffp-contract=off for the same
 * reason (no fused multiply-add where scipy has none).
 */
#include <math.h>

#include "held_dopri5.h"

/* Exported so the tests can hold it to scipy's dopri5 on equations of their own. */
#if defined(_WIN32)
#define HELD_DOPRI5_EXPORT __declspec(dllexport)
#else
#define HELD_DOPRI5_EXPORT __attribute__((visibility("default")))
#endif

/* scipy's ode("dopri5") defaults, where its wrapper leaves the settings at zero. */
#define SAFETY 0.9
#define FACTOR_MIN 0.2  /* hnew / h >= FACTOR_MIN */
#define FACTOR_MAX 10.0 /* hnew / h <= FACTOR_MAX */
#define BETA 0.04       /* Lund stabilisation */
#define UROUND 2.220446049250313e-16
#define STIFF_EVERY 1000 /* accepted steps between stiffness tests */
#define STIFF_TESTS 15   /* stiff tests in a row (at most 5 others between) that end it */

/* The Dormand-Prince 5(4) pair: nodes, stages, and the error weights (5th minus 4th order
 * weights; stage 2 has none).  Hairer, Norsett and Wanner, Solving ODEs I, II.5. */
static const double C2 = 0.2, C3 = 0.3, C4 = 0.8, C5 = 8.0 / 9.0;
static const double A21 = 0.2;
static const double A31 = 3.0 / 40.0, A32 = 9.0 / 40.0;
static const double A41 = 44.0 / 45.0, A42 = -56.0 / 15.0, A43 = 32.0 / 9.0;
static const double A51 = 19372.0 / 6561.0, A52 = -25360.0 / 2187.0, A53 = 64448.0 / 6561.0,
                    A54 = -212.0 / 729.0;
static const double A61 = 9017.0 / 3168.0, A62 = -355.0 / 33.0, A63 = 46732.0 / 5247.0,
                    A64 = 49.0 / 176.0, A65 = -5103.0 / 18656.0;
static const double A71 = 35.0 / 384.0, A73 = 500.0 / 1113.0, A74 = 125.0 / 192.0,
                    A75 = -2187.0 / 6784.0, A76 = 11.0 / 84.0;
static const double E1 = 71.0 / 57600.0, E3 = -71.0 / 16695.0, E4 = 71.0 / 1920.0,
                    E5 = -17253.0 / 339200.0, E6 = 22.0 / 525.0, E7 = -1.0 / 40.0;

/* The work array cut into its parts: trial states, seven stages (k7 is f at the 5th-order
 * solution, the next step's k1), the error estimate. */
typedef struct {
    double *y1, *ysti, *k1, *k2, *k3, *k4, *k5, *k6, *k7, *error;
} Stages;

static Stages stages_of(const HeldDopri5 *s)
{
    double *w = s->work;
    const int n = s->n;
    Stages stages = {w, w + n, w + 2 * n, w + 3 * n, w + 4 * n,
                     w + 5 * n, w + 6 * n, w + 7 * n, w + 8 * n, w + 9 * n};
    return stages;
}

static int evaluate(HeldDopri5 *s, HeldRhs rhs, void *context, double t, const double *x,
                    double *dx)
{
    s->evaluations++;
    return rhs(context, t, x, dx);
}

/* One trial step of size h from (t, x) with k1 = f(t, x): the 5th-order solution in y1,
 * the stages, the error estimate; nonzero if the right-hand side stopped it. */
static int trial_step(HeldDopri5 *s, HeldRhs rhs, void *context, double t, double h,
                      const double *x, const Stages *w)
{
    const int n = s->n;
    const double t_next = t + h;
    int i;

    for (i = 0; i < n; i++) { /* h * A21 first, as scipy multiplies */
        w->y1[i] = x[i] + h * A21 * w->k1[i];
    }
    if (evaluate(s, rhs, context, t + C2 * h, w->y1, w->k2)) {
        return 1;
    }
    for (i = 0; i < n; i++) {
        w->y1[i] = x[i] + h * (A31 * w->k1[i] + A32 * w->k2[i]);
    }
    if (evaluate(s, rhs, context, t + C3 * h, w->y1, w->k3)) {
        return 1;
    }
    for (i = 0; i < n; i++) {
        w->y1[i] = x[i] + h * (A41 * w->k1[i] + A42 * w->k2[i] + A43 * w->k3[i]);
    }
    if (evaluate(s, rhs, context, t + C4 * h, w->y1, w->k4)) {
        return 1;
    }
    for (i = 0; i < n; i++) {
        w->y1[i] = x[i] + h * (A51 * w->k1[i] + A52 * w->k2[i] + A53 * w->k3[i] +
                               A54 * w->k4[i]);
    }
    if (evaluate(s, rhs, context, t + C5 * h, w->y1, w->k5)) {
        return 1;
    }
    for (i = 0; i < n; i++) {
        w->ysti[i] = x[i] + h * (A61 * w->k1[i] + A62 * w->k2[i] + A63 * w->k3[i] +
                                 A64 * w->k4[i] + A65 * w->k5[i]);
    }
    if (evaluate(s, rhs, context, t_next, w->ysti, w->k6)) {
        return 1;
    }
    for (i = 0; i < n; i++) {
        w->y1[i] = x[i] + h * (A71 * w->k1[i] + A73 * w->k3[i] + A74 * w->k4[i] +
                               A75 * w->k5[i] + A76 * w->k6[i]);
    }
    if (evaluate(s, rhs, context, t_next, w->y1, w->k7)) {
        return 1;
    }
    for (i = 0; i < n; i++) {
        w->error[i] = (E1 * w->k1[i] + E3 * w->k3[i] + E4 * w->k4[i] + E5 * w->k5[i] +
                       E6 * w->k6[i] + E7 * w->k7[i]) * h;
    }
    return 0;
}

/* The error of the trial step relative to the tolerances, root mean square. */
static double error_norm(const HeldDopri5 *s, const double *x, const Stages *w)
{
    double err = 0.0;
    int i;

    for (i = 0; i < s->n; i++) {
        double scale = s->atol + s->rtol * fmax(fabs(x[i]), fabs(w->y1[i]));
        err += pow(w->error[i] / scale, 2);
    }
    return sqrt(err / s->n);
}

/* Hairer's estimate of h |lambda| for the stiffness test, or `previous` if it cannot say. */
static double stiffness_estimate(const HeldDopri5 *s, double h, const Stages *w, double previous)
{
    double numerator = 0.0, denominator = 0.0;
    int i;

    for (i = 0; i < s->n; i++) {
        numerator += pow(w->k7[i] - w->k6[i], 2);
        denominator += pow(w->y1[i] - w->ysti[i], 2);
    }
    return denominator > 0.0 ? h * sqrt(numerator / denominator) : previous;
}

HELD_DOPRI5_EXPORT int held_dopri5_advance(HeldDopri5 *s, HeldRhs rhs, void *context, double t,
                                           double t_end, double *x)
{
    const Stages w = stages_of(s);
    const double exponent = 0.2 - BETA * 0.75;
    const double shrink_max = 1.0 / FACTOR_MIN, grow_max = 1.0 / FACTOR_MAX;
    const double direction = copysign(1.0, t_end - t), h_max = fabs(t_end - t);
    double h = s->first_step, fac_old = 1.0e-4, h_lambda = 0.0;
    long steps = 0, accepted = 0;
    int last = 0, rejected = 0, stiff = 0, not_stiff = 0, i;

    if (evaluate(s, rhs, context, t, x, w.k1)) {
        return HELD_DOPRI5_STOPPED;
    }
    for (;;) {
        double err, fac11, fac, h_new;
        if (steps > s->max_steps) {
            return HELD_DOPRI5_TOO_MANY_STEPS;
        }
        if (0.1 * fabs(h) <= fabs(t) * UROUND) {
            return HELD_DOPRI5_STEP_TOO_SMALL;
        }
        if ((t + 1.01 * h - t_end) * direction > 0.0) { /* the last step lands on t_end */
            h = t_end - t;
            last = 1;
        }
        steps++;
        if (trial_step(s, rhs, context, t, h, x, &w)) {
            return HELD_DOPRI5_STOPPED;
        }
        err = error_norm(s, x, &w);
        fac11 = pow(err, exponent);
        fac = fac11 / pow(fac_old, BETA);
        fac = fmax(grow_max, fmin(shrink_max, fac / SAFETY));
        h_new = h / fac;
        if (!(err <= 1.0)) { /* rejected (a NaN error too, as in scipy) */
            h_new = h / fmin(shrink_max, fac11 / SAFETY);
            rejected = 1;
            last = 0;
            h = h_new;
            continue;
        }
        fac_old = fmax(err, 1.0e-4);
        accepted++;
        if (accepted % STIFF_EVERY == 0 || stiff > 0) {
            h_lambda = stiffness_estimate(s, h, &w, h_lambda);
            if (h_lambda > 3.25) {
                not_stiff = 0;
                if (++stiff == STIFF_TESTS) {
                    return HELD_DOPRI5_STIFF;
                }
            } else if (++not_stiff == 6) {
                stiff = 0;
            }
        }
        for (i = 0; i < s->n; i++) {
            w.k1[i] = w.k7[i];
            x[i] = w.y1[i];
        }
        t = t + h;
        if (last) {
            return HELD_DOPRI5_DONE;
        }
        if (fabs(h_new) > h_max) {
            h_new = direction * h_max;
        }
        if (rejected) { /* no growth right after a rejection */
            h_new = direction * fmin(fabs(h_new), fabs(h));
        }
        rejected = 0;
        h = h_new;
    }
}
