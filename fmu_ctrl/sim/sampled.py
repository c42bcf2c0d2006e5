"""Sampled mode: the deployment, the controller run at a fixed period with u held.

Every period h the controller reads the plant, computes u, advances its own
states by forward Euler, and u is held (zero-order hold) while the plant
advances to the next sample: a model-exchange FMU integrated by scipy's
``dopri5`` restarted at each sample, a co-simulation FMU stepped by
``substeps`` calls of fmi2DoStep.  Each interface has its own
:class:`HeldInputPlant` behind one ``advance`` method, chosen once.
"""

import math
import time
from collections.abc import Sequence
from dataclasses import replace

import numpy as np
from scipy.integrate import ode

from fmu_ctrl.analysis.deployment_setup import deployed_controller
from fmu_ctrl.controllers.deployment import DeployedController
from fmu_ctrl.controllers.estimation import BackwardDifference, SampledFilteredDerivative
from fmu_ctrl.controllers.nussbaum_pid import ControlTerms, Floats, NussbaumPID
from fmu_ctrl.controllers.sign_switching import SignSwitchingPID
from fmu_ctrl.exceptions import SimulationError
from fmu_ctrl.fmu.non_finite import refuse_non_finite
from fmu_ctrl.fmu.plant import CoSimulationPlant, ModelExchangePlant, PlantFMU
from fmu_ctrl.scenario.scenario import (
    CO_SIMULATION,
    MODEL_EXCHANGE,
    Limits,
    Scenario,
    VelocityEstimator,
)
from fmu_ctrl.sim.recording import (
    Recorder,
    SimulationResult,
    checkpoint,
    command_violation,
    end_of_run,
    results_row,
)
from fmu_ctrl.sim.status import Progress

CHECK_EVERY = 256  # control steps between progress and wall-clock checks


class HeldInputPlant:
    """Advances a plant FMU over one control period with the command held.

    Parameters
    ----------
    plant : PlantFMU
    period : float
        Control period h.
    substeps : int
        doStep calls per period (co-simulation).
    rtol, atol : float
        Tolerances of the restarted ``dopri5`` integration (model exchange).
    """

    def __init__(
        self, plant: PlantFMU, period: float, substeps: int, rtol: float, atol: float
    ) -> None:
        self.plant = plant
        self.period = period
        self.substeps = substeps

    def apply(self, u: Sequence[float]) -> None:
        """Set the command that is held over the next period."""
        self.plant.set_inputs(u)

    def advance(self, t: float) -> None:
        """Advance the plant from t to t + h."""
        raise NotImplementedError  # each interface's subclass has its own

    def statistics(self, steps: int) -> dict[str, int]:
        """Return the work counters of the run."""
        raise NotImplementedError


class HeldInputIntegration(HeldInputPlant):
    """A model-exchange plant integrated by ``dopri5`` over each period, restarted per sample.

    The loop in C integrates with the same settings (:meth:`settings`) and the same arithmetic
    (``controller_fmu/src/held_dopri5.c``), so its states are these doubles.
    """

    plant: ModelExchangePlant
    #: dopri5's ``nsteps``: attempted steps within one period before it gives up.
    MAX_STEPS = 10_000

    def __init__(
        self, plant: PlantFMU, period: float, substeps: int, rtol: float, atol: float
    ) -> None:
        super().__init__(plant, period, substeps, rtol, atol)
        self.rtol, self.atol = rtol, atol
        self.rhs_evaluations = 0
        self.states = self.plant.states()
        self._failure: BaseException | None = None  # what a right-hand side raised
        self._integrator = ode(self._plant_derivative).set_integrator(
            "dopri5", rtol=rtol, atol=atol, nsteps=self.MAX_STEPS, first_step=period
        )  # first_step: skip dopri5's initial-step estimate, it costs two evaluations

    def settings(self) -> dict[str, float]:
        """Return the integration's settings as ``HeldDopri5`` takes them (``held_dopri5.h``)."""
        return {"rtol": self.rtol, "atol": self.atol, "first_step": self.period,
                "max_steps": self.MAX_STEPS}  # fmt: skip

    def _plant_derivative(self, t: float, x: np.ndarray) -> list[float]:
        # scipy's dopri5 goes on calling a right-hand side that raised (thousands of times);
        # after a failure the FMU is not called again (FMI forbids it after fmi2Fatal), NaN
        # ends the integration, and advance() raises what the FMU call raised.
        if self._failure is not None:
            return [math.nan] * len(x)
        self.rhs_evaluations += 1
        try:
            self.plant.set_time_and_states(t, x)
            return self.plant.state_derivatives()
        except BaseException as exc:  # noqa: BLE001 - raised again by advance()
            self._failure = exc
            return [math.nan] * len(x)

    def advance(self, t: float) -> None:
        """Advance the plant from t to t + h."""
        integrator = self._integrator
        integrator.set_initial_value(self.states, t)  # restart: u jumps at every sample
        self.states = integrator.integrate(t + self.period)
        if self._failure is not None:
            failure, self._failure = self._failure, None
            raise failure
        if not integrator.successful():
            raise integration_failure(t, self.period, integrator.get_return_code())
        self.plant.completed_integrator_step(t + self.period, self.states)

    def statistics(self, steps: int) -> dict[str, int]:
        """Return the work counters of the run."""
        return {"control_steps": steps, "plant_rhs_evaluations": self.rhs_evaluations}


