/*
 * model.c - equations of the TwoLinkArm (DESIGN.md section 3).
 *
 *   M(q) qdd + C(q, qd) qd + G(q) = tau + tau_f,
 *   tau = kappa u,   tau_f,i = -b_i qd_i.
 *
 * Angles are measured from the horizontal, q2 relative to link 1.  I1 and
 * I2 are moments of inertia about the joint axes.  The output tau is the
 * actuator torque kappa*u only; friction acts on the joints but is not part
 * of tau.  Potential energy is zero at q1 = q2 = 0.
 */
#include <math.h>

#include "model.h"

static const ModelRealVariable reals[N_REALS] = {
    [VR_U1] = {"u[1]", CAUSALITY_INPUT, VARIABILITY_CONTINUOUS},
    [VR_U2] = {"u[2]", CAUSALITY_INPUT, VARIABILITY_CONTINUOUS},
    [VR_Q1] = {"q[1]", CAUSALITY_OUTPUT, VARIABILITY_CONTINUOUS},
    [VR_Q2] = {"q[2]", CAUSALITY_OUTPUT, VARIABILITY_CONTINUOUS},
    [VR_QD1] = {"qd[1]", CAUSALITY_OUTPUT, VARIABILITY_CONTINUOUS},
    [VR_QD2] = {"qd[2]", CAUSALITY_OUTPUT, VARIABILITY_CONTINUOUS},
    [VR_DER_Q1] = {"der(q[1])", CAUSALITY_LOCAL, VARIABILITY_CONTINUOUS},
    [VR_DER_Q2] = {"der(q[2])", CAUSALITY_LOCAL, VARIABILITY_CONTINUOUS},
    [VR_DER_QD1] = {"der(qd[1])", CAUSALITY_LOCAL, VARIABILITY_CONTINUOUS},
    [VR_DER_QD2] = {"der(qd[2])", CAUSALITY_LOCAL, VARIABILITY_CONTINUOUS},
    [VR_TAU1] = {"tau[1]", CAUSALITY_OUTPUT, VARIABILITY_CONTINUOUS},
    [VR_TAU2] = {"tau[2]", CAUSALITY_OUTPUT, VARIABILITY_CONTINUOUS},
    [VR_ENERGY] = {"energy", CAUSALITY_OUTPUT, VARIABILITY_CONTINUOUS},
    [VR_M1] = {"m1", CAUSALITY_PARAMETER, VARIABILITY_FIXED},
    [VR_M2] = {"m2", CAUSALITY_PARAMETER, VARIABILITY_FIXED},
    [VR_L1] = {"l1", CAUSALITY_PARAMETER, VARIABILITY_FIXED},
    [VR_L2] = {"l2", CAUSALITY_PARAMETER, VARIABILITY_FIXED},
    [VR_LC1] = {"lc1", CAUSALITY_PARAMETER, VARIABILITY_FIXED},
    [VR_LC2] = {"lc2", CAUSALITY_PARAMETER, VARIABILITY_FIXED},
    [VR_I1] = {"I1", CAUSALITY_PARAMETER, VARIABILITY_FIXED},
    [VR_I2] = {"I2", CAUSALITY_PARAMETER, VARIABILITY_FIXED},
    [VR_G] = {"g", CAUSALITY_PARAMETER, VARIABILITY_FIXED},
    [VR_K11] = {"kappa[1,1]", CAUSALITY_PARAMETER, VARIABILITY_FIXED},
    [VR_K12] = {"kappa[1,2]", CAUSALITY_PARAMETER, VARIABILITY_FIXED},
    [VR_K21] = {"kappa[2,1]", CAUSALITY_PARAMETER, VARIABILITY_FIXED},
    [VR_K22] = {"kappa[2,2]", CAUSALITY_PARAMETER, VARIABILITY_FIXED},
    [VR_B1] = {"b[1]", CAUSALITY_PARAMETER, VARIABILITY_FIXED},
    [VR_B2] = {"b[2]", CAUSALITY_PARAMETER, VARIABILITY_FIXED},
    [VR_Q0_1] = {"q0[1]", CAUSALITY_PARAMETER, VARIABILITY_FIXED},
    [VR_Q0_2] = {"q0[2]", CAUSALITY_PARAMETER, VARIABILITY_FIXED},
    [VR_QD0_1] = {"qd0[1]", CAUSALITY_PARAMETER, VARIABILITY_FIXED},
    [VR_QD0_2] = {"qd0[2]", CAUSALITY_PARAMETER, VARIABILITY_FIXED},
};

/* Same order as ModelStructure/Derivatives in modelDescription.xml. */
static const unsigned int state_vrs[N_STATES] = {VR_Q1, VR_Q2, VR_QD1, VR_QD2};
static const unsigned int derivative_vrs[N_STATES] = {VR_DER_Q1, VR_DER_Q2, VR_DER_QD1,
                                                      VR_DER_QD2};

