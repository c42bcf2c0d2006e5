"""Continuous mode: the plant's and the controller's states integrated as one ODE.

The ODE holds the FMU's continuous states followed by the controller's
``[integral of e, psi_hat, zeta]`` (and a velocity filter's states, if any),
integrated with one of scipy's ``solve_ivp`` solver classes.  The loop drives
the solver one step at a time (the loop ``solve_ivp`` itself runs) so that it
can sample results on a fixed grid, report progress, and end a diverging or
over-long run with what it has computed so far instead of hanging.
"""

import math
import time
from typing import Any

import numpy as np
from scipy.integrate import BDF, DOP853, LSODA, RK23, RK45, OdeSolver, Radau

from fmu_ctrl.controllers.estimation import FilteredDerivative
from fmu_ctrl.controllers.jacobian import ControllerJacobian, controller_jacobian
from fmu_ctrl.controllers.nussbaum_pid import NussbaumPID
from fmu_ctrl.controllers.reference import SinusoidReference
from fmu_ctrl.controllers.sign_switching import SignSwitchingPID, first_switch_time
from fmu_ctrl.exceptions import SimulationError
from fmu_ctrl.fmu.non_finite import refuse_non_finite
from fmu_ctrl.fmu.plant import ModelExchangePlant
from fmu_ctrl.scenario.scenario import Scenario, VelocityEstimator
from fmu_ctrl.sim.recording import (
    Recorder,
    SimulationResult,
    end_of_run,
    output_times,
    results_row,
    wall_time_exceeded,
)
from fmu_ctrl.sim.status import Progress

SOLVERS: dict[str, type[OdeSolver]] = {
    "LSODA": LSODA,
    "BDF": BDF,
    "Radau": Radau,
    "RK45": RK45,
    "RK23": RK23,
    "DOP853": DOP853,
}

#: The solvers that take a Jacobian (implicit methods).
STIFF_SOLVERS = frozenset({"LSODA", "BDF", "Radau"})

# Forward-difference step of the FMU columns relative to the state's size: the
# square root of the machine epsilon balances truncation against rounding.
FD_STEP = float(np.sqrt(np.finfo(float).eps))

#: Relative precision of a located sign-switch time (docs/theory.md §11).
SWITCH_TIME_TOLERANCE = 1e-12


