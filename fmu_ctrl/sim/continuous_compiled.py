"""Continuous mode with the compiled controller: a right-hand side in a few foreign calls.

The ODE of :class:`fmu_ctrl.sim.continuous.ClosedLoop`, with the Nussbaum PID's
part computed by ``npid_law`` (``controller_fmu/src/npid_law.c``: the C
reference and law of :mod:`fmu_ctrl.compiled.controller`, the equations of
:mod:`fmu_ctrl.controllers.nussbaum_pid` in the same order of operations) and the FMU called
through its raw fmi2 functions (:mod:`fmu_ctrl.fmu.raw_fmi`) over buffers made
once: the law reads q and q_dot where the FMU wrote its outputs and writes u
where the FMU reads its inputs.  A right-hand side is six foreign calls and
two array copies instead of some eighty Python-level operations; the
solver sees the same numbers to rounding (``tests/sim/test_continuous_compiled.py``
holds both to 1e-12).

Taken, under ``simulation.controller_implementation`` ``"auto"`` or
``"compiled"``, for the Nussbaum PID without deployment layer or measurement
noise on a model-exchange plant whose mapping scales nothing and that
measures velocities; anything else runs :class:`ClosedLoop` as it is.
"""

from __future__ import annotations

import ctypes
import math
from ctypes import POINTER, byref, c_double, c_int, c_void_p

import numpy as np

from fmu_ctrl.compiled.controller import doubles, load_library, npid_parameters
from fmu_ctrl.compiled.layout import (
    Doubles,
    placed_row,
    row_positions,
    scratch_size,
    terms_size,
)
from fmu_ctrl.compiled.mirrors import NpidLaw
from fmu_ctrl.controllers.jacobian import ControllerJacobian, controller_blocks
from fmu_ctrl.controllers.nussbaum import NUSSBAUM_FUNCTIONS
from fmu_ctrl.controllers.nussbaum_pid import NussbaumPID
from fmu_ctrl.controllers.reference import SinusoidReference
from fmu_ctrl.exceptions import SimulationError
from fmu_ctrl.fmu.non_finite import refuse_non_finite
from fmu_ctrl.fmu.plant import ModelExchangePlant, PlantFMU
from fmu_ctrl.fmu.raw_fmi import LAST_GOOD_STATUS, raw_calls_apply, raw_model_exchange_calls
from fmu_ctrl.isolation.heartbeat import beat
from fmu_ctrl.sim.continuous import ClosedLoop
from fmu_ctrl.sim.disturbance import unwrapped
from fmu_ctrl.sim.recording import ColumnLayout


def compiled_loop_applies(plant: PlantFMU, controller: object, filtered: bool) -> bool:
    """Return whether :class:`CompiledClosedLoop` can run this plant and controller.

    Parameters
    ----------
    plant : PlantFMU
    controller : object
        The scenario's controller (a baseline has no C twin).
    filtered : bool
        Whether velocities come from a filter rather than the plant.
    """
    plant = unwrapped(plant)[0]  # a disturbance: the loop adds tau_d itself
    return (
        isinstance(plant, ModelExchangePlant)
        and raw_calls_apply(plant)
        and plant.has_velocities
        and not filtered
        and type(controller) is NussbaumPID
        and controller.nussbaum in NUSSBAUM_FUNCTIONS.values()
    )


