"""What a run can afford and represent: bounds checked before anything runs.

The schema accepts any positive number, but a ``stop_time`` of 1e12 with an
``output_interval`` of 0.01 asks for an output grid of terabytes, 1e6 RBF
nodes for an LSODA Jacobian of 7 TiB, a width of 5e-324 for a division by
zero, and gamma = 1e308 for gains no double can hold.  :func:`check_bounds`
refuses them with one line naming the field.  It runs in one step,
:func:`ready_to_run`, after the run's overrides (the command line's
``--stop-time``, ``--max-*`` and ``--compile-sources``): the library's
:func:`fmu_ctrl.sim.master.simulate` calls it on every scenario it runs (a sweep
worker's too), ``fmu-ctrl validate`` and ``simulate`` call it on the file, and a
sweep on each run it expands, so all of them accept exactly the same scenarios.
:func:`fmu_ctrl.scenario.scenario.load_scenario` does not: a scenario loaded is
not yet run, and its limits may still be raised.

Memory is estimated from what the run holds at once: every output row (as
Python floats in the recorder, then as an array and as CSV text) and the
solver's matrices (an implicit solver keeps an N x N Jacobian, and BDF and
Radau their factorisations, for N continuous states).  The bound is
``limits.max_memory_mib`` (``--max-memory``); the sampled loop's number of
FMU steps is bounded by ``limits.max_fmu_steps`` (``--max-fmu-steps``).
"""

import math
import sys
from dataclasses import replace

from fmu_ctrl.exceptions import ScenarioError
from fmu_ctrl.scenario.inputs_config import check_table_coverage
from fmu_ctrl.scenario.scenario import CO_SIMULATION, ControllerConfig, Scenario, archive_limits
from fmu_ctrl.sim.recording import ColumnLayout, extra_columns

#: Bytes one results value costs while a run is written: a Python float in a
#: list (8 + 24), its array copy (8) and its CSV text (up to 25).
BYTES_PER_VALUE = 65

#: N x N double matrices an implicit solver keeps (Jacobian and factorisations).
SOLVER_MATRICES = {"LSODA": 2, "BDF": 3, "Radau": 5}

#: Smallest RBF width: below it 1 / width**2 is not a finite double.
MIN_RBF_WIDTH = 1e-150

MIB = 1 << 20


#: Finest time the run resolves [s]: a shorter stop time, interval or period leaves the
#: solver stepping in place (5e-324 s spun until the wall-time limit).
MIN_TIME = 1e-9

#: Largest Nussbaum PID gain (alpha, adaptation_gain, k_delta): 1/eps of a double.  A
#: gain times an O(1) signal beyond it leaves every O(1) term of the same sum (the
#: arm's dynamics, the reference) below rounding, so the run no longer integrates the
#: loop the scenario describes; alpha = 1e200 kept a 1 s run in LSODA past 120 s.
MAX_GAIN = 1.0 / sys.float_info.epsilon


def output_rows(stop_time: float, interval: float) -> float:
    """Return the number of output samples: the grid 0, h, 2h, ... and the stop time.

    Infinite when the ratio overflows (``--stop-time 1e308`` over 1e-3).
    """
    ratio = stop_time / interval
    return math.floor(ratio) + 2 if math.isfinite(ratio) else math.inf


def result_columns(scenario: Scenario) -> int:
    """Return the number of results columns: the recording's layout, every column counted.

    The layout of :mod:`fmu_ctrl.sim.recording` (``tau`` when torques are mapped,
    the controller's and the deployment layer's columns, ``output.plant_variables``).
    """
    extra = extra_columns(scenario)
    return len(ColumnLayout(scenario.joints, bool(scenario.plant.torques), extra).names)


def continuous_states(scenario: Scenario) -> int:
    """Return an estimate of the continuous states: the arm's 2n, the controller's, a filter's."""
    n = scenario.joints
    filtered = n if scenario.plant.velocity_estimator is not None else 0
    return 2 * n + n + scenario.controller.rbf_nodes + 1 + filtered


