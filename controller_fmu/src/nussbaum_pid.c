/*
 * nussbaum_pid.c - equations of the Nussbaum PID, its RBF network, its
 * Nussbaum functions and its reference generator (see nussbaum_pid.h).
 * Sums run left to right and products group as in the Python reference,
 * so both implementations round alike.
 */
#include <math.h>
#include <stddef.h>

#include "nussbaum_pid.h"

int npid_state_size(const NpidParameters *p)
{
    return p->joints + p->nodes + 1;
}

double npid_zeta_drive(const NpidParameters *p, double psi_sq)
{
    double dead_sq = p->zeta_dead_zone * p->zeta_dead_zone, excess;

    if (dead_sq == 0.0) {
        return psi_sq;
    }
    excess = psi_sq - dead_sq;
    return excess < 0.0 ? 0.0 : excess; /* a NaN stays NaN, as in Python's max(excess, 0.0) */
}

double npid_nussbaum(int which, double zeta)
{
    switch (which) {
    case NPID_ZETA2_COS:
        return zeta * zeta * cos(zeta);
    case NPID_EXP_COS:
        return exp(0.5 * zeta * zeta) * (zeta * zeta + 2.0) * sin(zeta);
    case NPID_ZETA_COS_SQRT:
        return zeta * cos(sqrt(fabs(zeta)));
    default:
        return NAN;
    }
}

void npid_reference(const NpidParameters *p, double t, double *q_ref, double *qd_ref)
{
    int i;

    if (p->table != NULL) {
        npid_table_reference(p->table, p->joints, t, q_ref, qd_ref);
        return;
    }
    for (i = 0; i < p->joints; i++) {
        double arg = p->omega[i] * t + p->phase[i];
        q_ref[i] = p->offset[i] + p->amplitude[i] * cos(arg);
        qd_ref[i] = (-p->amplitude[i] * p->omega[i]) * sin(arg);
    }
}

/* phi_j(x) = exp(-0.5 ||x - c_j 1||^2 / w^2), expanded as in rbf.py. */
static void rbf_activations(const NpidParameters *p, const double *x, int m, double *phi)
{
    double sum_sq = 0.0, total = 0.0, scale = -0.5 / (p->width * p->width);
    int i, j;

    for (i = 0; i < m; i++) {
        sum_sq += x[i] * x[i];
    }
    for (i = 0; i < m; i++) {
        total += x[i];
    }
    for (j = 0; j < p->nodes; j++) {
        double c = p->centres[j];
        phi[j] = exp(scale * (sum_sq - (2.0 * c) * total + (double)m * (c * c)));
    }
}

void npid_evaluate(const NpidParameters *p, const double *xi, const double *q, const double *qd,
                   double *terms, double *dxi, double *scratch)
{
    const int n = p->joints, np = p->nodes;
    const double *q_ref = terms + NPID_T_Q_REF(n), *qd_ref = terms + NPID_T_QD_REF(n);
    const double *psi_hat = xi + n;
    double *e = terms + NPID_T_E(n), *e_dot = terms + NPID_T_E_DOT(n), *psi = terms + NPID_T_PSI(n);
    double *x = scratch, *phi = scratch + NPID_SCRATCH_PHI(n);
    double two_gamma = 2.0 * p->gamma, gamma_sq = p->gamma * p->gamma;
    double weighted = 0.0, psi_sq = 0.0, norm_sq = 0.0;
    double kappa_delta, gain, n_zeta, factor, drive, rate;
    int i, j;

    for (i = 0; i < n; i++) {
        e[i] = q_ref[i] - q[i];
        e_dot[i] = qd_ref[i] - qd[i];
        psi[i] = two_gamma * e[i] + gamma_sq * xi[i] + e_dot[i];
        x[i] = e[i];
        x[n + i] = e_dot[i];
        x[2 * n + i] = q[i];
        x[3 * n + i] = psi[i];
    }
    rbf_activations(p, x, NPID_SCRATCH_PHI(n), phi);
    for (j = 0; j < np; j++) {
        weighted += psi_hat[j] * phi[j];
    }
    kappa_delta = -(p->alpha * weighted);
    gain = p->k_delta + kappa_delta;
    for (i = 0; i < n; i++) {
        psi_sq += psi[i] * psi[i];
    }
    n_zeta = npid_nussbaum(p->nussbaum, xi[n + np]);
    factor = -gain * n_zeta;
    drive = p->alpha * psi_sq;
    rate = -p->adaptation_gain;
    for (i = 0; i < n; i++) {
        terms[NPID_T_U(n) + i] = factor * psi[i];
        terms[NPID_T_U_P(n) + i] = factor * 2.0 * p->gamma * e[i];
        terms[NPID_T_U_I(n) + i] = factor * p->gamma * p->gamma * xi[i];
        terms[NPID_T_U_D(n) + i] = factor * e_dot[i];
        dxi[i] = e[i];
    }
    for (j = 0; j < np; j++) {
        dxi[n + j] = rate * (drive * phi[j] + p->sigma * psi_hat[j]);
        norm_sq += psi_hat[j] * psi_hat[j];
    }
    dxi[n + np] = gain * npid_zeta_drive(p, psi_sq);
    terms[NPID_T_ZETA(n)] = xi[n + np];
    terms[NPID_T_N(n)] = n_zeta;
    terms[NPID_T_KAPPA(n)] = kappa_delta;
    terms[NPID_T_K_EFF(n)] = gain * fabs(n_zeta);
    terms[NPID_T_PSI_HAT_NORM(n)] = sqrt(norm_sq);
}

void npid_advance(int size, double h, double *xi, const double *dxi)
{
    int i;

    for (i = 0; i < size; i++) {
        xi[i] = xi[i] + h * dxi[i];
    }
}
