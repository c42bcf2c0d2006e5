/*
 * kps_sampler.c - one sample of the known-sign PID baseline (see kps_sampler.h).
 * The products group as in KnownSignPID._evaluate and terms() (numpy's
 * factor * 2.0 * gamma * e is ((factor * 2.0) * gamma) * e), so both round alike.
 */
#include <math.h>
#include <stddef.h>

#include "kps_sampler.h"

/* u, its parts and d(xi)/dt from the references already in terms. */
static void kps_command(void *sampler, double t)
{
    const KpsSampler *s = sampler;
    const NpidSamplerIo *io = &s->io;
    const int n = s->reference.joints;
    const double *q_ref = io->terms + NPID_T_Q_REF(n), *qd_ref = io->terms + NPID_T_QD_REF(n);
    double *terms = io->terms, two_gamma = 2.0 * s->gamma, gamma_sq = s->gamma * s->gamma;
    int i;

    (void)t;
    for (i = 0; i < n; i++) {
        double e = q_ref[i] - io->q[i], e_dot = qd_ref[i] - io->qd[i];
        double psi = two_gamma * e + gamma_sq * io->xi[i] + e_dot;
        double factor = s->directions[i] * s->gain;
        terms[NPID_T_E(n) + i] = e;
        terms[NPID_T_E_DOT(n) + i] = e_dot;
        terms[NPID_T_PSI(n) + i] = psi;
        terms[NPID_T_U(n) + i] = factor * psi;
        terms[NPID_T_U_P(n) + i] = factor * 2.0 * s->gamma * e;
        terms[NPID_T_U_I(n) + i] = factor * s->gamma * s->gamma * io->xi[i];
        terms[NPID_T_U_D(n) + i] = factor * e_dot;
        io->dxi[i] = e;
    }
    io->dxi[n] = 0.0;
    terms[NPID_T_ZETA(n)] = 0.0;
    terms[NPID_T_N(n)] = -s->directions[0];
    terms[NPID_T_KAPPA(n)] = 0.0;
    terms[NPID_T_K_EFF(n)] = s->gain;
    terms[NPID_T_PSI_HAT_NORM(n)] = 0.0;
}

NPID_EXPORT int kps_sample(KpsSampler *s, double t)
{
    const int n = s->reference.joints;
    const NpidSamplerLaw law = {n, n + 1, n, &s->reference, kps_command, NULL};

    return npid_sampler_run(&s->io, &law, s, t);
}
