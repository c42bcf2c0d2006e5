"""The content of summary.json: what identifies a run, how it ended, what it measured.

The layout is versioned by :data:`FORMAT_VERSION`; every change to it or to
the columns of results.csv is recorded in CHANGELOG.md.  The ``simulation``
block describes what actually ran: the continuous mode's ODE solver and its
tolerances; in sampled mode the period, the interface, and how the plant was
advanced between samples (``substeps`` doSteps, or a restarted ``dopri5`` with
its own tolerances), never a setting the run did not use.
"""

import platform
from importlib.metadata import PackageNotFoundError, version
from typing import Any

from fmu_ctrl import __version__
from fmu_ctrl.analysis.scenario_design import scenario_gain_bounds
from fmu_ctrl.exceptions import FmuCtrlError
from fmu_ctrl.outputs.metrics import (
    gain_window_fractions,
    nussbaum_diagnostics,
    tracking_metrics,
    tracking_verdict,
)
from fmu_ctrl.scenario.scenario import CO_SIMULATION, Scenario
from fmu_ctrl.sim.recording import SimulationResult

#: Version of the layout of summary.json and results.csv (see CHANGELOG.md).
FORMAT_VERSION = 5
#: Libraries whose versions can change a run's numbers.
NUMERIC_LIBRARIES = ("numpy", "scipy", "fmpy")


def interface_used(result: SimulationResult, scenario: Scenario) -> str:
    """Return the FMI interface the run drove the plant through.

    The plant records it; a run whose child process died before reporting has
    no record, and then the FMU's identity (the interfaces it offers) gives the
    choice the plant would have made: the FMU is not opened again.
    """
    try:
        return result.fmu.interface_for(scenario.simulation.mode, scenario.plant.interface)
    except FmuCtrlError:
        return ""


def velocity_source(scenario: Scenario) -> dict[str, Any]:
    """Return where q_dot came from: the FMU's outputs or an estimator and its setting."""
    estimator = scenario.plant.velocity_estimator
    if estimator is None:
        return {"type": "measured", "outputs": [s.name for s in scenario.plant.velocities]}
    block: dict[str, Any] = {"type": estimator.kind}
    if estimator.kind == "filtered_derivative":
        block["cutoff_hz"] = estimator.cutoff_hz
    return block


def simulation_block(result: SimulationResult, scenario: Scenario) -> dict[str, Any]:
    """Return the ``simulation`` block: the mode and exactly the settings that ran.

    Parameters
    ----------
    result : SimulationResult
        The run; its FMU identity names the interface driven.
    scenario : Scenario

    Returns
    -------
    dict
    """
    sim = scenario.simulation
    interface = interface_used(result, scenario)
    block: dict[str, Any] = {
        "mode": sim.mode,
        "interface": interface,
        "stop_time": sim.stop_time,
        "output_interval": sim.output_interval,
        "velocity_estimator": velocity_source(scenario),
    }
    if sim.mode == "continuous":
        block["solver"] = {
            "method": sim.solver,
            "rtol": sim.rtol,
            "atol": sim.atol,
            "max_step": sim.max_step,  # inf (unbounded) is written as null
        }
        block["controller_implementation"] = result.controller_implementation
        return block
    block["period"] = sim.period
    block["controller_update"] = (
        "forward Euler, zero-order hold on u"
        if scenario.controller.deployment is None
        else "deployment layer (controller.deployment), zero-order hold on u"
    )
    block["one_sample_delay"] = sim.one_sample_delay
    block["controller_implementation"] = result.controller_implementation
    if interface == CO_SIMULATION:
        method = "fmi3DoStep" if result.fmu.fmi_version.startswith("3.") else "fmi2DoStep"
        block["plant_step"] = {"method": method, "substeps": sim.substeps}
    else:
        block["plant_step"] = {
            "method": "dopri5, restarted every period",
            "rtol": sim.rtol,
            "atol": sim.atol,
        }
    return block


def library_versions() -> dict[str, str]:
    """Return the versions of fmu-ctrl, Python and the numerical libraries."""
    versions = {"fmu_ctrl": __version__, "python": platform.python_version()}
    for name in NUMERIC_LIBRARIES:
        try:
            versions[name] = version(name)
        except PackageNotFoundError:
            versions[name] = "not installed"
    return versions


def summary_document(result: SimulationResult, scenario: Scenario) -> dict[str, Any]:
    """Return the summary.json content of a run.

    Wall-clock figures are kept under the single key ``timing`` so that two runs
    of the same scenario differ nowhere else.

    Parameters
    ----------
    result : SimulationResult
    scenario : Scenario

    Returns
    -------
    dict
    """
    data = result.data
    metrics = tracking_metrics(data) if len(data) > 1 else {}
    nussbaum = nussbaum_diagnostics(data) if len(data) else {}
    bounds = scenario_gain_bounds(scenario)
    window = gain_window_fractions(data, bounds.k_min, bounds.k_max) if len(data) else {}
    if bounds.note:
        window["note"] = bounds.note
    return {
        "format_version": FORMAT_VERSION,
        "status": result.status,
        "message": result.message,
        "end_time": result.end_time,
        "stop_time": scenario.simulation.stop_time,
        "samples": len(data),
        "scenario": {
            "name": scenario.name,
            "source": scenario.source,
            "content_hash": scenario.content_hash,
        },
        "fmu": {
            "model_name": result.fmu.model_name,
            "guid": result.fmu.guid,
            "sha256": result.fmu.sha256,
            "fmi_version": result.fmu.fmi_version or None,  # None: a child that died unreported
        },
        "simulation": simulation_block(result, scenario),
        "warnings": list(result.warnings),
        "versions": library_versions(),
        "solver_stats": result.solver_stats,
        "tracking": tracking_verdict(data, result.status, scenario.output.tracking_tolerance),
        "metrics": metrics,
        "nussbaum": nussbaum,
        "gain_window": window,
        **({"deployment": result.bounds} if result.bounds is not None else {}),
        "timing": {"wall_time_s": round(result.wall_time, 4)},
    }
