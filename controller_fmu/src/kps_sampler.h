/*
 * kps_sampler.h - the known-sign PID baseline (fmu_ctrl/controllers/baselines.py,
 * KnownSignPID) as a sampled-data controller for the Python master's compiled
 * path (fmu_ctrl/compiled/known_sign.py, through ctypes): u_i = d_i K Psi_i with
 * Psi = 2 gamma e + gamma^2 I + e_dot and the per-joint signs d_i known.  One
 * call per sample, in the order of fmu_ctrl/sim/sampled.py's SampledRun; the
 * terms array has the Nussbaum PID's layout (NPID_T_*), so the rows are placed
 * alike.  The shared core (npid_sampler_run, npid_sampler.h) does the rest of
 * the sample; the Python mirror is checked against this header
 * (fmu_ctrl/compiled/mirrors.py).
 */
#ifndef KPS_SAMPLER_H
#define KPS_SAMPLER_H

#include "npid_sampler.h"

typedef struct {
    NpidSamplerIo io;         /* xi: the integral of e (n), then zeta (always 0) */
    double gamma;             /* linking parameter: k_p = 2 gamma K, k_i = gamma^2 K, k_d = K */
    double gain;              /* K */
    const double *directions; /* d_i, +1 or -1, n */
    NpidParameters reference; /* only joints and the reference arrays are read (npid_reference) */
} KpsSampler;

/* One sample at time t (npid_sampler_run with this law). */
int kps_sample(KpsSampler *s, double t);

#endif /* KPS_SAMPLER_H */
