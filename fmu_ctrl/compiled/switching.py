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
from ctypes import c_int

from fmu_ctrl.compiled.controller import CompiledController, load_library, reference_fields
from fmu_ctrl.compiled.mirrors import NpidParameters, SswParameters, SswSampler
from fmu_ctrl.controllers.reference import Reference
from fmu_ctrl.controllers.sign_switching import SignSwitchingPID, switching_column_names
from fmu_ctrl.exceptions import BuildError


def array_sizes(controller: SignSwitchingPID) -> tuple[int, int]:
    """Return the lengths of xi and of the terms as C lays them out (``SSW_STATE``, ``SSW_TERMS``).

    Raises
    ------
    BuildError
        If C's state length is not the Python controller's.
    """
    library, n = load_library(), controller.joints
    for sizes in (library.ssw_terms_size, library.ssw_state_size):
        sizes.argtypes, sizes.restype = [c_int], c_int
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

    Takes the arguments of :class:`~fmu_ctrl.compiled.controller.CompiledController`
    (its loops run either) with a :class:`SignSwitchingPID`; `max_zeta` is unused (the
    zeta slot of this controller is always 0).  ``terms`` holds the Nussbaum PID's
    terms followed by d and k (the results columns ``direction[i]``, ``switches[i]``).
    """

    sample_function, sampler_type, deploys = "ssw_sample", SswSampler, True

    def array_sizes(self, controller: SignSwitchingPID) -> tuple[int, int]:
        """Return ``SSW_STATE(n)`` and ``SSW_TERMS(n)`` (:func:`array_sizes`)."""
        self.own_columns = tuple(switching_column_names(controller.joints))
        return array_sizes(controller)

    def law_fields(self, controller: SignSwitchingPID, reference: Reference) -> tuple:
        """Return the law's parameters, the reference and ``started`` (``SswSampler``)."""
        reference_c, self._arrays = reference_parameters(reference)
        return switching_parameters(controller), reference_c, 0
