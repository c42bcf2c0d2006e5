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

Where the raw calls apply, whole chunks of steps run in C (:meth:`chunk_loop`,
:mod:`fmu_ctrl.compiled.loop`): on a co-simulation plant, and on a model-exchange
plant, whose periods C then integrates with the settings and
the arithmetic of :class:`~fmu_ctrl.sim.sampled.HeldInputIntegration`'s scipy
dopri5 (``held_dopri5.c``); results.csv is the per-step loop's, byte for byte.
"""

from __future__ import annotations

import ctypes
import math
import os
import time

import numpy as np

from fmu_ctrl.analysis.deployment_setup import deployed_controller
from fmu_ctrl.compiled.computed_torque import CompiledComputedTorque
from fmu_ctrl.compiled.controller import (
    NONFINITE_MEASUREMENT,
    OK,
    U_EXCEEDED,
    CompiledController,
)
from fmu_ctrl.compiled.known_sign import CompiledKnownSignPID
from fmu_ctrl.compiled.layout import placed_row, row_positions
from fmu_ctrl.compiled.loop import (
    BEAT_SECONDS,
    CHUNK_DONE,
    COMMAND,
    FINISHED,
    FIRST_CHUNK,
    GET_FAILED,
    INTEGRATION_FAILED,
    MAX_BEAT_EVERY,
    MODEL_ASKED,
    MODEL_FAILED,
    NONFINITE,
    SET_FAILED,
    STEP_FAILED,
    STOPPED,
    ChunkLoop,
    next_chunk,
)
from fmu_ctrl.compiled.mirrors import LOOP_CALLS
from fmu_ctrl.compiled.switching import CompiledSwitchingPID
from fmu_ctrl.controllers.baselines import ComputedTorque, KnownSignPID
from fmu_ctrl.controllers.deployment import deployment_column_names
from fmu_ctrl.controllers.nussbaum_pid import NussbaumPID
from fmu_ctrl.controllers.sign_switching import SignSwitchingPID
from fmu_ctrl.exceptions import SimulationError
from fmu_ctrl.fmu.non_finite import refuse_non_finite
from fmu_ctrl.fmu.plant import CoSimulationPlant, ModelExchangePlant, PlantFMU, step_end_refusal
from fmu_ctrl.fmu.raw_fmi import (
    LAST_GOOD_STATUS,
    loop_handover,
    raw_calls,
    raw_calls_apply,
    step_failure,
)
from fmu_ctrl.isolation.heartbeat import beat, beats
from fmu_ctrl.scenario.scenario import Scenario
from fmu_ctrl.sim.disturbance import raw_disturbance, unwrapped
from fmu_ctrl.sim.recording import (
    ColumnLayout,
    SimulationResult,
    checkpoint,
    end_of_run,
    extra_columns,
)
from fmu_ctrl.sim.sampled import (
    HELD_INPUT_PLANTS,
    HeldInputIntegration,
    SampledLoop,
    due_checkpoint,
    integration_failure,
    sampled_velocity_estimator,
)
from fmu_ctrl.sim.status import limit_message


def model_call_failure(plant: PlantFMU, call: int, completing: int, status: int) -> SimulationError:
    """Return the error of model-exchange call `call` (``NPID_CALL_*``) that returned `status`.

    Worded as the plant's methods word it: in a right-hand side (``completing`` 0) or
    while the integrator step is completed (1).
    """
    function = list(LOOP_CALLS.values())[call - 1]
    if function == "fmi2CompletedIntegratorStep":
        what = function
    elif completing:
        what = "evaluating outputs"
    else:
        what = "evaluating derivatives" if function == "fmi2GetDerivatives" else "setting states"
    return plant.raw_call_failure(what, function, status)


def violation(code: int, scenario: Scenario) -> str:
    """Return the message of a limit broken in C, worded as ``command_violation`` words it."""
    key = "max_abs_u" if code == U_EXCEEDED else "max_zeta"
    return limit_message(key, scenario.simulation.limits)


#: The C twin of each controller the compiled sampled loops run.
COMPILED_CONTROLLERS: dict[type, type[CompiledController]] = {
    NussbaumPID: CompiledController,
    SignSwitchingPID: CompiledSwitchingPID,
    KnownSignPID: CompiledKnownSignPID,
    ComputedTorque: CompiledComputedTorque,
}


def compiled_columns(scenario: Scenario, torques: bool) -> list[str]:
    """Return the results columns a compiled loop writes (all but ``output.plant_variables``)."""
    names = ColumnLayout(scenario.joints, torques, extra_columns(scenario)).names
    return names[: len(names) - len(scenario.plant.recorded)]


class CompiledSampledRun(SampledLoop):
    """One sampled-mode run with the compiled controller (see the module docstring).

    The parameters are those of :class:`fmu_ctrl.sim.sampled.SampledLoop`.
    """

    def set_up(self) -> None:
        """Set up the controller in C and where its row's values go."""
        scenario, plant, sim = self.scenario, self.plant, self.scenario.simulation
        # The deployment layer's bound on K comes from the design review, as for the Python path.
        law = deployed_controller(scenario, self.controller)
        self.compiled = COMPILED_CONTROLLERS[type(self.controller)](
            self.controller, scenario.reference, self.h, sim.limits.max_abs_u,
            sim.limits.max_zeta, sim.one_sample_delay, law.deployment if law else None,
            law.gain_bound if law else math.inf,
        )  # fmt: skip
        self.deployed = law is not None
        layer = deployment_column_names(scenario.joints) if self.deployed else []
        self.positions = row_positions(
            compiled_columns(scenario, plant.has_torques), scenario.joints,
            self.compiled.own_columns, plant.has_torques, layer,
        )  # fmt: skip
        self.started = time.perf_counter()  # the clock starts once the C side is set up
        self.stopped: BaseException | None = None  # what the loop in C was stopped by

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
        plant, self.disturbance = unwrapped(plant)  # the raw loops add tau_d themselves
        applies = raw_calls_apply(plant)
        raw = isinstance(plant, CoSimulationPlant) and applies
        estimated = self.scenario.plant.velocity_estimator is not None
        measured = plant.has_velocities and not estimated
        velocities = plant.has_velocities or estimated
        chunked = applies and velocities and not os.environ.get(PER_STEP_ENV)
        if chunked and self.recorder.read_extra is None:
            return self.chunk_loop(plant)
        return self.raw_loop(plant) if raw and measured else self.general_loop()

    def row(self, t: float, q: list[float], qd: list[float], tau: list[float] | None) -> list:
        """Return the results row of the last sample, placed from the layout."""
        layer = self.compiled.deployment_row() if self.deployed else []
        values = [t, *self.compiled.terms[:], *q, *qd, *(tau or ()), *layer]
        return placed_row(self.positions, values)

    def result(self) -> SimulationResult:
        """Run to the end; return the result, with the bounds of the layer in C if on."""
        result = end_of_run(self, self.recorder, self.plant.identity, self.progress)
        result.controller_implementation = "compiled"
        result.bounds = self.compiled.deployment_summary() if self.deployed else None
        return result

    def chunk_loop(self, plant: CoSimulationPlant | ModelExchangePlant) -> str:
        """Run the sampled loop in C, a chunk of steps per foreign call (compiled/loop.py)."""
        scenario, sim, h = self.scenario, self.scenario.simulation, self.h
        handover, estimator = loop_handover(plant), scenario.plant.velocity_estimator
        kind = estimator.kind if estimator is not None else None
        # SampledFilteredDerivative's decay, the same expression (tests hold the two loops equal).
        decay = math.exp(-2.0 * math.pi * estimator.cutoff_hz * h) if kind == FILTERED else 0.0
        grid = {"period": h, "substeps": sim.substeps, "total": round(sim.stop_time / h),
                "record_every": round(sim.output_interval / h)}  # fmt: skip
        loop = ChunkLoop(handover, self.compiled, grid, (kind, decay))
        integration = self.stepper if isinstance(self.stepper, HeldInputIntegration) else None
        if integration is not None:  # each period integrated in C, as the stepper would
            loop.integrate_model(integration.states.tolist(), integration.settings())
        qd = loop.qd_estimate if kind else ctypes.byref(handover.y, 8 * scenario.joints)
        self.compiled.read_from(handover.y, qd, handover.y)
        self.compiled.write_to(handover.u)
        if self.disturbance is not None:  # C adds tau_d (npid_loop.c)
            loop.set_disturbance(*self.disturbance.flat())
        layout, limits = self.recorder.layout, sim.limits
        where = (layout.slices["q"].start, layout.slices["u"].start, layout.index("zeta"))
        loop.set_rows(compiled_columns(scenario, plant.has_torques),
                      loop.sources(self.compiled, handover),
                      (*where, limits.max_abs_q, limits.max_abs_u, limits.max_zeta))  # fmt: skip
        if kind is not None:
            loop.start_estimator(plant.read_outputs()[: scenario.joints])
        loop.set_beat(self.beat_callback(loop))
        try:
            return self.run_chunks(loop, grid["total"])
        finally:
            self.k, self.t = loop.loop.k, loop.loop.k * h
            if integration is not None:
                integration.rhs_evaluations = loop.rhs_evaluations

    def beat_callback(self, loop: ChunkLoop) -> object:
        """Return the callback C calls after fmi2DoStep calls: the beats, the wall-time limit.

        Counted and clocked as the per-step loop's ``beat()``; what it raises (wall time, an
        interrupt) is raised again once C has stopped.  ``beat_every`` adapts toward
        BEAT_SECONDS between calls: a slow FMU beats at every doStep, a fast one rarely.
        """
        last = [time.perf_counter()]

        def told(calls: int) -> int:
            try:
                beats(calls)
            except BaseException as exc:  # noqa: BLE001 - raised again after the chunk
                self.stopped = exc
                return 1
            now, every = time.perf_counter(), loop.loop.beat_every
            fast = now - last[0] < BEAT_SECONDS
            loop.loop.beat_every = min(2 * every, MAX_BEAT_EVERY) if fast else max(every // 2, 1)
            last[0] = now
            return 0

        return told

    def run_chunks(self, loop: ChunkLoop, total: int) -> str:
        """Run `loop` to the end in chunks, the Python checks between them; return the ending."""
        chunk, sim = FIRST_CHUNK, self.scenario.simulation
        while True:
            started = time.perf_counter()
            event = loop.run(min(loop.loop.k + chunk, total + 1))
            chunk = next_chunk(chunk, time.perf_counter() - started)
            for row in loop.take_rows():
                message = self.recorder.add(row)
                if message:
                    return message
            beats(loop.take_beat_calls())  # the watchdog's progress, the wall-time limit
            if event != CHUNK_DONE:
                return self.chunk_ending(event, loop)
            message = checkpoint(self.started, sim.limits, self.progress, loop.loop.t)
            if message:
                return message

    def chunk_ending(self, event: int, loop: ChunkLoop) -> str:
        """Return how the run ends at a C loop's `event` (rows already recorded), or raise."""
        state, plant = loop.loop, unwrapped(self.plant)[0]
        if event == FINISHED:
            return ""
        if event == STOPPED and self.stopped is not None:
            raise self.stopped
        if event == COMMAND:
            return violation(state.code, self.scenario)
        if event == NONFINITE:
            y = loop.handover.y[:]
            refuse_non_finite(y, plant.measured_names, "output", plant.path.name, state.t, [])
        failures = {GET_FAILED: ("reading outputs", state.t),
                    SET_FAILED: ("setting inputs", state.t),
                    STEP_FAILED: ("fmi2DoStep", state.t_failed)}  # fmt: skip
        if event in failures:
            function, t = failures[event]
            raise step_failure(plant, function, state.status, t)
        if event == MODEL_FAILED:
            raise model_call_failure(plant, state.failed_call, state.code, state.status)
        if event == INTEGRATION_FAILED:
            raise integration_failure(state.t_failed, self.h, state.code)
        if event == MODEL_ASKED:
            raise step_end_refusal(plant.path.name, state.t_failed, state.code == 1)
        raise SimulationError(f"the compiled loop stopped at t = {state.t:g} with event {event}, "
                              "which the recorder does not confirm")  # fmt: skip

    def raw_loop(self, plant: CoSimulationPlant) -> str:
        """Run the sampled loop over raw FMI calls on the plant's own buffers."""
        scenario, recorder, compiled = self.scenario, self.recorder, self.compiled
        sim, h, n = scenario.simulation, self.h, scenario.joints
        total, record_every = round(sim.stop_time / h), round(sim.output_interval / h)
        calls = raw_calls(plant)
        get_real, set_real, do_step = calls.get_real, calls.set_real, calls.do_step
        c = calls.component
        vr_y, n_y, y, vr_u, n_u, u = calls.vr_y, calls.n_y, calls.y, calls.vr_u, calls.n_u, calls.u
        velocities = ctypes.cast(ctypes.byref(y, 8 * n), ctypes.POINTER(ctypes.c_double))
        compiled.read_from(y, velocities, y)
        feed = raw_disturbance(self.disturbance, calls, compiled)  # None: u straight to the FMU
        sample, pointer = compiled.sampler()
        step = h / sim.substeps
        starts = [j * step for j in range(sim.substeps)]  # doStep offsets within a period
        k, t, tau_offset = 0, 0.0, 2 * n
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
                if feed is not None:
                    feed.write()
                status = set_real(c, vr_u, n_u, u)
                # One test on the common path; the rare cases are sorted out inside.
                if status > LAST_GOOD_STATUS or code or last or k % record_every == 0:
                    if status > LAST_GOOD_STATUS:
                        raise step_failure(plant, "setting inputs", status, t)
                    if k % record_every == 0:
                        if plant.has_torques:
                            get_real(c, vr_y, n_y, y)
                        tau = y[tau_offset : tau_offset + n] if plant.has_torques else None
                        message = recorder.add(self.row(t, y[:n], y[n : 2 * n], tau))
                        if message:
                            return message
                    if code != OK:
                        return violation(code, scenario)
                    if last:
                        return ""
                for offset in starts:
                    if feed is not None and feed.write_step(t + offset, step) > LAST_GOOD_STATUS:
                        raise step_failure(plant, "setting inputs", feed.status, t + offset)
                    status = do_step(c, t + offset, step, 1)
                    beat()  # the watchdog's progress, the wall-time limit (isolation/heartbeat.py)
                    if status > LAST_GOOD_STATUS:
                        raise step_failure(plant, "fmi2DoStep", status, t + offset)
                if message := due_checkpoint(k, self.started, sim.limits, self.progress, t):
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
                    message = recorder.add(self.row(t, q, qd, plant.read_torques()))
                    if message:
                        return message
                if code != OK:
                    return violation(code, scenario)
                if k == total:
                    return ""
                stepper.advance(t)
                if message := due_checkpoint(k, self.started, sim.limits, self.progress, t):
                    return message
        finally:
            self.k, self.t = k, t
        return ""


#: Set (to anything) to run the per-step loops instead of the chunks (to compare them).
PER_STEP_ENV = "FMU_CTRL_PER_STEP_LOOP"
FILTERED = "filtered_derivative"