class CompiledClosedLoop(ClosedLoop):
    """:class:`ClosedLoop` with the law in C and the FMU's calls raw (see the module docstring).

    Parameters
    ----------
    plant : ModelExchangePlant
        Its mapping scales nothing and it measures velocities.
    controller : NussbaumPID
        With a Nussbaum function of the registry.
    reference : SinusoidReference
    """

    implementation = "compiled"

    def __init__(
        self, plant: ModelExchangePlant, controller: NussbaumPID, reference: SinusoidReference
    ) -> None:
        super().__init__(plant, controller, reference, None)
        n, size = self.n, self.nx + self.nc
        self.raw = raw = raw_model_exchange_calls(plant)
        library = load_library()
        self._law, self._law_jacobian = library.npid_law, library.npid_law_jacobian
        for function, result in ((self._law, c_int), (self._law_jacobian, None)):
            function.argtypes = [POINTER(NpidLaw), c_double, c_void_p, c_void_p]
            function.restype = result
        self._jac = np.zeros((n + self.nc, 2 * n + self.nc))  # rows [u, dxi], columns [q, qd, xi]
        self._p_jac = c_void_p(self._jac.ctypes.data)
        # Fixed buffers: y is copied in, the FMU and the law write d(y)/dt in place.
        self._y, self._dy = np.zeros(size), np.zeros(size)
        y_at, dy_at = self._y.ctypes.data, self._dy.ctypes.data
        self._p_x = ctypes.cast(y_at, Doubles)
        self._p_xi = c_void_p(y_at + 8 * self.nx)
        self._p_dx = ctypes.cast(dy_at, Doubles)
        self._p_dxi = c_void_p(dy_at + 8 * self.nx)
        parameters, self._arrays = npid_parameters(controller, reference)
        # With a disturbance the law writes u into a buffer of its own: the FMU gets u + tau_d(t).
        self._disturbance = unwrapped(plant)[1]
        self._command = doubles(n) if self._disturbance is not None else raw.u
        self._t_point = 0.0
        self.terms = doubles(terms_size(n))
        self._scratch = doubles(scratch_size(n, controller.rbf.nodes))
        names = ColumnLayout(n, plant.has_torques).names
        self._positions = row_positions(names, n, (), plant.has_torques, ())
        y = raw.y
        self._law_args = NpidLaw(
            parameters, ctypes.cast(y, Doubles), ctypes.cast(byref(y, 8 * n), Doubles),
            ctypes.cast(y, Doubles), len(y), ctypes.cast(self._command, Doubles), self.terms,
            self._scratch,
        )  # fmt: skip
        self._law_pointer = byref(self._law_args)
        self._enter_event, self._terminate = ctypes.c_int(), ctypes.c_int()
        self._event_flags = (byref(self._enter_event), byref(self._terminate))

    def _check(self, status: int, what: str, function: str) -> None:
        """Raise if a raw FMI call failed, as the plant's method doing `what` would."""
        if status > LAST_GOOD_STATUS:
            raise self.plant.raw_call_failure(what, function, status)

    def _set_point(self, t: float) -> None:
        """Hand the FMU the time t and the plant states already copied into the state buffer."""
        raw, c = self.raw, self.raw.component
        self._t_point = t  # tau_d's time, as DisturbedPlant.evaluate_outputs takes it
        self._check(raw.set_time(c, t), "evaluating outputs", "fmi2SetTime")
        self._check(raw.set_states(c, self._p_x, raw.n_x), "evaluating outputs",
                    "fmi2SetContinuousStates")  # fmt: skip

    def _read_outputs(self, what: str) -> None:
        """Read the measured outputs into the plant's output buffer."""
        raw = self.raw
        self._check(raw.get_real(raw.component, raw.vr_y, raw.n_y, raw.y), what, "fmi2GetReal")

    def _evaluate_law(self, t: float, y: np.ndarray) -> None:
        """Set time and states, read the outputs, run the law: u in the FMU's input buffer."""
        raw = self.raw
        self._y[:] = y
        self._set_point(t)
        self._read_outputs("evaluating outputs")
        if self._law(self._law_pointer, t, self._p_xi, self._p_dxi):
            plant = self.plant
            refuse_non_finite(raw.y[:], plant.measured_names, "output", self.fmu_name, t,
                              [self._y[: self.nx]])  # fmt: skip

    def _apply_command(self) -> None:
        """Hand the FMU the command the law wrote into its input buffer."""
        raw = self.raw
        beat()
        if self._disturbance is not None:  # after the (unit) scale, as PlantFMU._put_inputs
            tau = self._disturbance.at(self._t_point)
            raw.u[:] = [a + b for a, b in zip(self._command[:], tau, strict=True)]
        self._check(raw.set_real(raw.component, raw.vr_u, raw.n_u, raw.u),
                    "evaluating derivatives", "fmi2SetReal")  # fmt: skip

    def _read_derivatives(self) -> None:
        """Read dx/dt of the FMU into the first nx entries of the derivative buffer."""
        raw = self.raw
        self._check(raw.get_derivatives(raw.component, self._p_dx, raw.n_x),
                    "evaluating derivatives", "fmi2GetDerivatives")  # fmt: skip

    def derivative(self, t: float, y: np.ndarray) -> np.ndarray:
        """Return dy/dt (see :meth:`ClosedLoop.derivative`)."""
        raw = self.raw
        self._evaluate_law(t, y)
        self._apply_command()
        self._read_derivatives()
        dy = self._dy.copy()
        if not math.isfinite(dy.sum()):  # one sum on the common path; the check below is exact
            nx = self.nx
            refuse_non_finite(dy[:nx], self.plant.derivative_names, "derivative", self.fmu_name,
                              t, [self._y[:nx], raw.u[:]])  # fmt: skip
        return dy

    def command_and_blocks(self, t: float, y: np.ndarray) -> tuple[list[float], ControllerJacobian]:
        """Return u at (t, y) and the controller's partial derivatives there, both from C."""
        self._evaluate_law(t, y)
        u = self._command[:]
        self._law_jacobian(self._law_pointer, t, self._p_xi, self._p_jac)
        return u, controller_blocks(self._jac, self.n)

    def plant_point(self, t: float, x: np.ndarray, u: list[float]) -> tuple[np.ndarray, np.ndarray]:
        """Return the FMU's [q, q_dot] and dx/dt at (t, x) under u, over the raw calls."""
        raw = self.raw
        self._y[: self.nx] = x
        self._command[:] = u
        self._set_point(t)
        self._read_outputs("evaluating outputs")
        measured = np.array(raw.y[: 2 * self.n])
        self._apply_command()
        self._read_derivatives()
        return measured, self._dy[: self.nx].copy()

    def sample(self, t: float, y: np.ndarray) -> list[float]:
        """Return one results row at state y (see :meth:`ClosedLoop.sample`)."""
        raw, n = self.raw, self.n
        self._evaluate_law(t, y)
        measured = raw.y[: 2 * n]
        tau = None
        if self.plant.has_torques:  # torques may depend on u: read after it is applied
            self._apply_command()
            self._read_outputs("reading outputs")
            tau = raw.y[2 * n : 3 * n]
        values = [t, *self.terms[:], *measured, *(tau or ())]
        return placed_row(self._positions, values)

    def completed_integrator_step(self, t: float, x: np.ndarray) -> None:
        """Tell the FMU an integrator step ended at (t, x), as FMI requires.

        Raises
        ------
        SimulationError
            If the FMU asks for an event or to terminate, which this master cannot honour.
        """
        self._y[: self.nx] = x
        self._set_point(t)
        status = self.raw.completed_step(self.raw.component, 1, self._event_flags[0],
                                         self._event_flags[1])  # fmt: skip
        self._check(status, "fmi2CompletedIntegratorStep", "fmi2CompletedIntegratorStep")
        name = self.plant.path.name
        if self._terminate.value:
            raise SimulationError(f"{name}: the FMU asked to terminate at t = {t:g}")
        if self._enter_event.value:
            raise SimulationError(f"{name}: the FMU asked for an event at t = {t:g}")
