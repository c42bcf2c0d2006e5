/*
 * kps_sampler.h - the known-sign PID baseline (fmu_ctrl/controllers/baselines.py,
 * KnownSignPID) as a sampled-data controller for the Python master's compiled
 * path (fmu_ctrl/compiled/known_sign.py, through ctypes): u_i = d_i K Psi_i with
 * Psi = 2 gamma e + gamma^2 I + e_dot and the per-joint signs d_i known.  One
 * call per sample, in the order of fmu_ctrl/sim/sampled.py's SampledRun; the
 * terms array has the Nussbaum PID's layout (NPID_T_*), so the rows are placed
 * alike.  The fields the loops reach by name (q, qd, u_out, advance, measured,
 * n_measured) are named as in NpidSampler; the Python mirror is checked
 * against this header (fmu_ctrl/compiled/mirrors.py).
 */
#ifndef KPS_SAMPLER_H
#define KPS_SAMPLER_H

#include "nussbaum_pid.h"

typedef struct {
    double gamma;             /* linking parameter: k_p = 2 gamma K, k_i = gamma^2 K, k_d = K */
    double gain;              /* K */
    const double *directions; /* d_i, +1 or -1, n */
    NpidParameters reference; /* only joints and the reference arrays are read (npid_reference) */
    double period;            /* h, s */
    double max_abs_u;         /* divergence limits of the scenario */
    double max_zeta;
    int delay;                /* 1: the command computed at sample k is applied at k + 1 */
    int advance;              /* 0: compute only (the last sample of a run) */
    const double *q;          /* measured positions, n */
    const double *qd;         /* measured velocities, n */
    double *u_out;            /* command applied to the plant, n */
    double *u_held;           /* delay: the command computed at the previous sample, n */
    double *xi;               /* state: the integral of e (n), then zeta (always 0) */
    double *dxi;              /* its derivative at the last sample */
    double *terms;            /* NPID_TERMS(n) values of the last sample */
    const double *measured;   /* every measured output (torques too), checked finite */
    int n_measured;
} KpsSampler;

/* One sample at time t: refuse a non-finite measurement, reference, command, apply it (or the
 * held one), check |u| and |zeta| (NPID_U_EXCEEDED, NPID_ZETA_EXCEEDED), then step xi. */
int kps_sample(KpsSampler *s, double t);

#endif /* KPS_SAMPLER_H */
