/*
 * model.h - TwoLinkArm: planar two-link manipulator in the vertical plane
 * (DESIGN.md section 3).  Value references, in modelDescription.xml order.
 */
#ifndef MODEL_H
#define MODEL_H

#include "model_api.h"

#define MODEL_IDENTIFIER "TwoLinkArm"

/* Single source of truth for the GUID: the build checks that
 * modelDescription.xml carries exactly this string. */
#define MODEL_GUID "{f9e71f36-4ac6-4073-813e-a0090be0a26e}"

typedef enum {
    VR_U1, VR_U2,                     /* input: controller command */
    VR_Q1, VR_Q2, VR_QD1, VR_QD2,     /* continuous states (also outputs) */
    VR_DER_Q1, VR_DER_Q2, VR_DER_QD1, VR_DER_QD2,
    VR_TAU1, VR_TAU2,                 /* output: applied torque kappa*u */
    VR_ENERGY,                        /* output: kinetic + potential energy */
    VR_M1, VR_M2, VR_L1, VR_L2, VR_LC1, VR_LC2, VR_I1, VR_I2, VR_G,
    VR_K11, VR_K12, VR_K21, VR_K22,   /* control direction kappa (row, col) */
    VR_B1, VR_B2,                     /* viscous joint friction */
    VR_Q0_1, VR_Q0_2, VR_QD0_1, VR_QD0_2,
    N_REALS
} ValueReference;

#define N_STATES 4

#endif /* MODEL_H */
