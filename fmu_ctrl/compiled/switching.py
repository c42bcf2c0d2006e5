"""The sign-switching PID compiled from ``controller_fmu/src``, called through ctypes.

The C equations (``sign_switching.c``: the law, the monitor and the switch;
``switching_deployment.c``: the deployment layer's step) are those of
:mod:`fmu_ctrl.controllers.sign_switching` and
:mod:`fmu_ctrl.controllers.switching_deployment` in the same order of
operations; ``ssw_sampler.c`` does one sample of the sampled loop in one
foreign call (reference, Vbar(0) at the first sample, the switches due, the
command, the limit check, the Euler step).  They are built into the
Nussbaum PID's library (:func:`fmu_ctrl.compiled.controller.library_path`);
before the library is used here, the layout of every struct this module
mirrors is checked against the C headers (:mod:`fmu_ctrl.compiled.layout`).
"""

from __future__ import annotations

import ctypes
import math
from ctypes import POINTER, c_double, c_int

from fmu_ctrl.compiled.controller import (
    CompiledController,
    doubles,
    load_library,
    reference_fields,
)
from fmu_ctrl.compiled.mirrors import NpidParameters, SswParameters, SswSampler
from fmu_ctrl.controllers.deployment import Deployment
from fmu_ctrl.controllers.reference import Reference
from fmu_ctrl.controllers.sign_switching import SignSwitchingPID, switching_column_names
from fmu_ctrl.exceptions import BuildError


def load_switching_library() -> ctypes.CDLL:
    """Return the controller library with ``ssw_sample`` typed (its mirrors checked by then).

    Raises
    ------
    BuildError
        If the library cannot be built or a mirror differs from its header.
    """
    library = load_library()
    library.ssw_sample.argtypes = [POINTER(SswSampler), c_double]
    library.ssw_sample.restype = c_int
    for sizes in (library.ssw_terms_size, library.ssw_state_size):
        sizes.argtypes, sizes.restype = [c_int], c_int
    return library


def array_sizes(library: ctypes.CDLL, controller: SignSwitchingPID) -> tuple[int, int]:
    """Return the lengths of xi and of the terms as C lays them out (``SSW_STATE``, ``SSW_TERMS``).

    Raises
    ------
    BuildError
        If C's state length is not the Python controller's.
    """
    n = controller.joints
    state = library.ssw_state_size(n)
    if state != controller.state_size:
        raise BuildError(f"SSW_STATE({n}) is {state} in C, {controller.state_size} in Python")
    return state, library.ssw_terms_size(n)


def reference_parameters(
    reference: Reference,
) -> tuple[NpidParameters, dict[str, ctypes.Array]]:
    """Return the reference as ``NpidParameters`` (other fields 0) and the arrays it points at."""
    fields, arrays = reference_fields(reference)  # the cosines, or a table's spline
    return NpidParameters(joints=reference.joints, **fields), arrays


def switching_parameters(controller: SignSwitchingPID) -> SswParameters:
    """Return the C parameters of a sign-switching PID."""
    logic = controller.logic
    return SswParameters(controller.joints, controller.gamma, controller.gain, logic.ratio,
                         logic.time_constant, logic.threshold, logic.threshold_growth)  # fmt: skip


class CompiledSwitchingPID(CompiledController):
    """A sampled sign-switching PID in C: the state lives in C arrays, one call per sample.

    The interface of :class:`~fmu_ctrl.compiled.controller.CompiledController`
    (its loops run either); ``terms`` holds the Nussbaum PID's terms followed
    by d and k (the results columns ``direction[i]``, ``switches[i]``).

    Parameters
    ----------
    controller : SignSwitchingPID
    reference : Reference
    period : float
        Sample period h (s).
    max_abs_u : float
        The scenario's divergence limit on |u|.
    max_zeta : float
        Unused: the zeta slot of this controller is always 0.
    delay : bool
        Apply the command one sample later.
    deployment : Deployment or None
        The deployment layer (None: the law alone).
    gain_bound : float
        With `deployment`: the bound on K its guard enforces (``math.inf``: none).
    """

    def __init__(
        self,
        controller: SignSwitchingPID,
        reference: Reference,
        period: float,
        max_abs_u: float,
        max_zeta: float,
        delay: bool = False,
        deployment: Deployment | None = None,
        gain_bound: float = math.inf,
    ) -> None:
        del max_zeta  # the zeta slot never leaves 0
        n = controller.joints
        self.joints = n
        self.own_columns = tuple(switching_column_names(n))
        self._library = load_switching_library()
        reference_c, self._arrays = reference_parameters(reference)
        self.q, self.qd = doubles(n), doubles(n)
        self.u, self.u_held = doubles(n), doubles(n)
        state, terms = array_sizes(self._library, controller)
        self.xi = doubles(controller.initial_state().tolist())
        self.dxi, self.terms = doubles(state), doubles(terms)
        self._sampler = SswSampler(
            switching_parameters(controller), reference_c, period, max_abs_u, int(delay), 1, 0,
            self.q, self.qd, self.u, self.u_held, self.xi, self.dxi, self.terms, self.q, 0,
        )  # fmt: skip
        self.deployed = None
        if deployment is not None:
            self._deploy(deployment, gain_bound)
        self._pointer = ctypes.byref(self._sampler)
        self._sample = self._library.ssw_sample
