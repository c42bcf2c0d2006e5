/*
 * two_link_arm.h - TwoLinkArm: planar two-link manipulator in the vertical plane
 * (docs/theory.md section 3.3).  The variables are read through ModelData, generated in
 * model_description.h by fmu_ctrl/build.py (also the single source of the
 * GUID and the variable list); arrays are 0-based, so p->m[1] is m2.
 */
#ifndef MODEL_H
#define MODEL_H

#include "model_api.h"
#include "model_description.h"

#if N_LINKS != 2
#error "two_link_arm.c holds the closed-form two-link equations: build it with N_LINKS = 2"
#endif

#endif /* MODEL_H */
