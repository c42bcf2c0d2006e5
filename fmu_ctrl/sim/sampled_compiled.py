"""Sampled mode with the compiled controller: the fast path of the master.

The loop of :class:`fmu_ctrl.sim.sampled.SampledRun`, sample for sample, with the
Nussbaum PID in C (:mod:`fmu_ctrl.compiled.controller`, one ctypes call per
sample that also steps the controller's state).  On a co-simulation plant
whose mapping scales nothing and which measures velocities, the three FMI
calls of a step go straight to the FMU's ctypes functions over the plant's
own buffers (:mod:`fmu_ctrl.fmu.raw_fmi`), and the controller reads q, qd from the
plant's output buffer and writes u into its input buffer: no Python float
crosses the step except at recorded samples.  Any other plant goes through
the plant's methods, as the Python loop does.  Results equal the Python
loop's to rounding (the tests hold q and u to 1e-12 at every sample).
"""

from __future__ import annotations

import ctypes
import math
import time

import numpy as np

from fmu_ctrl.analysis.deployment_setup import deployed_controller
from fmu_ctrl.compiled.controller import (
    NONFINITE_MEASUREMENT,
    OK,
    U_EXCEEDED,
    CompiledController,
)
from fmu_ctrl.compiled.switching import CompiledSwitchingPID
from fmu_ctrl.controllers.nussbaum_pid import NussbaumPID
from fmu_ctrl.controllers.sign_switching import SignSwitchingPID
from fmu_ctrl.fmu.non_finite import refuse_non_finite
from fmu_ctrl.fmu.plant import CoSimulationPlant, PlantFMU
from fmu_ctrl.fmu.raw_fmi import LAST_GOOD_STATUS, raw_calls, raw_calls_apply, step_failure
from fmu_ctrl.isolation.heartbeat import beat
from fmu_ctrl.scenario.scenario import Scenario
from fmu_ctrl.sim.recording import Recorder, SimulationResult, checkpoint, end_of_run
from fmu_ctrl.sim.sampled import (
    CHECK_EVERY,
    HELD_INPUT_PLANTS,
    HeldInputPlant,
    sampled_velocity_estimator,
)
from fmu_ctrl.sim.status import Progress, limit_message


def violation(code: int, scenario: Scenario) -> str:
    """Return the message of a limit broken in C, worded as ``command_violation`` words it."""
    key = "max_abs_u" if code == U_EXCEEDED else "max_zeta"
    return limit_message(key, scenario.simulation.limits)


def compiled_row(t: float, terms: list[float], q: list[float], qd: list[float],
                 tau: list[float] | None) -> list[float]:  # fmt: skip
    """Return a results row (``master.column_names`` order) from the C terms of a sample."""
    n = len(q)
    row = [t, *terms[:n], *q, *terms[n : 2 * n], *qd, *terms[2 * n : 3 * n]]
    row += terms[4 * n : 9 * n]  # Psi, u, u_P, u_I, u_D
    if tau is not None:
        row += tau
    return row + terms[9 * n :]  # the scalars, then the controller's own columns


