/*
 * ssw_sampler.h - the sign-switching PID as a sampled-data controller, for
 * the Python master's compiled path (fmu_ctrl/compiled/switching.py, through
 * ctypes): one call per sample, in the order of fmu_ctrl/sim/sampled.py's
 * SampledRun, through the shared core (npid_sampler_run, npid_sampler.h).  The
 * Python mirror's offsets are checked against this header whenever the
 * library is built (fmu_ctrl/compiled/layout.py).
 */
#ifndef SSW_SAMPLER_H
#define SSW_SAMPLER_H

#include "npid_deployment.h"
#include "npid_sampler.h"
#include "sign_switching.h"

typedef struct {
    NpidSamplerIo io;  /* xi: SSW_STATE(n), terms: SSW_TERMS(n); no zeta limit */
    SswParameters p;
    NpidParameters reference; /* only joints and the reference arrays are read (npid_reference) */
    int started;       /* 0 until the first sample has set Vbar(0) */
    const NpidDeployment *deployment; /* NULL: the law alone */
    NpidDeploymentState *deployed;    /* the layer's state (with deployment) */
} SswSampler;

/*
 * One sample at time t: refuse a non-finite measurement (NPID_NONFINITE_MEASUREMENT),
 * reference, Vbar(0) at the first sample, the switches due now, the command
 * (the law's or the layer's), apply it (or the held one), check |u|
 * (NPID_U_EXCEEDED), then step xi by forward Euler.
 */
int ssw_sample(SswSampler *s, double t);

/* SSW_STATE(joints) and SSW_TERMS(joints), for the caller that allocates the arrays. */
int ssw_state_size(int joints);
int ssw_terms_size(int joints);

#endif /* SSW_SAMPLER_H */