def integration_failure(t: float, period: float, code: int) -> SimulationError:
    """Return the error of a held-input integration from `t` that ended with dopri5's `code`."""
    return SimulationError(
        f"plant integration (dopri5) failed between t = {t:.6g} and "
        f"{t + period:.6g} s (code {code})"
    )


class HeldInputSteps(HeldInputPlant):
    """A co-simulation plant advanced by ``substeps`` calls of fmi2DoStep per period."""

    plant: CoSimulationPlant

    def advance(self, t: float) -> None:
        """Advance the plant from t to t + h."""
        step = self.period / self.substeps
        for k in range(self.substeps):
            self.plant.do_step(t + k * step, step)

    def statistics(self, steps: int) -> dict[str, int]:
        """Return the work counters of the run."""
        return {"control_steps": steps, "do_step_calls": steps * self.substeps}


#: How each FMI interface advances over a period with the input held.
HELD_INPUT_PLANTS: dict[str, type[HeldInputPlant]] = {
    MODEL_EXCHANGE: HeldInputIntegration,
    CO_SIMULATION: HeldInputSteps,
}


def due_checkpoint(
    k: int, started: float, limits: Limits, progress: Progress | None, t: float
) -> str:
    """Return why a limit ends the run at sample `k`, or ``""``: checked every CHECK_EVERY."""
    return checkpoint(started, limits, progress, t) if k % CHECK_EVERY == 0 else ""


def sampled_velocity_estimator(
    estimator: VelocityEstimator | None, period: float
) -> BackwardDifference | SampledFilteredDerivative | None:
    """Return the sampled-mode estimator a scenario asks for, or None."""
    if estimator is None:
        return None
    if estimator.kind == "backward_difference":
        return BackwardDifference(period)
    return SampledFilteredDerivative(estimator.cutoff_hz, period)


class SampledLoop:
    """What both sampled loops hold (this module's and :mod:`fmu_ctrl.sim.sampled_compiled`'s).

    Each sets up its own part in :meth:`set_up`, called last by the constructor.

    Parameters
    ----------
    scenario : Scenario
    plant : ModelExchangePlant or CoSimulationPlant
    controller : NussbaumPID
    recorder : Recorder
    progress : callable, optional
    """

    def __init__(
        self,
        scenario: Scenario,
        plant: PlantFMU,
        controller: NussbaumPID,
        recorder: Recorder,
        progress: Progress | None = None,
    ) -> None:
        self.scenario = scenario
        self.plant = plant
        self.controller = controller
        self.recorder = recorder
        self.progress = progress
        self.h = float(scenario.simulation.period)
        self.started = time.perf_counter()
        self.t = 0.0
        self.k = 0
        self.stepper: HeldInputPlant | None = None
        self.set_up()

    def set_up(self) -> None:
        """Set up what the loop itself needs (the constructor's last step)."""
        raise NotImplementedError  # each loop has its own

    def statistics(self) -> dict[str, int]:
        """Return the work counters (none if the plant never started advancing)."""
        return self.stepper.statistics(self.k) if self.stepper is not None else {}


