"""The co-simulation master: where the plant FMU meets the controller.

Continuous mode integrates one ODE, the FMU's continuous states followed by
the controller's ``[integral of e, psi_hat, zeta]``, with one of scipy's
``solve_ivp`` solver classes.  The master drives the solver one step at a
time (the loop ``solve_ivp`` itself runs) so that it can sample results on a
fixed grid, report progress, and end a diverging or over-long run with what
it has computed so far instead of hanging.
"""

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.integrate import BDF, DOP853, LSODA, RK23, RK45, OdeSolver, Radau

from fmu_ctrl.controller import NussbaumPID
from fmu_ctrl.exceptions import SimulationError
from fmu_ctrl.guards import refuse_non_finite
from fmu_ctrl.nussbaum import nussbaum_function
from fmu_ctrl.plant import FmuIdentity, ModelExchangePlant
from fmu_ctrl.rbf import RBFNetwork
from fmu_ctrl.reference import SinusoidReference
from fmu_ctrl.scenario import Limits, Scenario

SOLVERS: dict[str, type[OdeSolver]] = {
    "LSODA": LSODA,
    "BDF": BDF,
    "Radau": Radau,
    "RK45": RK45,
    "RK23": RK23,
    "DOP853": DOP853,
}

Progress = Callable[[float], None]
RowSink = Callable[[list[float]], None]


@dataclass
class SimulationResult:
    """What a run produced, complete or not.

    Attributes
    ----------
    data : numpy structured array
        One row per output sample, ``time`` first, FMI-style column names.
    status : str
        ``"ok"``, ``"diverged"``, ``"failed"`` or ``"interrupted"``.
    message : str
        Why the run ended (``""`` when it reached the stop time).
    end_time : float
        Simulated time reached.
    solver_stats : dict
        Right-hand-side evaluations, Jacobians, LU decompositions, steps.
    wall_time : float
        Seconds spent in the run.
    fmu : FmuIdentity
        The plant FMU used.
    """

    data: np.ndarray
    status: str
    message: str
    end_time: float
    solver_stats: dict[str, int]
    wall_time: float
    fmu: FmuIdentity
    controller: NussbaumPID = field(repr=False)


def build_controller(scenario: Scenario) -> NussbaumPID:
    """Return the Nussbaum PID a scenario describes.

    Parameters
    ----------
    scenario : Scenario

    Returns
    -------
    NussbaumPID
    """
    c = scenario.controller
    return NussbaumPID(
        joints=scenario.joints,
        gains=c.gains,
        nussbaum=nussbaum_function(c.nussbaum),
        rbf=RBFNetwork.evenly_spaced(c.rbf_nodes, c.rbf_span, c.rbf_width),
        initial_zeta=c.initial_zeta,
    )


def output_times(stop_time: float, interval: float) -> np.ndarray:
    """Return the sample grid 0, h, 2h, ... with the stop time as its last point.

    Parameters
    ----------
    stop_time, interval : float

    Returns
    -------
    ndarray
    """
    # k * h rather than cumulative sums, so the grid has no round-off drift.
    count = math.floor(stop_time / interval * (1.0 + 1e-12))
    grid = np.arange(count + 1) * interval
    if stop_time - grid[-1] > 1e-9 * interval:
        grid = np.append(grid, stop_time)
    return grid


def column_names(joints: int, with_torques: bool) -> list[str]:
    """Return the results columns: ``time``, per-joint signals, then the scalars."""
    per_joint = ["q_d", "q", "qd_d", "qd", "e", "Psi", "u", "u_P", "u_I", "u_D"]
    if with_torques:
        per_joint.append("tau")
    names = ["time"]
    for signal in per_joint:
        names += [f"{signal}[{i}]" for i in range(1, joints + 1)]
    return names + ["zeta", "N", "kappa_Delta", "K_eff", "psi_hat_norm"]