class CompiledSampledRun:
    """One sampled-mode run with the compiled controller (see the module docstring).

    Parameters
    ----------
    scenario, plant, controller, recorder, progress
        As for :class:`fmu_ctrl.sim.sampled.SampledRun`.
    """

    def __init__(
        self,
        scenario: Scenario,
        plant: PlantFMU,
        controller: NussbaumPID,
        recorder: Recorder,
        progress: Progress | None = None,
    ) -> None:
        sim = scenario.simulation
        self.scenario, self.plant = scenario, plant
        self.recorder, self.progress = recorder, progress
        self.h = float(sim.period)
        # The deployment layer's bound on K comes from the design review, as for the Python path.
        law = deployed_controller(scenario, controller)
        kind = (
            CompiledSwitchingPID if isinstance(controller, SignSwitchingPID) else CompiledController
        )
        self.compiled = kind(
            controller, scenario.reference, self.h, sim.limits.max_abs_u, sim.limits.max_zeta,
            sim.one_sample_delay, law.deployment if law else None,
            law.gain_bound if law else math.inf,
        )  # fmt: skip
        self.deployed = law is not None
        self.started = time.perf_counter()
        self.t = 0.0
        self.k = 0
        self.stepper: HeldInputPlant | None = None

    def run(self) -> str:
        """Run to the stop time; return ``""`` or why a limit stopped the run.

        Raises
        ------
        SimulationError
            If the plant fails.
        """
        sim, plant = self.scenario.simulation, self.plant
        kind = HELD_INPUT_PLANTS[plant.interface]
        self.stepper = kind(plant, self.h, sim.substeps, sim.rtol, sim.atol)
        raw = (
            isinstance(plant, CoSimulationPlant)
            and raw_calls_apply(plant)
            and plant.has_velocities
            and self.scenario.plant.velocity_estimator is None
        )
        return self.raw_loop() if raw else self.general_loop()

    def with_deployment(self, row: list[float]) -> list[float]:
        """Return `row` with the deployment layer's columns appended when the layer is on."""
        return row + self.compiled.deployment_row() if self.deployed else row

    def statistics(self) -> dict[str, int]:
        """Return the work counters (none if the plant never started advancing)."""
        return self.stepper.statistics(self.k) if self.stepper is not None else {}

    def raw_loop(self) -> str:
        """Run the sampled loop over raw FMI calls on the plant's own buffers."""
        scenario, plant, recorder = self.scenario, self.plant, self.recorder
        compiled = self.compiled
        sim, h, n = scenario.simulation, self.h, scenario.joints
        total, record_every = round(sim.stop_time / h), round(sim.output_interval / h)
        calls = raw_calls(plant)
        get_real, set_real, do_step = calls.get_real, calls.set_real, calls.do_step
        c = calls.component
        vr_y, n_y, y, vr_u, n_u, u = calls.vr_y, calls.n_y, calls.y, calls.vr_u, calls.n_u, calls.u
        velocities = ctypes.cast(ctypes.byref(y, 8 * n), ctypes.POINTER(ctypes.c_double))
        compiled.read_from(y, velocities, y)
        compiled.write_to(u)
        sample, pointer = compiled.sampler()
        terms = compiled.terms
        step = h / sim.substeps
        starts = [j * step for j in range(sim.substeps)]  # doStep offsets within a period
        tau_offset = 2 * n
        k, t = 0, 0.0
        try:
            for k in range(total + 1):
                t = k * h
                status = get_real(c, vr_y, n_y, y)
                if status > LAST_GOOD_STATUS:
                    raise step_failure(plant, "reading outputs", status, t)
                last = k == total
                if last:
                    compiled.set_advance(False)
                code = sample(pointer, t)
                if code == NONFINITE_MEASUREMENT:
                    refuse_non_finite(y[:], plant.measured_names, "output", plant.path.name, t, [])
                status = set_real(c, vr_u, n_u, u)
                # One test on the common path; the rare cases are sorted out inside.
                if status > LAST_GOOD_STATUS or code or last or k % record_every == 0:
                    if status > LAST_GOOD_STATUS:
                        raise step_failure(plant, "setting inputs", status, t)
                    if k % record_every == 0:
                        if plant.has_torques:
                            get_real(c, vr_y, n_y, y)
                        tau = y[tau_offset : tau_offset + n] if plant.has_torques else None
                        row = compiled_row(t, terms[:], y[:n], y[n : 2 * n], tau)
                        message = recorder.add(self.with_deployment(row))
                        if message:
                            return message
                    if code != OK:
                        return violation(code, scenario)
                    if last:
                        return ""
                for offset in starts:
                    status = do_step(c, t + offset, step, 1)
                    beat()  # the watchdog's progress, the wall-time limit (isolation/heartbeat.py)
                    if status > LAST_GOOD_STATUS:
                        raise step_failure(plant, "fmi2DoStep", status, t + offset)
                if k % CHECK_EVERY == 0:
                    message = checkpoint(self.started, sim.limits, self.progress, t)
                    if message:
                        return message
        finally:
            self.k, self.t = k, t
        return ""

    def general_loop(self) -> str:
        """Run the sampled loop through the plant's methods (any plant, scales, estimators)."""
        scenario, plant, recorder = self.scenario, self.plant, self.recorder
        compiled = self.compiled
        sim, h, n, stepper = scenario.simulation, self.h, scenario.joints, self.stepper
        total, record_every = round(sim.stop_time / h), round(sim.output_interval / h)
        estimator = sampled_velocity_estimator(scenario.plant.velocity_estimator, h)
        terms = compiled.terms
        if estimator is not None:
            estimator.reset(np.array(plant.read_outputs()[:n]))
        k, t = 0, 0.0
        try:
            for k in range(total + 1):
                t = k * h
                measured = plant.read_outputs()
                if not math.isfinite(sum(measured)):  # as SampledRun: the FMU is at fault
                    refuse_non_finite(measured, plant.measured_names, "output", plant.path.name,
                                      t, [])  # fmt: skip
                q = measured[:n]
                qd = estimator.update(np.array(q)).tolist() if estimator else measured[n : 2 * n]
                compiled.q[:], compiled.qd[:] = q, qd
                if k == total:
                    compiled.set_advance(False)
                code = compiled.sample(t)
                stepper.apply(compiled.u[:])
                if k % record_every == 0:
                    row = compiled_row(t, terms[:], q, qd, plant.read_torques())
                    message = recorder.add(self.with_deployment(row))
                    if message:
                        return message
                if code != OK:
                    return violation(code, scenario)
                if k == total:
                    return ""
                stepper.advance(t)
                if k % CHECK_EVERY == 0:
                    message = checkpoint(self.started, sim.limits, self.progress, t)
                    if message:
                        return message
        finally:
            self.k, self.t = k, t
        return ""


def run_sampled_compiled(
    scenario: Scenario,
    plant: PlantFMU,
    controller: NussbaumPID,
    recorder: Recorder,
    progress: Progress | None = None,
) -> SimulationResult:
    """Run sampled mode with the compiled controller (see the module docstring).

    The parameters are those of :class:`CompiledSampledRun`.

    Returns
    -------
    SimulationResult
    """
    run = CompiledSampledRun(scenario, plant, controller, recorder, progress)
    result = end_of_run(run, recorder, plant.identity, progress)
    result.controller_implementation = "compiled"
    if run.deployed:
        result.bounds = run.compiled.deployment_summary()
    return result
