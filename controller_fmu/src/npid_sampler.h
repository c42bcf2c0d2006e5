/*
 * npid_sampler.h - the controllers as sampled-data controllers for the Python
 * master's compiled path (fmu_ctrl/compiled/, through ctypes): one call per
 * sample reads the measurements where they lie, writes the command where the
 * plant's input buffer lies, and advances the state by forward Euler, as
 * fmu_ctrl/sim/sampled.py's SampledRun does in Python.
 *
 * Every sampler (npid_sample here, ssw_sample, kps_sample, ct_sample) is one
 * struct that starts with the shared NpidSamplerIo and one call of the shared
 * core npid_sampler_run, which does what SampledRun does around the law:
 * refuse a non-finite measurement, the reference, the law's command (a
 * callback), apply it (or the held one), check the command and zeta limits,
 * then step the state.  The Python mirrors reach the shared fields through
 * `io` (fmu_ctrl/compiled/mirrors.py, checked against this header).
 */
#ifndef NPID_SAMPLER_H
#define NPID_SAMPLER_H

#include "npid_deployment.h"
#include "nussbaum_pid.h"

#if defined(_WIN32)
#define NPID_EXPORT __declspec(dllexport)
#else
#define NPID_EXPORT __attribute__((visibility("default")))
#endif

/* Return codes of the samplers. */
enum {
    NPID_OK = 0,
    NPID_NONFINITE_MEASUREMENT = 1, /* a measurement not finite: the plant's fault */
    NPID_U_EXCEEDED = 2,            /* |u| > max_abs_u or u not finite */
    NPID_ZETA_EXCEEDED = 3          /* |zeta| > max_zeta (zeta before the step) */
};

/* What every sampler shares: its buffers, the scenario's limits and the delay. */
typedef struct {
    double period;     /* h, s */
    double max_abs_u;  /* divergence limits of the scenario */
    double max_zeta;   /* (unused when the law has no zeta: NpidSamplerLaw.zeta < 0) */
    int delay;         /* 1: the command computed at sample k is applied at k + 1 */
    int advance;       /* 0: compute only (the last sample of a run) */
    const double *q;   /* measured positions, n */
    const double *qd;  /* measured velocities, n */
    double *u_out;     /* command applied to the plant, n */
    double *u_held;    /* delay: the command computed at the previous sample, n */
    double *xi;        /* the controller's state */
    double *dxi;       /* its derivative at the last sample */
    double *terms;     /* the terms of the last sample (NPID_T_* layout, then the law's own) */
    const double *measured; /* every measured output (torques too), checked finite */
    int n_measured;
} NpidSamplerIo;

/* The law's part of a sample: from the reference already in terms, every other term
 * (u at NPID_T_U) and dxi; and the step of its state (NULL: forward Euler over state). */
typedef void (*NpidSamplerCommand)(void *sampler, double t);
typedef void (*NpidSamplerAdvance)(void *sampler);

typedef struct {
    int joints;                        /* n */
    int state;                         /* length of xi */
    int zeta;                          /* index of zeta in xi, checked against max_zeta; -1: none */
    const NpidParameters *reference;   /* npid_reference reads joints and the reference arrays */
    NpidSamplerCommand command;
    NpidSamplerAdvance advance;
} NpidSamplerLaw;

/* One sample at time t of `sampler` (whose first member is `io`) with `law`. */
int npid_sampler_run(NpidSamplerIo *io, const NpidSamplerLaw *law, void *sampler, double t);

/* The Nussbaum PID's sampler. */
typedef struct {
    NpidSamplerIo io;  /* xi: n + n_p + 1 */
    NpidParameters p;
    double *scratch;   /* 4 n + n_p */
    const NpidDeployment *deployment; /* NULL: the paper's law alone */
    NpidDeploymentState *deployed;    /* the layer's state (with deployment) */
} NpidSampler;

/* One sample at time t: reference, command, limit checks, Euler step. */
int npid_sample(NpidSampler *s, double t);

/* Whether the n values v[0..n-1] are all finite. */
int npid_finite_all(const double *v, int n);

#endif /* NPID_SAMPLER_H */