class ClosedLoop:
    """The plant, the controller and the reference wired into one ODE.

    Parameters
    ----------
    plant : ModelExchangePlant
    controller : NussbaumPID
    reference : SinusoidReference
    """

    def __init__(
        self, plant: ModelExchangePlant, controller: NussbaumPID, reference: SinusoidReference
    ) -> None:
        self.plant = plant
        self.controller = controller
        self.reference = reference
        self.n = controller.joints
        self.nx = plant.state_count
        self._dy = np.empty(self.nx + controller.state_size)
        self.fmu_name = plant.path.name

    def initial_state(self) -> np.ndarray:
        """Return y(0): the FMU's initial states, then the controller's."""
        return np.concatenate((self.plant.states(), self.controller.initial_state()))

    def derivative(self, t: float, y: np.ndarray) -> np.ndarray:
        """Return dy/dt: the right-hand side handed to the solver."""
        n, nx = self.n, self.nx
        measured = self.plant.evaluate_outputs(t, y[:nx])
        refuse_non_finite(measured, self.plant.output_names, "output", self.fmu_name, t, [y[:nx]])
        q_ref, qd_ref, _ = self.reference.evaluate(t)
        u, dxi = self.controller.command_and_derivative(
            y[nx:], measured[:n], measured[n : 2 * n], q_ref, qd_ref
        )
        dy = self._dy.copy()
        dy[:nx] = self.plant.derivatives(u)
        refuse_non_finite(dy[:nx], self.plant.derivative_names, "derivative", self.fmu_name, t,
                          [y[:nx], u])  # fmt: skip
        dy[nx:] = dxi
        return dy

    def sample(self, t: float, y: np.ndarray) -> list[float]:
        """Return one results row (see :func:`column_names`) at state y."""
        n, nx = self.n, self.nx
        measured = self.plant.evaluate_outputs(t, y[:nx])
        q, qd = measured[:n].copy(), measured[n : 2 * n].copy()
        q_ref, qd_ref, _ = self.reference.evaluate(t)
        terms = self.controller.terms(y[nx:], q, qd, q_ref, qd_ref)
        self.plant.derivatives(terms.u)
        row = [t, *q_ref, *q, *qd_ref, *qd, *terms.e, *terms.psi, *terms.u]
        row += [*terms.u_p, *terms.u_i, *terms.u_d]
        if self.plant.has_torques:
            row += list(self.plant.read_outputs()[2 * n : 3 * n])
        row += [terms.zeta, terms.nussbaum, terms.kappa_delta, terms.effective_gain]
        row.append(terms.psi_hat_norm)
        return row


def limit_violation(row: list[float], names: list[str], limits: Limits, n: int) -> str:
    """Return why a results row breaks the divergence limits, or ``""``."""
    values = np.asarray(row)
    if not np.all(np.isfinite(values)):
        bad = names[int(np.argmin(np.isfinite(values)))]
        return f"non-finite value in {bad}"
    q = values[1 + n : 1 + 2 * n]
    u = values[1 + 6 * n : 1 + 7 * n]
    zeta = values[names.index("zeta")]
    if np.max(np.abs(q)) > limits.max_abs_q:
        return f"|q| exceeded {limits.max_abs_q:g} rad"
    if np.max(np.abs(u)) > limits.max_abs_u:
        return f"|u| exceeded {limits.max_abs_u:g}"
    if abs(zeta) > limits.max_zeta:
        return f"|zeta| exceeded {limits.max_zeta:g}"
    return ""


def solver_statistics(solver: OdeSolver, steps: int) -> dict[str, int]:
    """Return the solver's work counters."""
    return {
        "nfev": int(solver.nfev),
        "njev": int(solver.njev),
        "nlu": int(solver.nlu),
        "steps": steps,
    }