def memory_estimate(scenario: Scenario) -> tuple[float, float, str]:
    """Return the bytes the output rows and the solver's matrices need, and what they are."""
    sim = scenario.simulation
    rows = output_rows(sim.stop_time, sim.output_interval)
    columns = result_columns(scenario)
    rows_bytes = float(rows) * columns * BYTES_PER_VALUE
    what = f"{rows:.4g} output rows x {columns} columns"
    solver_bytes = 0.0
    if sim.mode == "continuous" and sim.solver in SOLVER_MATRICES:
        states = continuous_states(scenario)
        solver_bytes = SOLVER_MATRICES[sim.solver] * float(states) ** 2 * 8
        what += f" and {sim.solver}'s {states} x {states} matrices"
    return rows_bytes, solver_bytes, what


def check_bounds(scenario: Scenario, stop_field: str = "simulation.stop_time") -> None:
    """Refuse a scenario the run cannot afford or represent.

    Parameters
    ----------
    scenario : Scenario
        A scenario that passed the schema and the cross-field checks.
    stop_field : str
        Where the stop time came from, for messages (``"--stop-time"`` when overridden).

    Raises
    ------
    ScenarioError
        Naming the field and the bound.
    """
    sim = scenario.simulation
    check_representable(scenario)
    check_table_coverage(scenario, stop_field)  # a table must cover a --stop-time too
    if sim.mode == "sampled":
        check_sampled_grid(scenario, stop_field)
    rows_bytes, solver_bytes, what = memory_estimate(scenario)
    needed, allowed = rows_bytes + solver_bytes, sim.limits.max_memory_mib * MIB
    if needed > allowed:
        field = "controller.rbf.nodes" if solver_bytes > rows_bytes else stop_field
        raise ScenarioError(
            scenario.source, field, f"the run needs about {needed / MIB:.3g} MiB ({what}), "
            f"more than limits.max_memory_mib = {sim.limits.max_memory_mib:g} (raise it in "
            "simulation.limits or with --max-memory)",
        )  # fmt: skip


def check_sampled_grid(scenario: Scenario, stop_field: str) -> None:
    """Refuse a stop time that is not a whole number of periods, and too many FMU steps."""
    source, sim = scenario.source, scenario.simulation
    period = float(sim.period)
    if period > sim.stop_time:
        raise ScenarioError(source, "simulation.period", f"is longer than {stop_field}")
    periods = sim.stop_time / period
    if abs(periods - round(periods)) > 1e-9 * periods:
        raise ScenarioError(
            source, stop_field, f"must be a whole multiple of simulation.period {period:g}"
        )
    per_period = sim.substeps if scenario.plant.interface == CO_SIMULATION else 1
    steps = round(periods) * per_period
    if steps > sim.limits.max_fmu_steps:
        raise ScenarioError(
            source, stop_field, f"needs {steps:.4g} FMU steps ({round(periods):.4g} periods x "
            f"{per_period} substeps), more than limits.max_fmu_steps = "
            f"{sim.limits.max_fmu_steps:g} (raise it in simulation.limits or with --max-fmu-steps)",
        )  # fmt: skip


def check_representable(scenario: Scenario) -> None:
    """Refuse numbers whose derived quantities are not finite doubles, and times too fine."""
    source, c, sim = scenario.source, scenario.controller, scenario.simulation
    times = {"simulation.stop_time": sim.stop_time}
    times["simulation.output_interval"] = sim.output_interval
    if sim.mode == "sampled":
        times["simulation.period"] = float(sim.period)
    for name, value in times.items():
        if value < MIN_TIME:
            raise ScenarioError(
                source, name, f"{value:g} s is shorter than {MIN_TIME:g} s, the finest time a "
                "run resolves",
            )  # fmt: skip
    if c.rbf_width < MIN_RBF_WIDTH:
        raise ScenarioError(
            source, "controller.rbf.width",
            f"{c.rbf_width:g} is too small: 1/width^2 must be a finite number "
            f"(at least {MIN_RBF_WIDTH:g})",
        )  # fmt: skip
    check_gain_sizes(scenario)
    linked = linked_pair(c)
    reason = linked_gains_overflow(*linked) if linked is not None else ""
    if reason:
        raise ScenarioError(source, "controller.gamma", reason)