class SampledRun(SampledLoop):
    """One sampled-mode run: read, compute, hold, advance, every period h.

    The parameters are those of :class:`SampledLoop`.
    """

    def set_up(self) -> None:
        """Make the velocity estimator and the noise source the scenario asks for."""
        scenario = self.scenario
        self.estimator = sampled_velocity_estimator(scenario.plant.velocity_estimator, self.h)
        noise = scenario.plant.measurement_noise
        self.noise = noise.source(scenario.joints) if noise is not None else None
        self.law: DeployedController | None = None  # the deployment layer, when on

    def measure(self, t: float) -> tuple[list[float], list[float]]:
        """Return q and q_dot (measured or estimated) now."""
        plant, n = self.plant, self.scenario.joints
        measured = plant.read_outputs()
        if not math.isfinite(sum(measured)):  # one sum: cheap on every step
            # The FMU was given finite inputs (command_violation checks u), so it is at fault.
            refuse_non_finite(measured, plant.measured_names, "output", plant.path.name, t, [])
        q = measured[:n]
        if self.noise is not None:
            q = self.noise.add(q)
        if self.estimator is not None:
            return q, self.estimator.update(np.array(q)).tolist()
        return q, measured[n : 2 * n]

    def run(self) -> str:
        """Run to the stop time; return ``""`` or why a limit stopped the run.

        Raises
        ------
        SimulationError
            If the plant fails.
        """
        sim, plant, controller = self.scenario.simulation, self.plant, self.controller
        h, reference, recorder = self.h, self.scenario.reference, self.recorder
        total = round(sim.stop_time / h)
        record_every = round(sim.output_interval / h)
        kind = HELD_INPUT_PLANTS[plant.interface]
        stepper = self.stepper = kind(plant, h, sim.substeps, sim.rtol, sim.atol)
        law = self.law = deployed_controller(self.scenario, controller)
        # The loop computes on lists of floats, as the controller's hot path does.
        xi = controller.initial_state().tolist()
        delay, held = sim.one_sample_delay, [0.0] * self.scenario.joints
        if self.estimator is not None:
            self.estimator.reset(np.array(plant.read_outputs()[: self.scenario.joints]))
        switching = isinstance(controller, SignSwitchingPID)
        row_of, terms = self.deployed_row if law is not None else self.python_row, None
        for k in range(total + 1):
            t = k * h
            self.k, self.t = k, t
            q, qd = self.measure(t)
            q_ref, qd_ref = reference.evaluate_floats(t)
            record = k % record_every == 0
            if switching:  # the signs due now, before the command (docs/theory.md §11)
                if k == 0:
                    xi = controller.started(xi, q, qd, q_ref, qd_ref)
                xi = controller.step_switches(xi, q, qd, q_ref, qd_ref)
            if law is not None:  # the deployment layer: command and next state in one step
                u, xi_next = law.step(t, xi, q, qd, q_ref, qd_ref)
            elif record:
                terms = controller.terms(xi, q, qd, q_ref, qd_ref)
                u, dxi = terms.u.tolist(), terms.state_derivative.tolist()
            else:
                u, dxi = controller.evaluate(xi, q, qd, q_ref, qd_ref)
            # With the delay, the command of this sample reaches the plant at the next one.
            applied, held = (held, u) if delay else (u, held)
            stepper.apply(applied)
            if record and (message := recorder.add(row_of(t, q, qd, q_ref, qd_ref, u, terms))):
                return message
            message = command_violation(u, xi, sim.limits)
            if message or k == total:
                return message
            if law is not None:
                xi = xi_next
            else:  # forward Euler, as on a target
                xi = [a + h * b for a, b in zip(xi, dxi, strict=True)]
            stepper.advance(t)
            if message := due_checkpoint(k, self.started, sim.limits, self.progress, t):
                return message
        return ""

    def python_row(
        self, t: float, q: Floats, qd: Floats, q_ref: Floats, qd_ref: Floats, u: Floats,
        terms: ControlTerms,
    ) -> list[float]:  # fmt: skip
        """Return the results row of a step of the law alone (``terms`` hold its ``u``)."""
        return results_row(t, q_ref, q, qd_ref, qd, terms, self.plant.read_torques())

    def deployed_row(
        self, t: float, q: Floats, qd: Floats, q_ref: Floats, qd_ref: Floats, u: Floats,
        terms: ControlTerms | None = None,
    ) -> list[float]:  # fmt: skip
        """Return the results row of a deployed step: ``u`` is the applied command."""
        law = self.law
        terms = self.controller.terms(law.xi_used, q, qd, q_ref, qd_ref)
        terms = replace(terms, u=np.array(u))
        row = results_row(t, q_ref, q, qd_ref, qd, terms, self.plant.read_torques())
        return row + law.row()

    def result(self) -> SimulationResult:
        """Run to the end; return the result, with the deployment layer's bounds if on."""
        result = end_of_run(self, self.recorder, self.plant.identity, self.progress)
        result.bounds = self.law.summary() if self.law is not None else None
        return result
