"""The co-simulation master: where the plant FMU meets the controller.

:func:`simulate` builds the controller a scenario describes, opens its plant
FMU and hands both to the loop of the scenario's mode and controller implementation,
chosen in the one registry :mod:`fmu_ctrl.sim.loops`: continuous
(:mod:`fmu_ctrl.sim.continuous`, one ODE of plant and controller states) or
sampled (:mod:`fmu_ctrl.sim.sampled`, the controller at a fixed period with u
held), each with a compiled twin.  Rows are recorded by
:mod:`fmu_ctrl.sim.recording`; how a run ended is decided in :mod:`fmu_ctrl.sim.status`.
"""

from collections.abc import Mapping
from dataclasses import replace
from os import PathLike
from typing import Any

from fmu_ctrl.controllers.nussbaum import nussbaum_function
from fmu_ctrl.controllers.nussbaum_pid import NussbaumPID
from fmu_ctrl.controllers.rbf import RBFNetwork
from fmu_ctrl.fmu.plant import open_plant
from fmu_ctrl.fmu.preflight import ResolvedFmu
from fmu_ctrl.fmu.units import FirstStepCheck, warn_about_start
from fmu_ctrl.scenario.scenario import Scenario, load_scenario, scenario_from_dict
from fmu_ctrl.sim.disturbance import with_disturbance
from fmu_ctrl.sim.limits import ready_to_run
from fmu_ctrl.sim.loops import loop_for
from fmu_ctrl.sim.recording import (
    ColumnLayout,
    Recorder,
    RowSink,
    SimulationResult,
    check_recorded_columns,
    extra_columns,
)
from fmu_ctrl.sim.status import Progress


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
    if c.switching is not None:  # per-joint signs found by switching (docs/theory.md §11)
        from fmu_ctrl.scenario.switching_config import build_switching

        return build_switching(scenario.joints, c.switching)
    if c.baseline is not None:  # a baseline of the same interface (fmu_ctrl.controllers.baselines)
        from fmu_ctrl.scenario.baseline_config import build_baseline

        return build_baseline(scenario)
    return NussbaumPID(
        joints=scenario.joints,
        gains=c.gains,
        nussbaum=nussbaum_function(c.nussbaum),
        rbf=RBFNetwork.evenly_spaced(c.rbf_nodes, c.rbf_span, c.rbf_width),
        initial_zeta=c.initial_zeta,
    )


def simulate(
    scenario: Scenario | str | PathLike | Mapping[str, Any],
    progress: Progress | None = None,
    on_row: RowSink | None = None,
    fmu: ResolvedFmu | None = None,
    *,
    overrides: Mapping[str, Any] | None = None,
) -> SimulationResult:
    """Run a scenario and return its results, complete or partial.

    Parameters
    ----------
    scenario : Scenario, str, path or dict
        The validated experiment, or a scenario file (:func:`load_scenario`) or
        dict (:func:`scenario_from_dict`, relative paths from the working directory).
    progress : callable, optional
        Called with the simulated time now and then.
    on_row : callable, optional
        Called with each results row as it is recorded.
    fmu : ResolvedFmu, optional
        The plant FMU already found and checked; resolved from the scenario if not given.
    overrides : mapping of str to Any, optional
        Dotted path -> value (``{"controller.gamma": 1.0}``), applied to the file or
        dict before it is validated; not for a :class:`Scenario`, which is validated already.

    Returns
    -------
    SimulationResult
        ``status`` tells whether it reached the stop time.

    Raises
    ------
    ScenarioError
        A scenario ``fmu-ctrl validate`` refuses, with the same line: schema,
        cross-field rules and what the run can afford
        (:func:`fmu_ctrl.sim.limits.ready_to_run`).

    Examples
    --------
    >>> import fmu_ctrl
    >>> result = fmu_ctrl.simulate("scenarios/paper.json",
    ...                            overrides={"simulation.stop_time": 1.0})  # doctest: +SKIP
    """
    # The bounds after any overrides: what validate refuses, the library refuses too.
    scenario = ready_to_run(as_scenario(scenario, overrides))
    controller = build_controller(scenario)
    mode = scenario.simulation.mode
    with open_plant(scenario.plant, scenario.joints, mode, fmu) as opened:
        plant = with_disturbance(opened, scenario.disturbance)  # tau_d after the input scale
        check_recorded_columns(scenario, plant.has_torques)
        layout = ColumnLayout(scenario.joints, plant.has_torques, extra_columns(scenario))
        # Before the first step: a unit error in the mapping shows in q(0) (fmu_ctrl.fmu.units).
        start = warn_about_start(plant.read_outputs()[: scenario.joints], scenario.plant.positions)
        positions, settled = scenario.plant.positions, plant.positions_settled
        check = FirstStepCheck(positions, layout.slices["q"], on_row, settled)
        recorded = plant.read_recorded if scenario.plant.recorded else None
        recorder = Recorder(layout, scenario.simulation.limits, check, recorded)
        run_loop = loop_for(scenario)  # the one registry of loops (fmu_ctrl.sim.loops)
        result = run_loop(scenario, plant, controller, recorder, progress)
    return replace(result, warnings=(*start, *check.issued))


def as_scenario(
    scenario: Scenario | str | PathLike | Mapping[str, Any], overrides: Mapping[str, Any] | None
) -> Scenario:
    """Return the :class:`Scenario` that :func:`simulate` was given, overrides applied."""
    if isinstance(scenario, Scenario):
        if overrides:
            raise TypeError(
                "overrides apply to a scenario file or dict before it is validated: pass the "
                "path or dict, or load_scenario(path, overrides=...)"
            )
        return scenario
    if isinstance(scenario, Mapping):
        return scenario_from_dict(scenario, overrides=overrides)
    return load_scenario(scenario, overrides)