class ClosedLoop:
    """A model-exchange plant, the controller and the reference wired into one ODE.

    y = [plant states, controller states, velocity-filter states (if any)].

    Parameters
    ----------
    plant : ModelExchangePlant
    controller : NussbaumPID
    reference : SinusoidReference
    estimator : VelocityEstimator or None
        A filtered derivative when the plant measures positions only.
    """

    def __init__(
        self,
        plant: ModelExchangePlant,
        controller: NussbaumPID,
        reference: SinusoidReference,
        estimator: VelocityEstimator | None = None,
    ) -> None:
        self.plant = plant
        self.controller = controller
        self.reference = reference
        self.n = controller.joints
        self.nx = plant.state_count
        self.nc = controller.state_size
        self.filter = FilteredDerivative(estimator.cutoff_hz) if estimator else None
        self.fmu_name = plant.path.name

    #: Which controller computes the right-hand side (the summary's ``controller_implementation``).
    implementation = "python"

    def initial_state(self) -> np.ndarray:
        """Return y(0): the FMU's initial states, the controller's, the filter's at rest."""
        x0 = self.plant.states()
        parts = [x0, self.controller.initial_state()]
        if self.filter is not None:
            q0 = self.plant.evaluate_outputs(0.0, x0)[: self.n]
            parts.append(self.filter.initial_state(q0))
        y0 = np.concatenate(parts)
        if self.switching:  # its monitor starts from the first measurement
            q, qd = self.measure(0.0, y0)
            xi = y0[self.nx : self.nx + self.nc].tolist()
            started = self.controller.started(xi, q, qd, *self.reference.evaluate_floats(0.0))
            y0[self.nx : self.nx + self.nc] = started
        return y0

    @property
    def switching(self) -> bool:
        """Whether the controller switches signs (events the run must locate)."""
        return isinstance(self.controller, SignSwitchingPID)

    def switch_margin(self, t: float, y: np.ndarray) -> float:
        """Return the largest switch margin at (t, y): >= 0 when a sign switch is due."""
        q, qd = self.measure(t, y)
        xi = y[self.nx : self.nx + self.nc].tolist()
        return max(self.controller.switch_margins(xi, q, qd, *self.reference.evaluate_floats(t)))

    def switched_state(self, t: float, y: np.ndarray) -> np.ndarray:
        """Return y after the sign switches due at (t, y)."""
        q, qd = self.measure(t, y)
        nx, nc = self.nx, self.nc
        xi = y[nx : nx + nc].tolist()
        references = self.reference.evaluate_floats(t)
        margins = self.controller.switch_margins(xi, q, qd, *references)
        due = [i for i, m in enumerate(margins) if m >= 0.0]
        y = y.copy()
        y[nx : nx + nc] = self.controller.switched(xi, due, q, qd, *references)
        return y

    def measure(self, t: float, y: np.ndarray) -> tuple[list[float], list[float]]:
        """Return q and q_dot (measured or filtered) at (t, y)."""
        n, nx = self.n, self.nx
        measured = self.plant.evaluate_outputs(t, y[:nx])
        refuse_non_finite(measured, self.plant.measured_names, "output", self.fmu_name, t, [y[:nx]])
        q = measured[:n]
        if self.filter is None:
            return q, measured[n : 2 * n]
        return q, self.filter.velocity(np.array(q), y[nx + self.nc :]).tolist()

    def derivative(self, t: float, y: np.ndarray) -> np.ndarray:
        """Return dy/dt: the right-hand side handed to the solver.

        The hot path of continuous mode: values travel as lists of floats
        (see :meth:`NussbaumPID.evaluate`) and become one new array at the end,
        which the solver may keep.
        """
        nx, nc = self.nx, self.nc
        q, qd = self.measure(t, y)
        q_ref, qd_ref = self.reference.evaluate_floats(t)
        u, dxi = self.controller.evaluate(y[nx : nx + nc].tolist(), q, qd, q_ref, qd_ref)
        dx = self.plant.derivatives(u)
        refuse_non_finite(dx, self.plant.derivative_names, "derivative", self.fmu_name, t,
                          [y[:nx], u])  # fmt: skip
        dy = dx + dxi
        if self.filter is not None:
            dy += qd
        return np.array(dy)

    @property
    def has_jacobian(self) -> bool:
        """Whether :meth:`jacobian` applies: the Nussbaum PID's closed form, no velocity filter.

        A baseline controller (fmu_ctrl.controllers.baselines) leaves the Jacobian to the
        solver's finite differences; a filter's states are not in the closed form.
        """
        return self.filter is None and isinstance(self.controller, NussbaumPID)

    def jacobian(self, t: float, y: np.ndarray) -> np.ndarray:
        """Return d(dy/dt)/dy: the controller's blocks in closed form, the FMU's by differences.

        The FMU is a black box (the built-in plant does not provide directional
        derivatives), so its columns are forward differences
        (:meth:`plant_sensitivities`); the controller's blocks come from
        :func:`~fmu_ctrl.controllers.jacobian.controller_jacobian` and are
        chained through them.  nx + n + 1 FMU evaluations instead of the
        nx + nc right-hand sides the solver would difference otherwise.
        """
        nx, nc, n = self.nx, self.nc, self.n
        u, c = self.command_and_blocks(t, y)
        dh_dx, df_dx, df_du = self.plant_sensitivities(t, y[:nx], u)
        dq_dx, dqd_dx = dh_dx[:n], dh_dx[n:]
        jac = np.empty((nx + nc, nx + nc))
        jac[:nx, :nx] = df_dx + df_du @ (c.du_dq @ dq_dx + c.du_dqd @ dqd_dx)
        jac[:nx, nx:] = df_du @ c.du_dxi
        jac[nx:, :nx] = c.dxi_dq @ dq_dx + c.dxi_dqd @ dqd_dx
        jac[nx:, nx:] = c.dxi_dxi
        return jac

    def command_and_blocks(self, t: float, y: np.ndarray) -> tuple[list[float], ControllerJacobian]:
        """Return the command u at (t, y) and the controller's partial derivatives there."""
        nx, nc, n = self.nx, self.nc, self.n
        xi = y[nx : nx + nc]
        measured = np.array(self.plant.evaluate_outputs(t, y[:nx])[: 2 * n])
        q, qd = measured[:n], measured[n:]
        q_ref, qd_ref = self.reference.evaluate_floats(t)
        u = self.controller.evaluate(xi.tolist(), q.tolist(), qd.tolist(), q_ref, qd_ref)[0]
        blocks = controller_jacobian(self.controller, xi, q, qd, np.array(q_ref), np.array(qd_ref))
        return u, blocks

    def plant_sensitivities(
        self, t: float, x: np.ndarray, u: list[float]
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return d[q, q_dot]/dx, df/dx and df/du of the FMU at (t, x, u), by forward differences.

        One evaluation per plant state (outputs and derivatives at the held
        command) and one per command input (:meth:`plant_point`).
        """
        nx, n = self.nx, self.n
        measured, f = self.plant_point(t, x, u)
        dh_dx, df_dx = np.empty((2 * n, nx)), np.empty((nx, nx))
        for j in range(nx):
            shifted = x.copy()
            step = FD_STEP * max(1.0, abs(x[j]))
            shifted[j] += step
            h, f_shifted = self.plant_point(t, shifted, u)
            dh_dx[:, j] = (h - measured) / step
            df_dx[:, j] = (f_shifted - f) / step
        df_du = np.empty((nx, n))
        for k in range(n):
            nudged = list(u)
            step = FD_STEP * max(1.0, abs(u[k]))
            nudged[k] += step
            df_du[:, k] = (self.plant_point(t, x, nudged)[1] - f) / step
        return dh_dx, df_dx, df_du

    def plant_point(self, t: float, x: np.ndarray, u: list[float]) -> tuple[np.ndarray, np.ndarray]:
        """Return the FMU's measured [q, q_dot] and its dx/dt at (t, x) under the command u."""
        measured = self.plant.evaluate_outputs(t, x)[: 2 * self.n]
        return np.array(measured), np.array(self.plant.derivatives(u))

    def completed_integrator_step(self, t: float, x: np.ndarray) -> None:
        """Tell the FMU an integrator step ended at (t, x), as FMI requires."""
        self.plant.completed_integrator_step(t, x)

    def sample(self, t: float, y: np.ndarray) -> list[float]:
        """Return one results row (see :class:`~fmu_ctrl.sim.recording.ColumnLayout`) at state y."""
        nx, nc = self.nx, self.nc
        q, qd = self.measure(t, y)
        q_ref, qd_ref = self.reference.evaluate_floats(t)
        terms = self.controller.terms(y[nx : nx + nc], q, qd, q_ref, qd_ref)
        self.plant.derivatives(terms.u)
        return results_row(t, q_ref, q, qd_ref, qd, terms, self.plant.read_torques())


class ContinuousRun:
    """One continuous-mode run: the solver stepped to the stop time, rows sampled on the grid.

    Parameters
    ----------
    scenario : Scenario
    loop : ClosedLoop
    recorder : Recorder
    progress : callable, optional
    """

    def __init__(
        self,
        scenario: Scenario,
        loop: ClosedLoop,
        recorder: Recorder,
        progress: Progress | None = None,
    ) -> None:
        self.simulation = scenario.simulation
        self.loop = loop
        self.recorder = recorder
        self.progress = progress
        self.started = time.perf_counter()
        self.t = 0.0
        self.steps = 0
        self.solver: Any = None

    def run(self) -> str:
        """Integrate to the stop time; return ``""`` or why a limit stopped the run.

        Raises
        ------
        SimulationError
            If the solver or the plant fails.
        """
        sim, loop, recorder = self.simulation, self.loop, self.recorder
        grid = output_times(sim.stop_time, sim.output_interval)
        y0 = loop.initial_state()
        message = recorder.add(loop.sample(0.0, y0))
        solver = self.solver = self.new_solver(0.0, y0)
        next_sample = 1
        while solver.status == "running" and not message:
            t_before = float(solver.t)
            why = solver.step()  # scipy's OdeSolver says why it failed here, nowhere else
            self.steps += 1
            self.t = t_now = float(solver.t)
            if solver.status == "failed":
                raise SimulationError(f"solver {sim.solver} failed: {why}")
            # One sum on the common path: finite unless a state is not (or it overflows).
            if not math.isfinite(solver.y.sum()) and not np.all(np.isfinite(solver.y)):
                return "non-finite state"
            switch_at = self.switch_time(t_before, t_now) if loop.switching else None
            if switch_at is not None:
                self.t = t_now = switch_at
            else:
                loop.completed_integrator_step(t_now, solver.y[: loop.nx])
            if next_sample < len(grid) and grid[next_sample] <= t_now:
                # Every output time of this step from one evaluation of the interpolant;
                # a time at the switch itself is sampled after it, from the new solver.
                side = "left" if switch_at is not None else "right"
                last = int(np.searchsorted(grid, t_now, side=side))
                times = grid[next_sample:last]
                states = solver.dense_output()(times).T if len(times) else []
                for t, y in zip(times.tolist(), states, strict=True):
                    message = recorder.add(loop.sample(t, y))
                    next_sample += 1
                    if message:
                        break
            if switch_at is not None and not message:
                y_switch = loop.switched_state(switch_at, solver.dense_output()(switch_at))
                solver = self.solver = self.new_solver(switch_at, y_switch, self.solver)
            if not message:
                message = wall_time_exceeded(self.started, sim.limits)
            if self.progress is not None:
                self.progress(t_now)
        return message

    def new_solver(self, t0: float, y0: np.ndarray, previous: Any = None) -> OdeSolver:
        """Return the scenario's solver started at (t0, y0), e.g. again after a sign switch.

        The counters of a `previous` solver carry over, so the statistics cover the run.
        """
        sim, loop = self.simulation, self.loop
        # scipy's stiff solvers take jac=; the explicit ones refuse unknown options.
        jac = {"jac": loop.jacobian} if sim.solver in STIFF_SOLVERS and loop.has_jacobian else {}
        solver = SOLVERS[sim.solver](
            loop.derivative, t0, y0, sim.stop_time,
            rtol=sim.rtol, atol=sim.atol, max_step=sim.max_step, **jac,
        )  # fmt: skip
        if previous is not None:
            for counter in ("nfev", "njev", "nlu"):
                setattr(solver, counter, getattr(solver, counter) + getattr(previous, counter))
        return solver

    def switch_time(self, t_before: float, t_now: float) -> float | None:
        """Return when in (t_before, t_now] the first sign switch falls due, None if none does.

        The margin is checked at the step's end; a switch due there is located on
        the step's interpolant by bisection (a switch and back within one step
        would be missed: the solver's steps are far shorter than the monitor's tau).
        """
        dense = self.solver.dense_output()
        loop = self.loop
        if loop.switch_margin(t_now, self.solver.y) < 0.0:
            return None
        return first_switch_time(
            t_before, t_now, lambda t: loop.switch_margin(t, dense(t)), SWITCH_TIME_TOLERANCE
        )

    def statistics(self) -> dict[str, int]:
        """Return the solver's work counters (none if it never started)."""
        return solver_statistics(self.solver, self.steps) if self.solver is not None else {}

    def result(self) -> SimulationResult:
        """Run to the end; return the result and which implementation ran the law."""
        result = end_of_run(self, self.recorder, self.loop.plant.identity, self.progress)
        result.controller_implementation = self.loop.implementation
        return result


def solver_statistics(solver: OdeSolver, steps: int) -> dict[str, int]:
    """Return the solver's work counters."""
    return {
        "nfev": int(solver.nfev),
        "njev": int(solver.njev),
        "nlu": int(solver.nlu),
        "steps": steps,
    }
