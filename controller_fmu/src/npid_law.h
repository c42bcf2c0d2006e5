/*
 * npid_law.h - the struct of npid_law.c's continuous-mode right-hand side,
 * mirrored by NpidLaw in fmu_ctrl/sim/continuous_compiled.py (its layout is
 * checked against this header before the library is used:
 * fmu_ctrl/compiled/layout.py).
 */
#ifndef NPID_LAW_H
#define NPID_LAW_H

#include "nussbaum_pid.h"

typedef struct {
    NpidParameters p;
    const double *q, *qd;     /* measured positions and velocities, n each */
    const double *measured;   /* every measured output, checked for finiteness */
    int n_measured;
    double *u_out;            /* the command, n */
    double *terms;            /* NPID_TERMS(n) */
    double *scratch;          /* NPID_SCRATCH(n, n_p) */
} NpidLaw;

#endif /* NPID_LAW_H */
