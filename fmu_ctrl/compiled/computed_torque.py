"""The computed-torque baseline compiled from ``controller_fmu/src``, called through ctypes.

``ct_sampler.c`` is :class:`fmu_ctrl.controllers.baselines.ComputedTorque` on its
nominal :class:`~fmu_ctrl.controllers.baselines.PlanarArm`, with C(q, qd) qd from
the closed-form dM/dq, in the same order of operations; it does one sample of
the sampled loop in one foreign call through the samplers' shared core, so a
sweep comparing the Nussbaum PID with this baseline runs both on the compiled
path.  kappa^-1 is numpy's (the one the Python controller holds), handed over.
"""

from __future__ import annotations

from ctypes import c_int

import numpy as np

from fmu_ctrl.compiled.controller import CompiledController, doubles, load_library
from fmu_ctrl.compiled.mirrors import CtSampler
from fmu_ctrl.compiled.switching import reference_parameters
from fmu_ctrl.controllers.baselines import ComputedTorque
from fmu_ctrl.controllers.reference import Reference


def scratch_length(joints: int) -> int:
    """Return ``CT_SCRATCH(joints)``, the doubles one sample of ``ct_sample`` works in."""
    size = load_library().ct_scratch_size
    size.argtypes, size.restype = [c_int], c_int
    return size(joints)


class CompiledComputedTorque(CompiledController):
    """A sampled computed-torque controller in C: the interface of :class:`CompiledController`.

    Takes the arguments of :class:`CompiledController` with a :class:`ComputedTorque`;
    a baseline has no deployment layer (`deployment` must be None).
    """

    sample_function, sampler_type, deploys = "ct_sample", CtSampler, False

    def law_fields(self, controller: ComputedTorque, reference: Reference) -> tuple:
        """Return the nominal arm, kappa^-1, the gains and the reference (``CtSampler``)."""
        arm, n = controller.arm, controller.joints
        reference_c, self._arrays = reference_parameters(reference)
        arrays = {name: doubles([float(v) for v in getattr(arm, name)])
                  for name in ("masses", "lengths", "centres", "inertias", "friction")}  # fmt: skip
        arrays["kappa_inverse"] = doubles(np.ravel(controller.kappa_inverse).tolist())
        arrays["omega_sq"] = doubles(controller.omega_sq.tolist())
        arrays["offset"] = doubles(controller.offset.tolist())
        arrays["scratch"] = doubles(scratch_length(n))
        self._arrays |= arrays
        a = arrays
        return (n, a["masses"], a["lengths"], a["centres"], a["inertias"], a["friction"],
                float(arm.gravity), a["kappa_inverse"], controller.kp, controller.kd,
                a["omega_sq"], a["offset"], reference_c, a["scratch"])  # fmt: skip
