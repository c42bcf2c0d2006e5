"""The compiled closed loop of continuous mode (continuous_compiled.py) against the Python one."""

import json
from pathlib import Path

import numpy as np
import pytest
from helpers import ROOT

from fmu_ctrl.exceptions import BuildError
from fmu_ctrl.fmu.plant import open_plant
from fmu_ctrl.scenario.scenario import load_scenario
from fmu_ctrl.sim import loops
from fmu_ctrl.sim.continuous import ClosedLoop
from fmu_ctrl.sim.continuous_compiled import CompiledClosedLoop
from fmu_ctrl.sim.loops import closed_loop
from fmu_ctrl.sim.master import build_controller, simulate

TOLERANCE = 1e-12


def scenario_file(tmp_path: Path, base: str, **changes) -> Path:
    """Write `base` with controller (``nussbaum``, ``nodes``) and simulation changes applied."""
    doc = json.loads((ROOT / "scenarios" / base).read_text())
    if "nussbaum" in changes:
        doc["controller"]["nussbaum"] = changes.pop("nussbaum")
    if "nodes" in changes:
        doc["controller"]["rbf"]["nodes"] = changes.pop("nodes")
    if "velocity_estimator" in changes:
        doc["plant"]["velocity_estimator"] = changes.pop("velocity_estimator")
    doc["simulation"].update(changes)
    path = tmp_path / f"{base}-{len(list(tmp_path.iterdir()))}.json"
    path.write_text(json.dumps(doc))
    return path


def generic_points(loop: ClosedLoop, count: int) -> list[tuple[float, np.ndarray]]:
    """Return (t, y) points near y(0) where every controller term is active (weights, zeta)."""
    rng = np.random.default_rng(0)
    y0 = loop.initial_state()
    return [(t, y0 + rng.normal(size=y0.size) * 0.3) for t in np.linspace(0.1, 3.0, count)]


@pytest.mark.parametrize(
    ("base", "nussbaum", "nodes"),
    [("paper.json", "zeta2_cos", 20), ("paper.json", "exp_cos", 7),
     ("three_link.json", "zeta_cos_sqrt", 11)],
)  # fmt: skip
def test_compiled_loop_equals_python_loop(tmp_path, base, nussbaum, nodes):
    """Right-hand side, Jacobian and results row agree to rounding at generic points."""
    scenario = load_scenario(
        scenario_file(tmp_path, base, nussbaum=nussbaum, nodes=nodes, stop_time=0.05)
    )
    controller = build_controller(scenario)
    with open_plant(scenario.plant, scenario.joints, "continuous") as plant:
        python = ClosedLoop(plant, controller, scenario.reference)
        compiled = closed_loop(scenario, plant, controller)
        assert isinstance(compiled, CompiledClosedLoop)
        for t, y in generic_points(python, 4):
            for name in ("derivative", "jacobian"):
                expected, got = getattr(python, name)(t, y), getattr(compiled, name)(t, y)
                scale = max(1.0, float(np.abs(expected).max()))
                np.testing.assert_allclose(got, expected, rtol=0, atol=TOLERANCE * scale)
            expected_row, row = python.sample(t, y), compiled.sample(t, y)
            assert len(row) == len(expected_row)
            np.testing.assert_allclose(row, expected_row, rtol=1e-13, atol=TOLERANCE)


def test_compiled_run_matches_python_run_and_says_so(tmp_path):
    """A short paper run: the same rows to rounding; the result names the path taken."""
    runs = {
        choice: simulate(load_scenario(scenario_file(
            tmp_path, "paper.json", stop_time=0.3, controller_implementation=choice)))
        for choice in ("python", "auto")
    }  # fmt: skip
    assert runs["python"].controller_implementation == "python"
    assert runs["auto"].controller_implementation == "compiled"
    python, compiled = runs["python"].data, runs["auto"].data
    assert python.dtype.names == compiled.dtype.names and len(python) == len(compiled)
    for name in python.dtype.names:
        np.testing.assert_allclose(compiled[name], python[name], rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize(
    "changes",
    [
        {"velocity_estimator": {"type": "filtered_derivative", "cutoff_hz": 50.0}},
        {"controller_implementation": "python"},
    ],
)
def test_python_loop_where_the_compiled_one_does_not_apply(tmp_path, changes):
    scenario = load_scenario(scenario_file(tmp_path, "paper.json", **changes))
    with open_plant(scenario.plant, scenario.joints, "continuous") as plant:
        loop = closed_loop(scenario, plant, build_controller(scenario))
    assert type(loop) is ClosedLoop


def test_auto_falls_back_without_a_compiler_and_compiled_refuses(tmp_path, monkeypatch):
    def no_compiler():
        raise BuildError("no C compiler found")

    monkeypatch.setattr(loops, "compiler_available", lambda: False)
    monkeypatch.setattr(loops, "library_path", no_compiler)
    auto = load_scenario(scenario_file(tmp_path, "paper.json"))
    insist = load_scenario(
        scenario_file(tmp_path, "paper.json", controller_implementation="compiled")
    )
    with open_plant(auto.plant, auto.joints, "continuous") as plant:
        assert type(closed_loop(auto, plant, build_controller(auto))) is ClosedLoop
        with pytest.raises(BuildError, match="no C compiler"):
            closed_loop(insist, plant, build_controller(insist))