def check_gain_sizes(scenario: Scenario) -> None:
    """Refuse a Nussbaum PID gain above :data:`MAX_GAIN`, naming the field."""
    gains = scenario.controller.gains
    if gains is None:
        return
    for name in ("alpha", "adaptation_gain", "k_delta"):
        value = getattr(gains, name)
        if value > MAX_GAIN:
            raise ScenarioError(
                scenario.source, f"controller.{name}", f"{value:g} is beyond the largest "
                f"gain a double-precision run integrates, 1/eps = {MAX_GAIN:.4g}",
            )  # fmt: skip


def linked_pair(controller: ControllerConfig) -> tuple[float, float] | None:
    """Return (gamma, gain) of a linked-gain PID law (k_Delta, or K of the sign-switching PID)."""
    if controller.switching is not None:
        return controller.switching.gamma, controller.switching.gain
    if controller.gains is not None:
        return controller.gains.gamma, controller.gains.k_delta
    return None


def linked_gains_overflow(gamma: float, k_delta: float) -> str:
    """Return why the linked PID gains 2 gamma k_Delta, gamma^2 k_Delta overflow, or ``""``."""
    k_i = gamma * gamma * k_delta
    k_p = 2.0 * gamma * k_delta
    # Squared again where the design review forms the characteristic polynomial.
    if not (math.isfinite(k_i) and math.isfinite(k_p) and math.isfinite(k_i * k_i)):
        return (
            f"gamma = {gamma:g} with k_delta = {k_delta:g} gives PID gains beyond the range "
            f"of a double (k_i = gamma^2 k_delta = {k_i:g})"
        )
    return ""


def ready_to_run(
    scenario: Scenario,
    *,
    stop_time: float | None = None,
    compile_sources: bool = False,
    **limits: float | None,
) -> Scenario:
    """Return the scenario with a run's overrides applied, once its bounds are checked.

    Parameters
    ----------
    scenario : Scenario
        Validated (schema and cross-field rules).
    stop_time : float, optional
        ``--stop-time``: replaces ``simulation.stop_time`` (and an output interval
        longer than it); messages name the flag.
    compile_sources : bool
        ``--compile-sources``: a source-only FMU may be compiled.
    **limits : float or None
        The ``--max-*`` flags, by ``simulation.limits`` key (None: not given).

    Returns
    -------
    Scenario
        The one a run may start with: overrides applied, every bound met.

    Raises
    ------
    ScenarioError
        Naming the field (or the flag) and the bound.
    """
    scenario = with_raised_limits(scenario, **limits)
    if compile_sources:
        scenario = replace(scenario, plant=replace(scenario.plant, compile_sources=True))
    stop_field = "simulation.stop_time"
    if stop_time is not None:
        interval = min(scenario.simulation.output_interval, stop_time)
        simulation = replace(scenario.simulation, stop_time=stop_time, output_interval=interval)
        scenario, stop_field = replace(scenario, simulation=simulation), "--stop-time"
    check_bounds(scenario, stop_field)
    return scenario


def with_raised_limits(scenario: Scenario, **limits: float | None) -> Scenario:
    """Return the scenario with the command line's ``--max-*`` limits applied."""
    given = {k: v for k, v in limits.items() if v is not None}
    if not given:
        return scenario
    new_limits = replace(scenario.simulation.limits, **given)
    plant = replace(scenario.plant, archive_limits=archive_limits(new_limits))
    return replace(
        scenario, plant=plant, simulation=replace(scenario.simulation, limits=new_limits)
    )
