"""Results recording: the column layout, the rows and their limit checks, the packaged result.

:class:`ColumnLayout` is the one place that knows where each signal's columns
are; the rows, the limit checks and the isolation parent read positions from
it rather than computing offsets of their own.
"""

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from fmu_ctrl.controllers.deployment import deployment_column_names
from fmu_ctrl.controllers.nussbaum_pid import ControlTerms
from fmu_ctrl.controllers.sign_switching import switching_column_names
from fmu_ctrl.exceptions import ScenarioError
from fmu_ctrl.fmu.identity import FmuIdentity
from fmu_ctrl.scenario.scenario import Limits, Scenario
from fmu_ctrl.sim.status import Progress, RunStatus, limit_message, loop_ending

RowSink = Callable[[list[float]], None]

#: Per-joint signals in column order (``tau`` only when the plant reports torques).
PER_JOINT = ("q_d", "q", "qd_d", "qd", "e", "Psi", "u", "u_P", "u_I", "u_D", "tau")
#: Scalar signals after the per-joint ones.
SCALARS = ("zeta", "N", "kappa_Delta", "K_eff", "psi_hat_norm")


@dataclass(frozen=True)
class ColumnLayout:
    """Where each signal's columns are in a results row.

    Parameters
    ----------
    joints : int
        Number of joints n.
    with_torques : bool
        Whether the rows carry the plant's ``tau[i]`` columns.
    extra : tuple of str, optional
        Columns appended after the scalars (the deployment layer's).
    """

    joints: int
    with_torques: bool
    extra: tuple[str, ...] = ()
    names: list[str] = field(init=False)
    slices: dict[str, slice] = field(init=False)

    def __post_init__(self) -> None:
        n = self.joints
        per_joint = PER_JOINT if self.with_torques else PER_JOINT[:-1]
        names, slices = ["time"], {}
        for signal in per_joint:
            slices[signal] = slice(len(names), len(names) + n)
            names += [f"{signal}[{i}]" for i in range(1, n + 1)]
        for signal in SCALARS:
            slices[signal] = slice(len(names), len(names) + 1)
            names.append(signal)
        names += self.extra
        object.__setattr__(self, "names", names)
        object.__setattr__(self, "slices", slices)

    def index(self, scalar: str) -> int:
        """Return the column of a scalar signal (``"zeta"``...)."""
        return self.slices[scalar].start


def extra_columns(scenario: Scenario) -> tuple[str, ...]:
    """Return the results columns after the scalars.

    The controller's own, the layer's, then the FMU variables of
    ``output.plant_variables`` (read by :class:`Recorder`).
    """
    n, controller = scenario.joints, scenario.controller
    own = switching_column_names(n) if controller.switching is not None else []
    layer = deployment_column_names(n) if controller.deployment is not None else []
    return (*own, *layer, *scenario.plant.recorded)


def check_recorded_columns(scenario: Scenario, with_torques: bool) -> None:
    """Refuse an ``output.plant_variables`` name that is a results column already.

    Raises
    ------
    ScenarioError
        Naming ``output.plant_variables[i]``.
    """
    layout = ColumnLayout(scenario.joints, with_torques, extra_columns(scenario))
    recorded = scenario.plant.recorded
    taken = layout.names[: len(layout.names) - len(recorded)]
    for i, name in enumerate(recorded):
        if name in taken:
            raise ScenarioError(scenario.source, f"output.plant_variables[{i}]",
                                f"{name!r} is a results column already")  # fmt: skip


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


def results_row(
    t: float,
    q_ref: Sequence[float],
    q: Sequence[float],
    qd_ref: Sequence[float],
    qd: Sequence[float],
    terms: ControlTerms,
    tau: Sequence[float] | None,
) -> list[float]:
    """Return one results row in the order of :class:`ColumnLayout`."""
    row = [t, *q_ref, *q, *qd_ref, *qd]
    for part in (terms.e, terms.psi, terms.u, terms.u_p, terms.u_i, terms.u_d):
        row += part.tolist()  # Python floats: the limit checks and the CSV read them one by one
    if tau is not None:
        row += list(tau)
    row += [terms.zeta, terms.nussbaum, terms.kappa_delta, terms.effective_gain]
    row.append(terms.psi_hat_norm)
    row += terms.extra  # the controller's own columns (ColumnLayout.extra lists them first)
    return row


class Recorder:
    """The sampled rows of a run, checked against the divergence limits as they come.

    Parameters
    ----------
    layout : ColumnLayout
        Where the columns are.
    limits : Limits
        Divergence limits.
    on_row : callable, optional
        Called with each row as it is recorded (e.g. to stream it to a parent process).
    read_extra : callable, optional
        Returns the last columns of a row (``output.plant_variables``), read from the
        plant as each row is added: the loops add a row at the state it describes.
    """

    def __init__(
        self,
        layout: ColumnLayout,
        limits: Limits,
        on_row: RowSink | None = None,
        read_extra: Callable[[], list[float]] | None = None,
    ) -> None:
        self.layout = layout
        self.limits = limits
        self.on_row = on_row
        self.read_extra = read_extra
        self.rows: list[list[float]] = []
        self._q = layout.slices["q"]
        self._u = layout.slices["u"]
        self._zeta = layout.index("zeta")

    def add(self, row: list[float]) -> str:
        """Record a row; return why it breaks the limits, or ``""``."""
        if self.read_extra is not None:
            row = row + self.read_extra()
        self.rows.append(row)
        if self.on_row is not None:
            self.on_row(row)
        return self.limit_violation(row)

    def limit_violation(self, row: list[float]) -> str:
        """Return why a results row breaks the divergence limits, or ``""``."""
        limits = self.limits
        finite = list(map(math.isfinite, row))  # on floats: a row is a few tens of values
        if not all(finite):
            return f"non-finite value in {self.layout.names[finite.index(False)]}"
        if max(map(abs, row[self._q])) > limits.max_abs_q:
            return limit_message("max_abs_q", limits)
        if max(map(abs, row[self._u])) > limits.max_abs_u:
            return limit_message("max_abs_u", limits)
        if abs(row[self._zeta]) > limits.max_zeta:
            return limit_message("max_zeta", limits)
        return ""

    def array(self) -> np.ndarray:
        """Return the rows as a structured array."""
        return rows_to_array(self.rows, self.layout.names)


