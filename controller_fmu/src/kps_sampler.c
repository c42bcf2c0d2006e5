/*
 * kps_sampler.c - one sample of the known-sign PID baseline (see kps_sampler.h).
 * The products group as in KnownSignPID._evaluate and terms() (numpy's
 * factor * 2.0 * gamma * e is ((factor * 2.0) * gamma) * e), so both round alike.
 */
#include <math.h>
#include <stddef.h>

#include "kps_sampler.h"
#include "npid_sampler.h"

#if defined(_WIN32)
#define KPS_EXPORT __declspec(dllexport)
#else
#define KPS_EXPORT __attribute__((visibility("default")))
#endif

/* u, its parts and d(xi)/dt from the references already in terms. */
static void kps_evaluate(const KpsSampler *s, int n)
{
    const double *q_ref = s->terms + NPID_T_Q_REF(n), *qd_ref = s->terms + NPID_T_QD_REF(n);
    double *terms = s->terms, two_gamma = 2.0 * s->gamma, gamma_sq = s->gamma * s->gamma;
    int i;

    for (i = 0; i < n; i++) {
        double e = q_ref[i] - s->q[i], e_dot = qd_ref[i] - s->qd[i];
        double psi = two_gamma * e + gamma_sq * s->xi[i] + e_dot;
        double factor = s->directions[i] * s->gain;
        terms[NPID_T_E(n) + i] = e;
        terms[NPID_T_E_DOT(n) + i] = e_dot;
        terms[NPID_T_PSI(n) + i] = psi;
        terms[NPID_T_U(n) + i] = factor * psi;
        terms[NPID_T_U_P(n) + i] = factor * 2.0 * s->gamma * e;
        terms[NPID_T_U_I(n) + i] = factor * s->gamma * s->gamma * s->xi[i];
        terms[NPID_T_U_D(n) + i] = factor * e_dot;
        s->dxi[i] = e;
    }
    s->dxi[n] = 0.0;
    terms[NPID_T_ZETA(n)] = 0.0;
    terms[NPID_T_N(n)] = -s->directions[0];
    terms[NPID_T_KAPPA(n)] = 0.0;
    terms[NPID_T_K_EFF(n)] = s->gain;
    terms[NPID_T_PSI_HAT_NORM(n)] = 0.0;
}

KPS_EXPORT int kps_sample(KpsSampler *s, double t)
{
    const int n = s->reference.joints;
    const double *u = s->terms + NPID_T_U(n);
    int i, status = NPID_OK;

    if (!npid_finite_all(s->q, n) || !npid_finite_all(s->qd, n) ||
        !npid_finite_all(s->measured, s->n_measured)) {
        return NPID_NONFINITE_MEASUREMENT;
    }
    npid_reference(&s->reference, t, s->terms + NPID_T_Q_REF(n), s->terms + NPID_T_QD_REF(n));
    kps_evaluate(s, n);
    for (i = 0; i < n; i++) {
        if (s->delay) {
            s->u_out[i] = s->u_held[i];
            s->u_held[i] = u[i];
        } else {
            s->u_out[i] = u[i];
        }
        if (!(-s->max_abs_u <= u[i] && u[i] <= s->max_abs_u)) { /* NaN fails both */
            status = NPID_U_EXCEEDED;
        }
    }
    if (status == NPID_OK && !(fabs(s->xi[n]) <= s->max_zeta)) {
        status = NPID_ZETA_EXCEEDED;
    }
    if (status == NPID_OK && s->advance) {
        npid_advance(n + 1, s->period, s->xi, s->dxi);
    }
    return status;
}
