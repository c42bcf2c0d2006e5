/*
 * npid_sampler.c - the samplers' shared core and the Nussbaum PID's sampler
 * (see npid_sampler.h).  The order is SampledRun's: refuse a non-finite
 * measurement, compute u (the law's, or the deployment layer's command),
 * apply it (or the held one), check the command and zeta limits, then step xi.
 */
#include <math.h>
#include <stddef.h>

#include "npid_sampler.h"

int npid_finite_all(const double *v, int n)
{
    int i;

    for (i = 0; i < n; i++) {
        if (!isfinite(v[i])) {
            return 0;
        }
    }
    return 1;
}

int npid_sampler_run(NpidSamplerIo *io, const NpidSamplerLaw *law, void *sampler, double t)
{
    const int n = law->joints;
    const double *u = io->terms + NPID_T_U(n);
    int i, status = NPID_OK;

    if (!npid_finite_all(io->q, n) || !npid_finite_all(io->qd, n) ||
        !npid_finite_all(io->measured, io->n_measured)) {
        return NPID_NONFINITE_MEASUREMENT;
    }
    npid_reference(law->reference, t, io->terms + NPID_T_Q_REF(n), io->terms + NPID_T_QD_REF(n));
    law->command(sampler, t);
    for (i = 0; i < n; i++) {
        if (io->delay) {
            io->u_out[i] = io->u_held[i];
            io->u_held[i] = u[i];
        } else {
            io->u_out[i] = u[i];
        }
        if (!(-io->max_abs_u <= u[i] && u[i] <= io->max_abs_u)) { /* NaN fails both */
            status = NPID_U_EXCEEDED;
        }
    }
    if (status == NPID_OK && law->zeta >= 0 && !(fabs(io->xi[law->zeta]) <= io->max_zeta)) {
        status = NPID_ZETA_EXCEEDED;
    }
    if (status == NPID_OK && io->advance) {
        if (law->advance != NULL) {
            law->advance(sampler);
        } else {
            npid_advance(law->state, io->period, io->xi, io->dxi);
        }
    }
    return status;
}

/* The paper's law, or the deployment layer's command. */
static void npid_command(void *sampler, double t)
{
    NpidSampler *s = sampler;
    NpidSamplerIo *io = &s->io;

    if (s->deployment != NULL) {
        npid_deploy(&s->p, s->deployment, s->deployed, io->period, t, io->xi, io->q, io->qd,
                    io->terms, io->dxi, s->scratch);
    } else {
        npid_evaluate(&s->p, io->xi, io->q, io->qd, io->terms, io->dxi, s->scratch);
    }
}

static void npid_deployed_advance(void *sampler)
{
    NpidSampler *s = sampler;

    npid_deploy_advance(&s->p, s->deployment, s->io.period, s->io.xi, s->io.dxi);
}

NPID_EXPORT int npid_sample(NpidSampler *s, double t)
{
    const int n = s->p.joints;
    NpidSamplerLaw law = {n, npid_state_size(&s->p), n + s->p.nodes, &s->p, npid_command, NULL};

    if (s->deployment != NULL) {
        law.advance = npid_deployed_advance;
    }
    return npid_sampler_run(&s->io, &law, s, t);
}
