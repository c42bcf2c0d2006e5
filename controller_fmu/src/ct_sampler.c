/*
 * ct_sampler.c - one sample of the computed-torque baseline (see ct_sampler.h).
 * Every sum runs in the order of PlanarArm and ComputedTorque._evaluate
 * (numpy's m_i * J^T @ J is (m_i J^T) J; Python's sum() starts from 0).
 */
#include <math.h>
#include <stddef.h>

#include "ct_sampler.h"

/* The pieces of the scratch. */
typedef struct {
    double *theta, *jac, *m, *dm, *bias, *v, *w, *tau;
} CtScratch;

static CtScratch ct_scratch(const CtSampler *s)
{
    const int n = s->joints;
    CtScratch c;

    c.theta = s->scratch;
    c.jac = c.theta + n;          /* link i: [2][n] at jac + 2 n i */
    c.m = c.jac + 2 * n * n;
    c.dm = c.m + n * n;           /* dM/dq_k at dm + n n k */
    c.bias = c.dm + n * n * n;
    c.v = c.bias + n;
    c.w = c.v + n;
    c.tau = c.w + n;
    return c;
}

/* Jv of each centre of mass (PlanarArm.jacobians), and theta. */
static void ct_jacobians(const CtSampler *s, const double *q, const CtScratch *c)
{
    const int n = s->joints;
    int i, j, k;

    for (i = 0; i < n; i++) {
        c->theta[i] = i == 0 ? q[0] : c->theta[i - 1] + q[i];
    }
    for (i = 0; i < n; i++) {
        double *jac = c->jac + 2 * n * i;
        for (k = 0; k < n; k++) {
            double x = 0.0, y = 0.0;
            for (j = k; j <= i; j++) {
                double reach = j < i ? s->lengths[j] : s->centres[i];
                x += reach * sin(c->theta[j]);
                y += reach * cos(c->theta[j]);
            }
            jac[k] = k <= i ? -x : 0.0;
            jac[n + k] = k <= i ? y : 0.0;
        }
    }
}

/* M(q) (PlanarArm.mass_matrix) and G(q) (gravity_torque, into bias). */
static void ct_mass_and_gravity(const CtSampler *s, const CtScratch *c)
{
    const int n = s->joints;
    int i, a, b;

    for (a = 0; a < n * n; a++) {
        c->m[a] = 0.0;
    }
    for (a = 0; a < n; a++) {
        c->bias[a] = 0.0;
    }
    for (i = 0; i < n; i++) {
        const double *jac = c->jac + 2 * n * i, mass = s->masses[i];
        double centre_inertia = s->inertias[i] - mass * (s->centres[i] * s->centres[i]);
        for (a = 0; a < n; a++) {
            for (b = 0; b < n; b++) {
                double rotation = (a <= i && b <= i) ? 1.0 : 0.0;
                double jtj = (mass * jac[a]) * jac[b] + (mass * jac[n + a]) * jac[n + b];
                c->m[n * a + b] += jtj + centre_inertia * rotation;
            }
            c->bias[a] += mass * jac[n + a];
        }
    }
    for (a = 0; a < n; a++) {
        c->bias[a] = s->gravity * c->bias[a];
    }
}

/* dM/dq_k in closed form (PlanarArm.mass_matrix_derivatives): column c of dJv_i/dq_k is
 * column max(c, k) of Jv_i turned by 90 degrees. */
static void ct_mass_derivatives(const CtSampler *s, const CtScratch *c)
{
    const int n = s->joints;
    int i, k, a, b;

    for (a = 0; a < n * n * n; a++) {
        c->dm[a] = 0.0;
    }
    for (i = 0; i < n; i++) {
        const double *jac = c->jac + 2 * n * i, mass = s->masses[i];
        for (k = 0; k <= i; k++) {
            double *dm = c->dm + n * n * k;
            for (a = 0; a < n; a++) {
                for (b = 0; b < n; b++) {
                    int la = a > k ? a : k, lb = b > k ? b : k;
                    double x_ab = mass * (-jac[n + la] * jac[b] + jac[la] * jac[n + b]);
                    double x_ba = mass * (-jac[n + lb] * jac[a] + jac[lb] * jac[n + a]);
                    dm[n * a + b] += x_ab + x_ba;
                }
            }
        }
    }
}

