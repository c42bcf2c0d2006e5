"""What a run can afford is checked where it runs: the library, a sweep and validate agree.

``fmu_ctrl.simulate`` checks the bounds (:mod:`fmu_ctrl.sim.limits`) of every
scenario it is given, after any overrides; ``fmu-ctrl validate`` and a sweep call
the same step, so all three refuse the same scenarios with the same line.
"""

import dataclasses
import json
import os
from pathlib import Path

import pytest
from helpers import DATA, ROOT

import fmu_ctrl
from fmu_ctrl.exceptions import ScenarioError
from fmu_ctrl.scenario.scenario import load_scenario
from fmu_ctrl.sim.limits import ready_to_run
from fmu_ctrl.sweep.worker import RunTask, run_task

UNAFFORDABLE = [
    "53_output_grid_of_terabytes.json",
    "55_a_million_rbf_nodes.json",
    "57_gamma_1e308.json",
]
EXPECTED = json.loads((DATA / "bad_scenarios" / "expected.json").read_text())
PREFIX = "fmu-ctrl: error: "


def validate_line(name: str) -> str:
    """Return what ``fmu-ctrl validate`` prints for a bad scenario of the corpus."""
    return EXPECTED[name]


def reason(line: str, source: str) -> str:
    """Return a refusal's field and reason: the line without its prefix and source."""
    head = f"{PREFIX}{source}: " if line.startswith(PREFIX) else f"{source}: "
    assert line.startswith(head), line
    return line[len(head) :]


@pytest.mark.parametrize("name", UNAFFORDABLE)
def test_simulate_refuses_what_validate_refuses_with_the_same_line(
    name: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(ROOT)
    path = Path("tests/data/bad_scenarios") / name
    with pytest.raises(ScenarioError) as refused:
        fmu_ctrl.simulate(path)
    assert f"{PREFIX}{refused.value}" == validate_line(name)
    # A Scenario loaded first is checked too: loading is not running.
    with pytest.raises(ScenarioError) as again:
        fmu_ctrl.simulate(load_scenario(path))
    assert str(again.value) == str(refused.value)


@pytest.mark.parametrize("name", UNAFFORDABLE)
def test_a_sweep_worker_refuses_the_run_with_the_same_reason(name: str) -> None:
    """A worker given the run's document (no sweep file expanded it) checks the bounds too."""
    document = json.loads((DATA / "bad_scenarios" / name).read_text())
    task = RunTask("r1", document, None, isolate=False, stall_timeout=10.0)
    row = run_task(task).row
    assert row["status"] == "failed"
    source = os.fspath(Path("tests/data/bad_scenarios") / name)
    assert reason(row["message"], "run r1") == reason(validate_line(name), source)


@pytest.mark.parametrize("name", UNAFFORDABLE)
def test_a_sweep_refuses_the_run_with_the_same_reason(name: str, tmp_path: Path) -> None:
    sweep = {"name": "s", "base": str(DATA / "bad_scenarios" / name),
             "axes": [{"path": "controller.k_delta", "values": [0.1]}]}  # fmt: skip
    path = tmp_path / "sweep.json"
    path.write_text(json.dumps(sweep))
    with pytest.raises(ScenarioError) as refused:
        fmu_ctrl.sweep(path, out=tmp_path / "out")
    source = os.fspath(Path("tests/data/bad_scenarios") / name)
    run_source = f"{path} (run controller.k_delta=0.1)"
    assert reason(str(refused.value), run_source) == reason(validate_line(name), source)


def test_raised_limits_and_a_shorter_stop_time_admit_the_run() -> None:
    """The bounds come after the overrides: the flags that raise a limit still work."""
    big = load_scenario(DATA / "bad_scenarios" / "53_output_grid_of_terabytes.json")
    assert ready_to_run(big, max_memory_mib=1e12).simulation.limits.max_memory_mib == 1e12
    short = ready_to_run(big, stop_time=1.0)
    assert short.simulation.stop_time == 1.0
    with pytest.raises(ScenarioError, match=r": --stop-time: the run needs"):
        ready_to_run(load_scenario(ROOT / "scenarios" / "paper.json"), stop_time=1e13)


def test_the_memory_estimate_counts_every_recorded_column() -> None:
    """Columns from the recording's layout: ``output.plant_variables`` and tau count too."""
    from fmu_ctrl.sim.limits import result_columns
    from fmu_ctrl.sim.recording import ColumnLayout, extra_columns

    paper = load_scenario(ROOT / "scenarios" / "paper.json")
    recorded = fmu_ctrl.load_scenario(
        ROOT / "scenarios" / "paper.json", overrides={"output.plant_variables": ["m1", "m2"]}
    )
    assert result_columns(recorded) == result_columns(paper) + 2
    for scenario in (paper, recorded, load_scenario(ROOT / "scenarios" / "deployed.json")):
        layout = ColumnLayout(
            scenario.joints, bool(scenario.plant.torques), extra_columns(scenario)
        )
        assert result_columns(scenario) == len(layout.names)


def test_every_loop_words_a_limit_from_the_one_table() -> None:
    from fmu_ctrl.compiled.controller import U_EXCEEDED
    from fmu_ctrl.scenario.scenario import Limits
    from fmu_ctrl.sim.recording import command_violation
    from fmu_ctrl.sim.sampled_compiled import violation
    from fmu_ctrl.sim.status import LIMIT_MESSAGES

    limits = Limits(max_abs_u=7.0, max_zeta=3.0)
    paper = load_scenario(ROOT / "scenarios" / "paper.json")
    paper = dataclasses.replace(
        paper, simulation=dataclasses.replace(paper.simulation, limits=limits)
    )
    expected = LIMIT_MESSAGES["max_abs_u"].format(7.0)
    assert command_violation([8.0], [0.0], limits) == violation(U_EXCEEDED, paper) == expected
    assert command_violation([0.0], [4.0], limits) == violation(0, paper)
    assert violation(0, paper) == LIMIT_MESSAGES["max_zeta"].format(3.0)
