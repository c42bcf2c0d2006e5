"""The known-sign PID baseline compiled from ``controller_fmu/src``, called through ctypes.

``kps_sampler.c`` is :class:`fmu_ctrl.controllers.baselines.KnownSignPID` with its
per-joint signs, in the same order of operations, and does one sample of the
sampled loop in one foreign call (reference, command, limit checks, Euler
step), so a sweep that compares the Nussbaum PID with this baseline runs both
on the compiled path.  Its terms array has the Nussbaum PID's layout, so the
results rows are placed from the same description.
"""

from __future__ import annotations

import ctypes
import math
from ctypes import POINTER, c_double, c_int

from fmu_ctrl.compiled.controller import CompiledController, doubles, load_library
from fmu_ctrl.compiled.layout import terms_size
from fmu_ctrl.compiled.mirrors import KpsSampler
from fmu_ctrl.compiled.switching import reference_parameters
from fmu_ctrl.controllers.baselines import KnownSignPID
from fmu_ctrl.controllers.deployment import Deployment
from fmu_ctrl.controllers.reference import SinusoidReference


def load_known_sign_library() -> ctypes.CDLL:
    """Return the controller library with ``kps_sample`` typed (its mirrors checked by then).

    Raises
    ------
    BuildError
        If the library cannot be built or a mirror differs from its header.
    """
    library = load_library()
    library.kps_sample.argtypes = [POINTER(KpsSampler), c_double]
    library.kps_sample.restype = c_int
    return library


class CompiledKnownSignPID(CompiledController):
    """A sampled known-sign PID in C: the interface of :class:`CompiledController`.

    Parameters
    ----------
    controller : KnownSignPID
    reference : SinusoidReference
    period : float
        Sample period h (s).
    max_abs_u, max_zeta : float
        The scenario's divergence limits.
    delay : bool
        Apply the command one sample later.
    deployment, gain_bound
        Must be None and inf: a baseline has no deployment layer.
    """

    def __init__(
        self,
        controller: KnownSignPID,
        reference: SinusoidReference,
        period: float,
        max_abs_u: float,
        max_zeta: float,
        delay: bool = False,
        deployment: Deployment | None = None,
        gain_bound: float = math.inf,
    ) -> None:
        if deployment is not None:
            raise ValueError("the known-sign PID has no deployment layer")
        n = controller.joints
        self.joints = n
        self._library = load_known_sign_library()
        reference_c, self._arrays = reference_parameters(reference)
        self._arrays["directions"] = doubles([float(d) for d in controller.directions])
        self.q, self.qd = doubles(n), doubles(n)
        self.u, self.u_held = doubles(n), doubles(n)
        self.xi = doubles(controller.initial_state().tolist())
        self.dxi, self.terms = doubles(controller.state_size), doubles(terms_size(n))
        self._sampler = KpsSampler(
            controller.gamma, controller.gain, self._arrays["directions"], reference_c, period,
            max_abs_u, max_zeta, int(delay), 1, self.q, self.qd, self.u, self.u_held, self.xi,
            self.dxi, self.terms, self.q, 0,
        )  # fmt: skip
        self.deployed = None
        self._pointer = ctypes.byref(self._sampler)
        self._sample = self._library.kps_sample