/* bias += C(q, qd) qd = dM/dt qd - 1/2 [qd^T dM/dq_k qd]_k (PlanarArm.coriolis_torque). */
static void ct_add_coriolis(const CtSampler *s, const double *qd, const CtScratch *c)
{
    const int n = s->joints;
    int k, a, b;

    for (a = 0; a < n; a++) {
        double m_dot_qd = 0.0, quadratic = 0.0;
        for (b = 0; b < n; b++) {
            double m_dot = 0.0, row = 0.0;
            for (k = 0; k < n; k++) {
                m_dot += c->dm[n * n * k + n * a + b] * qd[k];
            }
            m_dot_qd += m_dot * qd[b];
            for (k = 0; k < n; k++) {
                row += qd[k] * c->dm[n * n * a + n * k + b];
            }
            quadratic += row * qd[b];
        }
        c->w[a] = m_dot_qd - 0.5 * quadratic;
    }
    for (a = 0; a < n; a++) {
        c->bias[a] = c->w[a] + c->bias[a];
    }
}

/* out = A x for the n x n matrix A, row by row. */
static void ct_product(int n, const double *matrix, const double *x, double *out)
{
    int a, b;

    for (a = 0; a < n; a++) {
        double sum = 0.0;
        for (b = 0; b < n; b++) {
            sum += matrix[n * a + b] * x[b];
        }
        out[a] = sum;
    }
}

/* u = kappa^-1 tau and its parts kappa^-1 M (k_p e), kappa^-1 M (k_d e_dot) into `out`. */
static void ct_through_kappa(const CtSampler *s, const CtScratch *c, const double *x, double *out)
{
    ct_product(s->joints, c->m, x, c->tau);
    ct_product(s->joints, s->kappa_inverse, c->tau, out);
}

static void ct_command(void *sampler, double t)
{
    const CtSampler *s = sampler;
    const NpidSamplerIo *io = &s->io;
    const int n = s->joints;
    const CtScratch c = ct_scratch(s);
    double *terms = io->terms;
    const double *q_ref = terms + NPID_T_Q_REF(n), *qd_ref = terms + NPID_T_QD_REF(n);
    double *e = terms + NPID_T_E(n), *e_dot = terms + NPID_T_E_DOT(n);
    int i;

    (void)t;
    ct_jacobians(s, io->q, &c);
    ct_mass_and_gravity(s, &c);
    ct_mass_derivatives(s, &c);
    ct_add_coriolis(s, io->qd, &c);
    for (i = 0; i < n; i++) {
        double qdd_ref = -s->omega_sq[i] * (q_ref[i] - s->offset[i]);
        e[i] = q_ref[i] - io->q[i];
        e_dot[i] = qd_ref[i] - io->qd[i];
        c.bias[i] = c.bias[i] + s->friction[i] * io->qd[i];
        c.v[i] = qdd_ref + s->kd * e_dot[i] + s->kp * e[i];
        terms[NPID_T_PSI(n) + i] = s->kp * e[i] + s->kd * e_dot[i];
        terms[NPID_T_U_I(n) + i] = 0.0;
    }
    ct_product(n, c.m, c.v, c.w);
    for (i = 0; i < n; i++) {
        c.w[i] = c.w[i] + c.bias[i];
    }
    ct_product(n, s->kappa_inverse, c.w, terms + NPID_T_U(n));
    for (i = 0; i < n; i++) {
        c.v[i] = s->kp * e[i];
        c.w[i] = s->kd * e_dot[i];
    }
    ct_through_kappa(s, &c, c.v, terms + NPID_T_U_P(n));
    ct_through_kappa(s, &c, c.w, terms + NPID_T_U_D(n));
    terms[NPID_T_ZETA(n)] = 0.0;
    terms[NPID_T_N(n)] = 0.0;
    terms[NPID_T_KAPPA(n)] = 0.0;
    terms[NPID_T_K_EFF(n)] = s->kd;
    terms[NPID_T_PSI_HAT_NORM(n)] = 0.0;
    io->dxi[0] = 0.0;
}

NPID_EXPORT int ct_sample(CtSampler *s, double t)
{
    const NpidSamplerLaw law = {s->joints, 1, 0, &s->reference, ct_command, NULL};

    return npid_sampler_run(&s->io, &law, s, t);
}

NPID_EXPORT int ct_scratch_size(int joints)
{
    return CT_SCRATCH(joints);
}
