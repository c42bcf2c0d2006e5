/*
 * npid_law.c - the Nussbaum PID's part of the continuous-mode right-hand side
 * for the Python master (fmu_ctrl/continuous_compiled.py): reference, command
 * and d(xi)/dt at one (t, xi) in one foreign call, reading q and q_dot where
 * the plant's outputs already are and writing u where its inputs go.
 * The equations are npid_reference and npid_evaluate (nussbaum_pid.c).
 */
#include <math.h>

#include "nussbaum_pid.h"

#if defined(_WIN32)
#define NPID_EXPORT __declspec(dllexport)
#else
#define NPID_EXPORT __attribute__((visibility("default")))
#endif

/* Mirrored by NpidLaw in fmu_ctrl/continuous_compiled.py. */
typedef struct {
    NpidParameters p;
    const double *q, *qd;     /* measured positions and velocities, n each */
    const double *measured;   /* every measured output, checked for finiteness */
    int n_measured;
    double *u_out;            /* the command, n */
    double *terms;            /* NPID_TERMS(n) */
    double *scratch;          /* 4 n + n_p */
} NpidLaw;

/*
 * Write u to s->u_out, d(xi)/dt to dxi and every recorded term to s->terms.
 * Returns 1 if a measured output is not finite (the terms are computed all
 * the same: the caller decides whether that is the FMU's fault), else 0.
 */
NPID_EXPORT int npid_law(const NpidLaw *s, double t, const double *xi, double *dxi)
{
    const int n = s->p.joints;
    int i, code = 0;

    for (i = 0; i < s->n_measured; i++) {
        if (!isfinite(s->measured[i])) {
            code = 1;
        }
    }
    npid_reference(&s->p, t, s->terms + NPID_T_Q_REF(n), s->terms + NPID_T_QD_REF(n));
    npid_evaluate(&s->p, xi, s->q, s->qd, s->terms, dxi, s->scratch);
    for (i = 0; i < n; i++) {
        s->u_out[i] = s->terms[NPID_T_U(n) + i];
    }
    return code;
}
