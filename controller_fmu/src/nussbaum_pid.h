/*
 * nussbaum_pid.h - the Nussbaum-function PID of the paper (section III), in C.
 *
 * The same equations as fmu_ctrl/controller.py (NussbaumPID._evaluate and
 * terms), fmu_ctrl/rbf.py (activations_floats), fmu_ctrl/nussbaum.py (the
 * scalar twins) and fmu_ctrl/reference.py (evaluate_floats), written in the
 * same order of operations so the two agree to rounding.  No FMI, no I/O,
 * no allocation: callers own every array.  See docs/theory.md for the law.
 *
 * Controller state xi = [integral of e (n), psi_hat (n_p), zeta (1)].
 */
#ifndef NUSSBAUM_PID_H
#define NUSSBAUM_PID_H

#include "npid_table.h"

/* Nussbaum functions, numbered as the controller FMU's "nussbaum" parameter. */
enum { NPID_ZETA2_COS = 1, NPID_EXP_COS = 2, NPID_ZETA_COS_SQRT = 3 };

typedef struct {
    int joints;             /* n */
    int nodes;              /* n_p */
    int nussbaum;           /* one of NPID_* */
    double gamma, k_delta, alpha, adaptation_gain, sigma;
    const double *centres;  /* n_p scalar centres of the RBF nodes */
    double width;           /* common RBF width */
    const double *amplitude, *omega, *phase, *offset; /* reference, n each */
    double zeta_dead_zone;  /* delta >= 0: zeta's drive max(0, |Psi|^2 - delta^2); 0 = none */
    const NpidTable *table; /* a table reference (npid_table.h) instead of the cosines; or NULL */
} NpidParameters;

/* Layout of the terms array written by npid_evaluate (offsets in doubles). */
#define NPID_T_Q_REF(n) 0
#define NPID_T_QD_REF(n) (n)
#define NPID_T_E(n) (2 * (n))
#define NPID_T_E_DOT(n) (3 * (n))
#define NPID_T_PSI(n) (4 * (n))
#define NPID_T_U(n) (5 * (n))
#define NPID_T_U_P(n) (6 * (n))
#define NPID_T_U_I(n) (7 * (n))
#define NPID_T_U_D(n) (8 * (n))
#define NPID_T_ZETA(n) (9 * (n))
#define NPID_T_N(n) (9 * (n) + 1)
#define NPID_T_KAPPA(n) (9 * (n) + 2)
#define NPID_T_K_EFF(n) (9 * (n) + 3)
#define NPID_T_PSI_HAT_NORM(n) (9 * (n) + 4)
#define NPID_TERMS(n) (9 * (n) + 5)

/* The scratch of npid_evaluate: the RBF input x (4 n), then the activations phi (n_p). */
#define NPID_SCRATCH_PHI(n) (4 * (n))
#define NPID_SCRATCH(n, nodes) (NPID_SCRATCH_PHI(n) + (nodes))

/* zeta's drive: |Psi|^2, or max(0, |Psi|^2 - delta^2) with the dead zone delta. */
double npid_zeta_drive(const NpidParameters *p, double psi_sq);

/* Length of xi. */
int npid_state_size(const NpidParameters *p);

/* N(zeta) of the chosen function; NAN for an unknown number. */
double npid_nussbaum(int which, double zeta);

/* q_d(t) and dq_d/dt(t) of the per-joint cosine reference, or of the table's spline. */
void npid_reference(const NpidParameters *p, double t, double *q_ref, double *qd_ref);

/*
 * One evaluation: reads xi, q, qd and the references already in
 * terms[NPID_T_Q_REF], terms[NPID_T_QD_REF]; writes every other term (u
 * included) and d(xi)/dt.  scratch holds NPID_SCRATCH(n, n_p) doubles.
 */
void npid_evaluate(const NpidParameters *p, const double *xi, const double *q, const double *qd,
                   double *terms, double *dxi, double *scratch);

/* Forward Euler: xi <- xi + h dxi, element by element. */
void npid_advance(int size, double h, double *xi, const double *dxi);

#endif /* NUSSBAUM_PID_H */