const ModelInfo model_info = {
    MODEL_IDENTIFIER, MODEL_GUID, N_REALS, reals, N_STATES, state_vrs, derivative_vrs, 0,
};

void model_set_defaults(double *r)
{
    int i;

    for (i = 0; i < N_REALS; i++) {
        r[i] = 0.0;
    }
    r[VR_M1] = 5.0;
    r[VR_M2] = 2.0;
    r[VR_L1] = 1.0;
    r[VR_L2] = 0.75;
    r[VR_LC1] = 0.5;
    r[VR_LC2] = 0.375;
    r[VR_I1] = 1.66;
    r[VR_I2] = 0.37;
    r[VR_G] = 9.81;
    r[VR_K11] = 1.0;
    r[VR_K22] = 1.0;
    r[VR_Q0_1] = 1.5707963267948966;
    r[VR_Q0_2] = -1.5707963267948966;
}

void model_initialize(double *r)
{
    r[VR_Q1] = r[VR_Q0_1];
    r[VR_Q2] = r[VR_Q0_2];
    r[VR_QD1] = r[VR_QD0_1];
    r[VR_QD2] = r[VR_QD0_2];
}

/* Mass matrix M(q); symmetric, so only the upper triangle is returned. */
static void mass_matrix(const double *r, double *m11, double *m12, double *m22)
{
    const double a = r[VR_M2] * r[VR_L1] * r[VR_LC2] * cos(r[VR_Q2]);

    *m11 = r[VR_I1] + r[VR_I2] + r[VR_M2] * r[VR_L1] * r[VR_L1] + 2.0 * a;
    *m12 = r[VR_I2] + a;
    *m22 = r[VR_I2];
}

/* Coriolis/centrifugal torque C(q, qd) qd. */
static void coriolis(const double *r, double *c1, double *c2)
{
    const double h = -r[VR_M2] * r[VR_L1] * r[VR_LC2] * sin(r[VR_Q2]);
    const double qd1 = r[VR_QD1];
    const double qd2 = r[VR_QD2];

    *c1 = h * qd2 * qd1 + h * (qd1 + qd2) * qd2;
    *c2 = -h * qd1 * qd1;
}

/* Gravity torque G(q). */
static void gravity(const double *r, double *g1, double *g2)
{
    const double g = r[VR_G];
    const double link2 = r[VR_M2] * r[VR_LC2] * g * cos(r[VR_Q1] + r[VR_Q2]);

    *g1 = (r[VR_M1] * r[VR_LC1] + r[VR_M2] * r[VR_L1]) * g * cos(r[VR_Q1]) + link2;
    *g2 = link2;
}

/* Kinetic energy 1/2 qd' M qd plus potential energy of both centres of mass. */
static double energy(const double *r, double m11, double m12, double m22)
{
    const double qd1 = r[VR_QD1];
    const double qd2 = r[VR_QD2];
    const double kinetic = 0.5 * (m11 * qd1 * qd1 + 2.0 * m12 * qd1 * qd2 + m22 * qd2 * qd2);
    const double y1 = r[VR_LC1] * sin(r[VR_Q1]);
    const double y2 = r[VR_L1] * sin(r[VR_Q1]) + r[VR_LC2] * sin(r[VR_Q1] + r[VR_Q2]);

    return kinetic + r[VR_G] * (r[VR_M1] * y1 + r[VR_M2] * y2);
}

const char *model_compute(double *r)
{
    double m11, m12, m22, c1, c2, g1, g2, rhs1, rhs2, det;

    r[VR_TAU1] = r[VR_K11] * r[VR_U1] + r[VR_K12] * r[VR_U2];
    r[VR_TAU2] = r[VR_K21] * r[VR_U1] + r[VR_K22] * r[VR_U2];

    mass_matrix(r, &m11, &m12, &m22);
    coriolis(r, &c1, &c2);
    gravity(r, &g1, &g2);
    r[VR_ENERGY] = energy(r, m11, m12, m22);

    r[VR_DER_Q1] = r[VR_QD1];
    r[VR_DER_Q2] = r[VR_QD2];

    rhs1 = r[VR_TAU1] - r[VR_B1] * r[VR_QD1] - c1 - g1;
    rhs2 = r[VR_TAU2] - r[VR_B2] * r[VR_QD2] - c2 - g2;

    /* Sylvester's criterion; the negated form also catches NaN. */
    det = m11 * m22 - m12 * m12;
    if (!(m11 > 0.0 && det > 0.0)) {
        return "mass matrix M(q) is not positive definite: check m, l, lc and I parameters";
    }
    r[VR_DER_QD1] = (m22 * rhs1 - m12 * rhs2) / det;
    r[VR_DER_QD2] = (m11 * rhs2 - m12 * rhs1) / det;
    return NULL;
}
