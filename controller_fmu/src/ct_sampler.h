/*
 * ct_sampler.h - the computed-torque baseline (fmu_ctrl/controllers/baselines.py,
 * ComputedTorque on PlanarArm) as a sampled-data controller for the Python
 * master's compiled path (fmu_ctrl/compiled/computed_torque.py, through
 * ctypes):
 *
 *   u = kappa^-1 (M(q) (qdd_d + k_d e_dot + k_p e) + C(q, qd) qd + G(q) + b qd),
 *   qdd_d = -omega^2 (q_d - offset),
 *
 * on the nominal planar n-link arm, C(q, qd) qd from the closed-form dM/dq, in
 * the order of operations of the Python model so both agree to rounding.  The
 * terms array has the Nussbaum PID's layout (NPID_T_*); the rest of the sample
 * is the shared core's (npid_sampler_run).  kappa^-1 is numpy's, handed over.
 */
#ifndef CT_SAMPLER_H
#define CT_SAMPLER_H

#include "npid_sampler.h"

/* Scratch of one sample: theta (n), the centre-of-mass Jacobians (2 n per link), M (n x n),
 * dM/dq_k (n of n x n), then four vectors of n. */
#define CT_SCRATCH(n) ((n) + 2 * (n) * (n) + (n) * (n) + (n) * (n) * (n) + 4 * (n))

typedef struct {
    NpidSamplerIo io;          /* xi: zeta only (always 0) */
    int joints;                /* n */
    const double *masses;      /* m_i, n */
    const double *lengths;     /* l_i, n */
    const double *centres;     /* lc_i, n */
    const double *inertias;    /* I_i about the joint axis, n */
    const double *friction;    /* b_i, n */
    double gravity;            /* g */
    const double *kappa_inverse; /* n x n, row by row */
    double kp, kd;             /* the error dynamics e_ddot + kd e_dot + kp e = 0 */
    const double *omega_sq;    /* omega^2 of the sinusoid reference, n */
    const double *offset;      /* its offsets, n */
    NpidParameters reference;  /* only joints and the reference arrays are read (npid_reference) */
    double *scratch;           /* CT_SCRATCH(n) */
} CtSampler;

/* One sample at time t (npid_sampler_run with this law). */
int ct_sample(CtSampler *s, double t);

/* CT_SCRATCH(joints), for the caller that allocates the scratch. */
int ct_scratch_size(int joints);

#endif /* CT_SAMPLER_H */
