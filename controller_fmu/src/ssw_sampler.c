/*
 * ssw_sampler.c - one sample of the sign-switching PID for the Python
 * master (see ssw_sampler.h); the equations are in sign_switching.c and
 * switching_deployment.c, the rest of the sample in npid_sampler.c.
 */
#include <stddef.h>

#include "ssw_sampler.h"
#include "switching_deployment.h"

/* Vbar(0) at the first sample, the switches due now (before the command), the command. */
static void ssw_command(void *sampler, double t)
{
    SswSampler *s = sampler;
    NpidSamplerIo *io = &s->io;

    if (!s->started) {
        ssw_start(&s->p, io->xi, io->q, io->qd, io->terms);
        s->started = 1;
    }
    ssw_step_switches(&s->p, io->xi, io->q, io->qd, io->terms);
    if (s->deployment != NULL) {
        ssw_deploy(&s->p, s->deployment, s->deployed, io->period, t, io->xi, io->q, io->qd,
                   io->terms, io->dxi);
    } else {
        ssw_evaluate(&s->p, io->xi, io->q, io->qd, io->terms, io->dxi);
    }
}

NPID_EXPORT int ssw_sample(SswSampler *s, double t)
{
    const int n = s->p.joints;
    const NpidSamplerLaw law = {n, SSW_STATE(n), -1, &s->reference, ssw_command, NULL};

    return npid_sampler_run(&s->io, &law, s, t);
}

/* The array lengths, so the Python side allocates what C reads and writes. */
NPID_EXPORT int ssw_state_size(int joints)
{
    return SSW_STATE(joints);
}

NPID_EXPORT int ssw_terms_size(int joints)
{
    return SSW_TERMS(joints);
}
