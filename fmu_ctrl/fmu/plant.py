"""The plant FMU at run time: the module that calls the FMU through fmpy.

:class:`ModelExchangePlant` and :class:`CoSimulationPlant` take an FMI 2.0 or
FMI 3.0 FMU resolved once by :func:`fmu_ctrl.fmu.preflight.resolve_fmu`, check it against
the scenario's mapping before anything is instantiated, map the variable names to value references
once, and expose the few calls a master needs on its hot path over buffers
allocated once: value-reference arrays and ctypes buffers made at set-up,
handed to fmpy's fmi2 (or fmi3) functions as they are, values in and out as lists of
floats (what the master and the controller compute on).  Scale factors of
the mapping are applied here, so the master sees radians and the
controller's units.  Every FMI call goes through
fmpy; a failing call becomes a :class:`SimulationError` that quotes the FMU's
own last log message.  What differs between the versions (fmpy's classes,
instantiation and logger, the experiment, the setters, fmi3DoStep's results,
``fmi3GetFloat64``'s extra count) is bound once at set-up (:meth:`PlantFMU._bind`),
so the hot-path methods are the same for both.  What both interfaces share (the
mapping, set-up, values in and out, clean-up) is :class:`~fmu_ctrl.fmu.plant_base.PlantFMU`;
the FMU's log and failing calls are worded in :mod:`fmu_ctrl.fmu.fmi_log`.
"""

from collections.abc import Callable, Sequence
from contextvars import ContextVar
from ctypes import POINTER, byref, c_double
from typing import Any

import numpy as np
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import fmi2LastSuccessfulTime
from fmpy.fmi3 import fmi3Boolean, fmi3Float64

from fmu_ctrl.exceptions import FmuError, SimulationError
from fmu_ctrl.fmu.fmi_log import FmiFailure, value_count
from fmu_ctrl.fmu.plant_base import PlantFMU, Vector
from fmu_ctrl.fmu.preflight import ResolvedFmu, resolve_fmu
from fmu_ctrl.isolation.heartbeat import beat
from fmu_ctrl.scenario.scenario import CO_SIMULATION, MODEL_EXCHANGE, PlantConfig

__all__ = [
    "PLANT_KIND_CHOOSER",
    "CoSimulationPlant",
    "ModelExchangePlant",
    "PlantFMU",
    "open_plant",
]


class ModelExchangePlant(PlantFMU):
    """A model-exchange plant (FMI 2.0 or 3.0), initialised and in continuous-time mode."""

    interface = MODEL_EXCHANGE

    def _bind(self, fmu: Any) -> None:
        super()._bind(fmu)
        v = self._fmi
        self._set_time = getattr(fmu, f"{v}SetTime")
        self._set_states = getattr(fmu, f"{v}SetContinuousStates")
        self._get_states = getattr(fmu, f"{v}GetContinuousStates")
        # FMI 3.0 renames these two
        self._get_derivatives = (
            fmu.fmi3GetContinuousStateDerivatives if self.fmi3 else fmu.fmi2GetDerivatives
        )
        self._new_discrete_states = fmu.updateDiscreteStates if self.fmi3 else fmu.newDiscreteStates

    def _instantiate_and_initialize(self, config: PlantConfig) -> None:
        super()._instantiate_and_initialize(config)
        self._settle_initial_event()
        self._call(f"{self._fmi}EnterContinuousTimeMode", self._fmu.enterContinuousTimeMode)
        self.state_count = self.description.numberOfContinuousStates
        self._x = np.zeros(self.state_count)  # numpy: the solvers hand states over as arrays
        self._p_x = self._x.ctypes.data_as(POINTER(c_double))
        self._dx = (c_double * self.state_count)()
        self._n_x = value_count(self.state_count)

    def _settle_initial_event(self) -> None:
        """Run the initial event iteration; refuse time events this master cannot honour."""
        name = "fmi3UpdateDiscreteStates" if self.fmi3 else "fmi2NewDiscreteStates"
        while True:
            needed, terminate, _, _, time_event, next_time = self._call(
                name, self._new_discrete_states
            )
            if terminate:
                raise SimulationError(f"{self.path}: the FMU asked to terminate at initialisation")
            if not needed:
                break
        if time_event:
            raise FmuError(
                f"{self.path}: schedules a time event at t = {next_time:g}; "
                "this master cannot handle time events"
            )

    def states(self) -> Vector:
        """Return a copy of the FMU's continuous states."""
        self._call(
            f"{self._fmi}GetContinuousStates",
            lambda: self._get_states(self._c, self._p_x, self._n_x),
        )
        return self._x.copy()

    def evaluate_outputs(self, t: float, x: Vector) -> list[float]:
        """Set time and states, return the measured outputs (see :meth:`read_outputs`).

        Parameters
        ----------
        t : float
            Time.
        x : ndarray, shape (state_count,)
            Continuous states.

        Returns
        -------
        list of float
        """
        c = self._c
        with FmiFailure(self, "evaluating outputs"):
            self._set_time(c, t)
            self._x[:] = x
            self._set_states(c, self._p_x, self._n_x)
            self._get_real(c, self._vr_y, self._n_y, self._y)
        return self._measured()

    def set_time_and_states(self, t: float, x: Vector) -> None:
        """Set time and continuous states only (sampled mode, inputs held)."""
        c = self._c
        with FmiFailure(self, "setting states"):
            self._set_time(c, t)
            self._x[:] = x
            self._set_states(c, self._p_x, self._n_x)

    def state_derivatives(self) -> list[float]:
        """Return the state derivatives at the current point with the inputs as they are.

        Returns
        -------
        list of float, length state_count
        """
        beat()
        with FmiFailure(self, "evaluating derivatives"):
            self._get_derivatives(self._c, self._dx, self._n_x)
        return self._dx[:]

    def derivatives(self, u: Sequence[float]) -> list[float]:
        """Apply the command u and return the state derivatives at the current point.

        Parameters
        ----------
        u : sequence of float, length n
            Command for the mapped inputs.

        Returns
        -------
        list of float, length state_count
        """
        c = self._c
        self._put_inputs(u)
        beat()
        with FmiFailure(self, "evaluating derivatives"):
            self._set_real(c, self._vr_u, self._n_u, self._u)
            self._get_derivatives(c, self._dx, self._n_x)
        return self._dx[:]

    def completed_integrator_step(self, t: float, x: Vector) -> None:
        """Tell the FMU an integrator step ended at (t, x), as FMI requires.

        Raises
        ------
        SimulationError
            If the FMU asks for an event or to terminate, which this master cannot honour.
        """
        self.evaluate_outputs(t, x)
        enter_event, terminate = self._call(
            f"{self._fmi}CompletedIntegratorStep", self._fmu.completedIntegratorStep
        )
        if terminate or enter_event:
            raise step_end_refusal(self.path.name, t, terminate)


