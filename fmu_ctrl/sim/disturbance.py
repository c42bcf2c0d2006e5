"""The disturbance torque at the plant input: tau_d(t) added after the mapping's scale.

The FMU input i receives ``scale_i * u_i + tau_d,i(t)``: tau_d is in the FMU
input's own unit (joint torque for an FMU driven in torque), not in the
controller's (docs/scenario-format.md, ``disturbance``).  :class:`DisturbedPlant`
wraps a plant so that every loop sees tau_d at the time the plant is evaluated:

- a model-exchange plant in continuous mode: at every right-hand side and
  sample (the time of the last ``evaluate_outputs``);
- a model-exchange plant in sampled mode: at every right-hand side of the
  integration between samples (the command is held, tau_d is not: it is no
  controller signal);
- a co-simulation plant: at the start of every doStep (held over a substep, as
  an FMI 2 co-simulation input is).

Everything else is the wrapped plant's.  The compiled sampled loops that
drive the FMU through raw calls on its buffers (:func:`unwrapped` gives them
the plant) add tau_d themselves at the same times with the same arithmetic:
:class:`RawDisturbance` in the per-step raw loop, ``npid_loop.c`` in the loop
in C; their mapping scales nothing, so the FMU input is ``u + tau_d(t)``.
"""

from collections.abc import Sequence
from typing import Any

from fmu_ctrl.compiled.controller import doubles
from fmu_ctrl.controllers.disturbance import TableDisturbance
from fmu_ctrl.fmu.plant import PlantFMU


class DisturbedPlant:
    """A plant FMU whose inputs carry tau_d(t) besides the scaled command.

    Parameters
    ----------
    plant : PlantFMU
        The opened plant (model exchange or co-simulation).
    disturbance : TableDisturbance
        tau_d(t), one column per joint.
    """

    def __init__(self, plant: PlantFMU, disturbance: TableDisturbance) -> None:
        self._plant = plant
        self._disturbance = disturbance
        self._held = [0.0] * plant.joints  # the command last set: held between samples
        plant.input_offset = disturbance.at(0.0)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._plant, name)

    def _offset_at(self, t: float) -> None:
        """Make tau_d(t) the offset of the next input write."""
        self._plant.input_offset = self._disturbance.at(t)

    def evaluate_outputs(self, t: float, x: Any) -> list[float]:
        """Set time and states, return the measured outputs; tau_d(t) for what follows."""
        self._offset_at(t)
        return self._plant.evaluate_outputs(t, x)

    def set_inputs(self, u: Sequence[float]) -> None:
        """Apply the command u (scaled) plus tau_d at the plant's time now; u is held.

        The plant's time is that of the last evaluation, completed integrator
        step or doStep's end: the sample time in sampled mode.
        """
        self._held = list(u)
        self._plant.set_inputs(u)

    def set_time_and_states(self, t: float, x: Any) -> None:
        """Set time and states, and the held command with tau_d(t)."""
        self._offset_at(t)
        self._plant.set_inputs(self._held)
        self._plant.set_time_and_states(t, x)

    def do_step(self, t: float, h: float) -> None:
        """Set the held command with tau_d(t), then advance the FMU from t to t + h."""
        self._offset_at(t)
        self._plant.set_inputs(self._held)
        self._plant.do_step(t, h)
        self._offset_at(t + h)  # the next sample's command is set at t + h

    def completed_integrator_step(self, t: float, x: Any) -> None:
        """Tell the FMU an integrator step ended at (t, x); tau_d(t) for what follows."""
        self._offset_at(t)
        self._plant.completed_integrator_step(t, x)


def with_disturbance(plant: PlantFMU, disturbance: TableDisturbance | None) -> PlantFMU:
    """Return `plant`, wrapped so that its inputs carry `disturbance` when there is one."""
    if disturbance is None:
        return plant
    return DisturbedPlant(plant, disturbance)  # type: ignore[return-value]


def unwrapped(plant: PlantFMU) -> tuple[PlantFMU, TableDisturbance | None]:
    """Return the plant under :func:`with_disturbance`'s wrapper and its disturbance (or None)."""
    if isinstance(plant, DisturbedPlant):
        return plant._plant, plant._disturbance
    return plant, None


class RawDisturbance:
    """tau_d in a raw loop's input buffer, at the times :class:`DisturbedPlant` takes it.

    The controller writes u into :attr:`command`; before each fmi2SetReal the FMU's
    input buffer is given ``u + tau_d(t)`` (the raw loops' mapping scales nothing):
    t the doStep's start before a doStep, the last doStep's end (0 at first) at a sample.

    Parameters
    ----------
    disturbance : TableDisturbance
    calls : RawCalls
        The plant's raw calls and buffers (:func:`fmu_ctrl.fmu.raw_fmi.raw_calls`).
    """

    def __init__(self, disturbance: TableDisturbance, calls: Any) -> None:
        self._at, self._calls = disturbance.at, calls
        self.command = doubles(disturbance.joints)
        self._t = 0.0
        self.status = 0  # the last fmi2SetReal's

    def write(self) -> None:
        """Fill the input buffer for the sample's fmi2SetReal (the loop makes the call)."""
        tau = self._at(self._t)
        self._calls.u[:] = [a + b for a, b in zip(self.command[:], tau, strict=True)]

    def write_step(self, start: float, step: float) -> int:
        """Hand the FMU u + tau_d(start) before a doStep of length `step`; return the status."""
        calls = self._calls
        self._t = start
        self.write()
        self._t = start + step
        self.status = calls.set_real(calls.component, calls.vr_u, calls.n_u, calls.u)
        return self.status


def raw_disturbance(
    disturbance: TableDisturbance | None, calls: Any, compiled: Any
) -> RawDisturbance | None:
    """Point the compiled controller's command at the raw loop's inputs; return the feed.

    Without a disturbance the controller writes u straight into the FMU's input buffer
    and None is returned; with one it writes into the feed's :attr:`RawDisturbance.command`.
    """
    if disturbance is None:
        compiled.write_to(calls.u)
        return None
    feed = RawDisturbance(disturbance, calls)
    compiled.write_to(feed.command)
    return feed