def simulate(
    scenario: Scenario, progress: Progress | None = None, on_row: RowSink | None = None
) -> SimulationResult:
    """Run a scenario and return its results, complete or partial.

    Parameters
    ----------
    scenario : Scenario
        The validated experiment.
    progress : callable, optional
        Called with the simulated time after each solver step.
    on_row : callable, optional
        Called with each results row as soon as it is sampled (isolation streams them).

    Returns
    -------
    SimulationResult
        ``status`` tells whether it reached the stop time.
    """
    controller = build_controller(scenario)
    with ModelExchangePlant(scenario.plant, scenario.joints) as plant:
        loop = ClosedLoop(plant, controller, scenario.reference)
        return run_continuous(scenario, loop, progress, on_row)


def run_continuous(
    scenario: Scenario,
    loop: ClosedLoop,
    progress: Progress | None = None,
    on_row: RowSink | None = None,
) -> SimulationResult:
    """Integrate the closed loop with the scenario's solver, sampling on the output grid.

    Parameters
    ----------
    scenario : Scenario
    loop : ClosedLoop
    progress : callable, optional
    on_row : callable, optional
        Called with each results row right after it is sampled.

    Returns
    -------
    SimulationResult
    """
    sim = scenario.simulation
    started = time.perf_counter()
    names = column_names(loop.n, loop.plant.has_torques)
    grid = output_times(sim.stop_time, sim.output_interval)
    rows: list[list[float]] = []
    status, message, steps = "ok", "", 0
    solver: Any = None
    try:
        y0 = loop.initial_state()
        rows.append(loop.sample(0.0, y0))
        if on_row is not None:  # reliability hook: stream rows out of an isolated child
            on_row(rows[-1])
        solver = SOLVERS[sim.solver](
            loop.derivative, 0.0, y0, sim.stop_time,
            rtol=sim.rtol, atol=sim.atol, max_step=sim.max_step,
        )  # fmt: skip
        next_sample = 1
        while solver.status == "running" and not message:
            solver.step()
            steps += 1
            if solver.status == "failed":
                status, message = "failed", f"solver {sim.solver} failed: {solver.message}"
                break
            if next_sample < len(grid) and grid[next_sample] <= solver.t:
                interpolant = solver.dense_output()
                while next_sample < len(grid) and grid[next_sample] <= solver.t:
                    t = float(grid[next_sample])
                    rows.append(loop.sample(t, interpolant(t)))
                    if on_row is not None:
                        on_row(rows[-1])
                    next_sample += 1
                    message = limit_violation(rows[-1], names, sim.limits, loop.n)
                    if message:
                        status = "diverged"
                        break
            if not message and not np.all(np.isfinite(solver.y)):
                status, message = "diverged", "non-finite state"
            if not message and time.perf_counter() - started > sim.limits.max_wall_time:
                status = "diverged"
                message = f"wall-time limit of {sim.limits.max_wall_time:g} s reached"
            if progress is not None:
                progress(float(solver.t))
    except KeyboardInterrupt:
        status, message = "interrupted", "interrupted by the user"
    except SimulationError as exc:
        status, message = "failed", str(exc)
    end_time = rows[-1][0] if rows else 0.0
    if message:
        message = f"{message} (stopped at t = {float(solver.t if solver else 0.0):.6g} s)"
    return SimulationResult(
        data=rows_to_array(rows, names),
        status=status,
        message=message,
        end_time=end_time,
        solver_stats=solver_statistics(solver, steps) if solver else {},
        wall_time=time.perf_counter() - started,
        fmu=loop.plant.identity,
        controller=loop.controller,
    )


def rows_to_array(rows: list[list[float]], names: list[str]) -> np.ndarray:
    """Return the sampled rows as a structured array with one float field per column."""
    dtype = np.dtype([(name, np.float64) for name in names])
    table = np.array(rows, dtype=np.float64).reshape(len(rows), len(names))
    return np.rec.fromarrays(table.T, dtype=dtype) if rows else np.zeros(0, dtype=dtype)