def step_end_refusal(name: str, t: float, terminate: bool) -> SimulationError:
    """Return the error of an FMU that ends an integrator step asking to terminate or for an event.

    Parameters
    ----------
    name : str
        The FMU file's name.
    t : float
        The step's end.
    terminate : bool
        True if it asked to terminate, False if it asked for an event.
    """
    what = "to terminate" if terminate else "for an event"
    return SimulationError(f"{name}: the FMU asked {what} at t = {t:g}")


class CoSimulationPlant(PlantFMU):
    """A co-simulation plant (FMI 2.0 or 3.0), initialised and ready for doStep."""

    interface = CO_SIMULATION

    def _bind(self, fmu: Any) -> None:
        super()._bind(fmu)
        if self.fmi3:
            # fmi3DoStep's results, made once: event and early return (never asked
            # for: no event mode, no early return allowed), terminate, last successful time.
            self._event, self._terminate, self._early = fmi3Boolean(), fmi3Boolean(), fmi3Boolean()
            self._reached = fmi3Float64()
            self._step_results = (
                byref(self._event), byref(self._terminate), byref(self._early),
                byref(self._reached),
            )  # fmt: skip

    def do_step(self, t: float, h: float) -> None:
        """Advance the FMU from t to t + h with one fmi2DoStep (or fmi3DoStep).

        Raises
        ------
        SimulationError
            If the step fails or is discarded, or (FMI 3.0) the FMU asks to
            terminate or returns early; a discarded step is not retried
            (FMI 2.0 lets a slave continue only after rolling its state back),
            and the message gives the FMU's last successful time.
        """
        beat()
        try:
            if self.fmi3:
                self._fmu.fmi3DoStep(self._c, t, h, True, *self._step_results)
            else:
                self._fmu.fmi2DoStep(self._c, t, h, 1)
        except FMICallException as exc:
            raise self._failure(
                f"{self._fmi}DoStep at t = {t:.6g}", str(exc).rstrip(".") + self._last_successful()
            ) from None
        if self.fmi3 and (self._terminate.value or self._early.value or self._event.value):
            what = "asked to terminate" if self._terminate.value else "returned early"
            what = what if not self._event.value else "asked for event handling"
            raise self._failure(
                f"fmi3DoStep at t = {t:.6g}", f"the FMU {what}{self._last_successful()}"
            )

    def _last_successful(self) -> str:
        """Return ``"; last successful time T"`` when the FMU can say, else ``""``."""
        if self.fmi3:  # fmi3DoStep's own result
            return f"; last successful time {self._reached.value:.6g}"
        try:
            value = self._fmu.getRealStatus(fmi2LastSuccessfulTime)
        except Exception:  # the status query is optional in FMI 2.0
            return ""
        return f"; last successful time {value:.6g}"


def open_plant(
    config: PlantConfig,
    joints: int,
    mode: str,
    fmu: ResolvedFmu | None = None,
    load: bool = True,
) -> PlantFMU:
    """Open the plant FMU with the interface the scenario and mode call for.

    Parameters
    ----------
    config : PlantConfig
    joints : int
    mode : str
        ``"continuous"`` or ``"sampled"``.
    fmu : ResolvedFmu, optional
        The FMU already resolved (e.g. by the isolation parent); resolved here if not given.
    load : bool
        False: only the preflight (interface, mapping, causality, parameters against
        modelDescription.xml), as ``fmu-ctrl validate`` runs it: the same checks
        and lines as a run, nothing extracted or loaded.

    Returns
    -------
    ModelExchangePlant or CoSimulationPlant
    """
    fmu = fmu if fmu is not None else resolve_fmu(config)
    interface = fmu.identity.interface_for(mode, config.interface)
    kind = ModelExchangePlant if interface == MODEL_EXCHANGE else CoSimulationPlant
    chooser = PLANT_KIND_CHOOSER.get()  # in a sweep worker: reuse a kept instance, reset
    return (chooser(kind, fmu) if chooser and load else kind)(fmu, config, joints, load)


#: Set by :func:`fmu_ctrl.fmu.warm.reusing_instances` for its block: given the plant class
#: and the FMU, returns the class :func:`open_plant` instantiates.
PLANT_KIND_CHOOSER: ContextVar[Callable[[type, ResolvedFmu], type] | None] = ContextVar(
    "fmu_ctrl_plant_kind_chooser", default=None
)