def command_violation(u: Sequence[float], xi: Sequence[float], limits: Limits) -> str:
    """Return why a control step breaks the |u| or zeta limit, or ``""`` (cheap: every step)."""
    bound = limits.max_abs_u
    if not all(-bound <= v <= bound for v in u):  # a NaN fails both comparisons
        return limit_message("max_abs_u", limits)
    if not abs(xi[-1]) <= limits.max_zeta:
        return limit_message("max_zeta", limits)
    return ""


def wall_time_exceeded(started: float, limits: Limits) -> str:
    """Return a message if the run has used up its wall-clock budget, else ``""``."""
    if time.perf_counter() - started > limits.max_wall_time:
        return limit_message("max_wall_time", limits)
    return ""


def checkpoint(started: float, limits: Limits, progress: Progress | None, t: float) -> str:
    """Return the wall-time message at a periodic check of a loop, else report `t` and ``""``."""
    message = wall_time_exceeded(started, limits)
    if not message and progress is not None:
        progress(t)
    return message


def rows_to_array(rows: list[list[float]], names: list[str]) -> np.ndarray:
    """Return the sampled rows as a structured array with one float field per column."""
    dtype = np.dtype([(name, np.float64) for name in names])
    table = np.array(rows, dtype=np.float64).reshape(len(rows), len(names))
    return np.rec.fromarrays(table.T, dtype=dtype) if rows else np.zeros(0, dtype=dtype)


@dataclass
class SimulationResult:
    """What a run produced, complete or not.

    Attributes
    ----------
    data : numpy structured array
        One row per output sample, ``time`` first, FMI-style column names.
    status : RunStatus
        ``"ok"``, ``"diverged"``, ``"failed"`` or ``"interrupted"`` (a str enum).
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
    bounds : dict or None
        With the deployment layer: the enforced gain bound and the fraction of
        control steps at each bound (``DeployedController.summary``).
    warnings : tuple of str
        The run's warnings about its mapping (:mod:`fmu_ctrl.fmu.units`), for the summary.
    """

    data: np.ndarray
    status: RunStatus
    message: str
    end_time: float
    solver_stats: dict[str, int]
    wall_time: float
    fmu: FmuIdentity
    bounds: dict[str, Any] | None = None
    warnings: tuple[str, ...] = ()
    controller_implementation: str = "python"  # or "compiled" (either mode)

    def to_pandas(self) -> Any:
        """Return the rows as a :class:`pandas.DataFrame`, the columns of results.csv.

        pandas is optional: it is imported here, on first use.  ``time`` is a
        column, as in results.csv; the run's ``status``, ``message`` and
        ``end_time`` are in the frame's ``attrs``.

        Returns
        -------
        pandas.DataFrame

        Raises
        ------
        ImportError
            When pandas is not installed, saying how to install it.
        """
        try:
            import pandas
        except ImportError:
            raise ImportError(
                "SimulationResult.to_pandas() needs pandas, which fmu-ctrl does not require: "
                "pip install pandas"
            ) from None
        frame = pandas.DataFrame({name: self.data[name] for name in self.data.dtype.names})
        status = RunStatus(self.status).value
        frame.attrs.update(status=status, message=self.message, end_time=self.end_time)
        return frame


class Loop(Protocol):
    """What :func:`end_of_run` needs of a simulation loop."""

    started: float  #: perf_counter() when the run started
    t: float  #: simulated time reached so far

    def run(self) -> str:
        """Run to the stop time; return ``""`` or why a limit stopped it (:func:`loop_ending`)."""

    def statistics(self) -> dict[str, int]:
        """Return the loop's work counters."""


def end_of_run(
    loop: Loop, recorder: Recorder, fmu: FmuIdentity, progress: Progress | None
) -> SimulationResult:
    """Run a loop and package its rows and how it ended: the one ending of both loops.

    Parameters
    ----------
    loop : Loop
    recorder : Recorder
        Holds the rows the loop sampled.
    fmu : FmuIdentity
        The plant the loop ran.
    progress : callable, optional
        Told the time reached, once more at the end.

    Returns
    -------
    SimulationResult
    """
    status, message = loop_ending(loop.run)
    if progress is not None:
        progress(loop.t)
    rows = recorder.rows
    if message:
        message = f"{message} (stopped at t = {loop.t:.6g} s)"
    return SimulationResult(
        data=recorder.array(),
        status=status,
        message=message,
        end_time=rows[-1][0] if rows else 0.0,
        solver_stats=loop.statistics(),
        wall_time=time.perf_counter() - loop.started,
        fmu=fmu,
    )
