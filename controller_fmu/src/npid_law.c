/*
 * npid_law.c - the Nussbaum PID's part of the continuous-mode right-hand side
 * for the Python master (fmu_ctrl/continuous_compiled.py): reference, command
 * and d(xi)/dt at one (t, xi) in one foreign call, reading q and q_dot where
 * the plant's outputs already are and writing u where its inputs go.
 * The equations are npid_reference and npid_evaluate (nussbaum_pid.c).
 */
#include <math.h>

#include "npid_law.h"

#if defined(_WIN32)
#define NPID_EXPORT __declspec(dllexport)
#else
#define NPID_EXPORT __attribute__((visibility("default")))
#endif


/*
 * Write u to s->u_out, d(xi)/dt to dxi and every recorded term to s->terms.
 * Returns 1 if a measured output is not finite (the terms are computed all
 * the same: the caller decides whether that is the FMU's fault), else 0.
 */
NPID_EXPORT int npid_law(const NpidLaw *s, double t, const double *xi, double *dxi)
{
    const int n = s->p.joints;
    int i, code = 0;

    for (i = 0; i < s->n_measured; i++) {
        if (!isfinite(s->measured[i])) {
            code = 1;
        }
    }
    npid_reference(&s->p, t, s->terms + NPID_T_Q_REF(n), s->terms + NPID_T_QD_REF(n));
    npid_evaluate(&s->p, xi, s->q, s->qd, s->terms, dxi, s->scratch);
    for (i = 0; i < n; i++) {
        s->u_out[i] = s->terms[NPID_T_U(n) + i];
    }
    return code;
}

/* dN/dzeta of the chosen function (fmu_ctrl/controller_jacobian.py's SLOPES). */
static double nussbaum_slope(int which, double zeta)
{
    double z2 = zeta * zeta, s;

    switch (which) {
    case NPID_ZETA2_COS:
        return 2.0 * zeta * cos(zeta) - z2 * sin(zeta);
    case NPID_EXP_COS:
        return exp(0.5 * z2) * ((z2 + 4.0) * zeta * sin(zeta) + (z2 + 2.0) * cos(zeta));
    case NPID_ZETA_COS_SQRT:
        s = sqrt(fabs(zeta));
        return cos(s) - 0.5 * s * sin(s);
    default:
        return NAN;
    }
}

/*
 * The partial derivatives of [u, d(xi)/dt] with respect to [q, qd, xi] at
 * (t, xi) and the measured q, qd: the closed form of
 * fmu_ctrl/controller_jacobian.py, row-major into jac, (n + size) rows of
 * 2 n + size columns (size = n + n_p + 1).  Overwrites s->terms and s->scratch.
 */
NPID_EXPORT void npid_law_jacobian(const NpidLaw *s, double t, const double *xi, double *jac)
{
    const NpidParameters *p = &s->p;
    const int n = p->joints, m = p->nodes, size = n + m + 1, cols = 2 * n + size;
    const double *terms = s->terms, *phi = s->scratch + NPID_SCRATCH_PHI(n), *psi_hat = xi + n;
    const double *e = terms + NPID_T_E(n), *e_dot = terms + NPID_T_E_DOT(n);
    const double *psi = terms + NPID_T_PSI(n);
    const double gamma_sq = p->gamma * p->gamma, scale = -1.0 / (p->width * p->width);
    /* dPsi/d[q, qd, I] = coefficient * identity; d phi_j / d[q, qd, I]_i is
       scale phi_j (a_i - c_j b) with a_i and b per block (docs/theory.md). */
    const double coefficient[3] = {-2.0 * p->gamma, -1.0, gamma_sq};
    const double b[3] = {-2.0 * p->gamma, -2.0, gamma_sq};
    double *zeta_row = jac + (2 * n + m) * cols, *dgain = zeta_row;
    double gain, n_zeta, slope, drive, psi_sq = 0.0, rate = -p->adaptation_gain;
    int i, j, k, block, slope_on;

    npid_reference(p, t, s->terms + NPID_T_Q_REF(n), s->terms + NPID_T_QD_REF(n));
    npid_evaluate(p, xi, s->q, s->qd, s->terms, jac, s->scratch); /* d(xi)/dt unused */
    for (k = 0; k < (n + size) * cols; k++) {
        jac[k] = 0.0;
    }
    gain = p->k_delta + terms[NPID_T_KAPPA(n)];
    n_zeta = terms[NPID_T_N(n)];
    slope = nussbaum_slope(p->nussbaum, xi[n + m]);
    for (i = 0; i < n; i++) {
        psi_sq += psi[i] * psi[i];
    }
    /* d gain / d[q, qd, I, psi_hat, zeta], kept in the zeta row until that row is made. */
    for (block = 0; block < 3; block++) {
        for (i = 0; i < n; i++) {
            double a = block == 0 ? s->q[i] - e[i] - 2.0 * p->gamma * psi[i]
                     : block == 1 ? -e_dot[i] - psi[i] : gamma_sq * psi[i];
            double sum = 0.0;
            for (j = 0; j < m; j++) {
                sum += psi_hat[j] * (scale * phi[j] * (a - p->centres[j] * b[block]));
            }
            dgain[block * n + i] = -p->alpha * sum;
        }
    }
    for (j = 0; j < m; j++) {
        dgain[3 * n + j] = -p->alpha * phi[j];
    }
    for (i = 0; i < n; i++) { /* u = -gain N(zeta) Psi */
        double *row = jac + i * cols;
        for (k = 0; k < cols - 1; k++) {
            row[k] = -n_zeta * psi[i] * dgain[k];
        }
        for (block = 0; block < 3; block++) {
            row[block * n + i] -= n_zeta * gain * coefficient[block];
        }
        row[cols - 1] = -gain * slope * psi[i];
        jac[(n + i) * cols + i] = -1.0; /* dI/dt = e = q_d - q */
    }
    for (j = 0; j < m; j++) { /* d psi_hat / dt = -Gamma (alpha S phi + sigma psi_hat) */
        double *row = jac + (2 * n + j) * cols;
        for (block = 0; block < 3; block++) {
            for (i = 0; i < n; i++) {
                double a = block == 0 ? s->q[i] - e[i] - 2.0 * p->gamma * psi[i]
                         : block == 1 ? -e_dot[i] - psi[i] : gamma_sq * psi[i];
                double dphi = scale * phi[j] * (a - p->centres[j] * b[block]);
                double ds = 2.0 * psi[i] * coefficient[block];
                row[block * n + i] = rate * p->alpha * (phi[j] * ds + psi_sq * dphi);
            }
        }
        row[3 * n + j] = rate * p->sigma;
    }
    /* d zeta / dt = gain D, D = npid_zeta_drive(S): D d gain + gain dD, over the d gain kept
       in this row.  dD = dS, or 0 in the dead zone and at its kink (S = delta^2). */
    drive = npid_zeta_drive(p, psi_sq);
    slope_on = p->zeta_dead_zone * p->zeta_dead_zone == 0.0 || drive > 0.0;
    for (k = 0; k < cols; k++) {
        double ds = k < 3 * n && slope_on ? 2.0 * psi[k % n] * coefficient[k / n] : 0.0;
        zeta_row[k] = drive * dgain[k] + gain * ds;
    }
}
