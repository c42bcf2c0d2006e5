"""Sampled-data mode: the controller at period h with zero-order hold (docs/theory.md §7, §9)."""

import json
from pathlib import Path

import numpy as np
import pytest
from helpers import PAPER, scenario_without_figures

from fmu_ctrl.cli.main import main
from fmu_ctrl.controllers.estimation import BackwardDifference, SampledFilteredDerivative


def scenario(tmp_path: Path, name: str, simulation: dict, **plant) -> Path:
    doc = json.loads(PAPER.read_text())
    doc["name"] = name
    doc["simulation"] = {"mode": "sampled", "output_interval": 0.01, **simulation}
    doc["plant"].update(plant)
    doc["output"]["figures"] = False  # the numbers are what these tests read
    path = tmp_path / f"{name}.json"
    path.write_text(json.dumps(doc))
    return path


def run(path: Path, out: Path) -> tuple[int, dict, dict[str, np.ndarray]]:
    status = main(["simulate", str(path), "--out", str(out), "--quiet"])
    summary = json.loads((out / "summary.json").read_text())
    lines = (out / "results.csv").read_text().splitlines()
    names = [n.strip('"') for n in lines[0].split(",")]
    table = np.array([line.split(",") for line in lines[1:]], dtype=float)
    return status, summary, {n: table[:, k] for k, n in enumerate(names)}


@pytest.fixture(scope="module")
def continuous_4s(tmp_path_factory, plant_fmu_path):
    out = tmp_path_factory.mktemp("continuous")
    path = scenario_without_figures(PAPER, out, stop_time=4.0)
    assert main(["simulate", str(path), "--out", str(out / "out"), "--quiet"]) == 0
    return run_results(out / "out")


def run_results(out: Path) -> dict[str, np.ndarray]:
    lines = (out / "results.csv").read_text().splitlines()
    names = [n.strip('"') for n in lines[0].split(",")]
    table = np.array([line.split(",") for line in lines[1:]], dtype=float)
    return {n: table[:, k] for k, n in enumerate(names)}


def test_one_kilohertz_diverges_with_a_clear_message(tmp_path, capsys, plant_fmu_path):
    """The paper's gains are unstable at h = 1 ms (docs/theory.md §9)."""
    path = scenario(tmp_path, "h1ms", {"period": 0.001, "stop_time": 20.0})
    status, summary, r = run(path, tmp_path / "out")
    assert status == 1
    assert summary["status"] == "diverged"
    assert "exceeded" in summary["message"] and "stopped at t =" in summary["message"]
    assert 0.5 < summary["end_time"] < 10.0
    assert r["time"][-1] == summary["end_time"]  # the rows up to the last good sample
    assert "fmu-ctrl: diverged: " in capsys.readouterr().err


@pytest.fixture(scope="module")
def sampled_me_4s(tmp_path_factory, plant_fmu_path):
    """The paper at h = 0.2 ms, model exchange (dopri5 between samples), first 4 s."""
    tmp = tmp_path_factory.mktemp("me")
    path = scenario(tmp, "me", {"period": 0.0002, "stop_time": 4.0}, interface="model_exchange")
    return run(path, tmp / "out")


@pytest.fixture(scope="module")
def sampled_cs_20s(tmp_path_factory, plant_fmu_path):
    """The paper at h = 0.2 ms, co-simulation (the FMU's RK4 in doStep), 20 s."""
    tmp = tmp_path_factory.mktemp("cs")
    path = scenario(tmp, "cs", {"period": 0.0002, "stop_time": 20.0}, interface="co_simulation")
    return run(path, tmp / "out")


def test_five_kilohertz_matches_the_continuous_run(sampled_me_4s, continuous_4s):
    """At h = 0.2 ms the sampled loop follows the continuous one (first 4 s, model exchange)."""
    status, summary, r = sampled_me_4s
    assert status == 0 and summary["status"] == "ok"
    assert summary["solver_stats"]["control_steps"] == 20000
    c = continuous_4s
    assert r["time"] == pytest.approx(c["time"])
    assert_follows(r, c, transient=0.5, settled=0.01)
    assert r["zeta"][-1] == pytest.approx(c["zeta"][-1], abs=0.3)


def test_sampled_model_exchange_and_co_simulation_agree(sampled_me_4s, sampled_cs_20s):
    """Same sampled loop, two ways of advancing the plant: dopri5 on ME vs RK4 inside doStep.

    Both integrate the held-input arm to ~1e-9 rad per period; the loop amplifies
    such differences ~100-fold in the adaptation transient, hence 1e-5 rad.
    """
    _, _, me = sampled_me_4s
    status, summary, cs = sampled_cs_20s
    assert status == 0 and summary["solver_stats"]["do_step_calls"] == 100000
    k = len(me["time"])
    for j in (1, 2):
        assert np.max(np.abs(cs[f"q[{j}]"][:k] - me[f"q[{j}]"])) < 1e-5
        assert np.max(np.abs(cs[f"u[{j}]"][:k] - me[f"u[{j}]"])) < 1e-2


def test_sampled_co_simulation_tracks_like_the_continuous_paper_run(sampled_cs_20s, paper_run):
    status, summary, cs = sampled_cs_20s
    assert paper_run[0] == 0
    c = run_results(paper_run[1])
    last5 = cs["time"] >= 15.0
    for j in (1, 2):
        assert np.max(np.abs(cs[f"e[{j}]"][last5])) < 0.1
        assert abs(cs[f"e[{j}]"][-1]) < 0.01
        # Forward Euler's O(h) error: 3 mrad from the continuous run from t = 15 s on.
        assert np.max(np.abs(cs[f"q[{j}]"][last5] - c[f"q[{j}]"][last5])) < 0.01
    assert summary["nussbaum"]["final_zeta"] == pytest.approx(16.75, abs=0.5)


def assert_follows(r: dict, c: dict, transient: float, settled: float) -> None:
    """q(t) of two runs agree within `transient` rad overall and `settled` rad from t = 3 s.

    The Nussbaum search (zeta crossing sign changes of N around t = 1 to 1.5 s) is
    where small differences such as forward Euler's O(h) error show most; once zeta
    has settled the runs agree to a few mrad (measured: 0.25 rad peak, 2 mrad at 4 s).
    """
    late = c["time"] >= 3.0
    for j in (1, 2):
        gap = np.abs(r[f"q[{j}]"] - c[f"q[{j}]"])
        assert np.max(gap) < transient
        assert np.max(gap[late]) < settled


def test_backward_difference_velocity_tracks_like_the_true_velocity(tmp_path, continuous_4s):
    estimator = {"type": "backward_difference"}
    path = scenario(
        tmp_path, "bd", {"period": 0.0002, "stop_time": 4.0}, velocity_estimator=estimator
    )
    status, summary, r = run(path, tmp_path / "out")
    assert status == 0
    # The difference quotient lags by half a sample: 12 mrad from the continuous run at 4 s.
    assert_follows(r, continuous_4s, transient=0.5, settled=0.03)


def test_fifty_hertz_filtered_velocity_makes_the_loop_diverge(tmp_path):
    """A 50 Hz filtered derivative leaves no phase margin (~1.5 s; docs/theory.md §8, §9)."""
    estimator = {"type": "filtered_derivative", "cutoff_hz": 50.0}
    path = scenario(
        tmp_path, "f50", {"period": 0.0002, "stop_time": 4.0}, velocity_estimator=estimator
    )
    status, summary, _ = run(path, tmp_path / "out")
    assert status == 1 and summary["status"] == "diverged"
    assert 0.5 < summary["end_time"] < 3.0


def test_continuous_filtered_derivative_with_a_fast_filter_follows_true_velocity(
    tmp_path, continuous_4s
):
    doc = json.loads(PAPER.read_text())
    doc["plant"]["velocity_estimator"] = {"type": "filtered_derivative", "cutoff_hz": 2000.0}
    doc["simulation"]["stop_time"] = 4.0
    doc["output"]["figures"] = False
    path = tmp_path / "cf.json"
    path.write_text(json.dumps(doc))
    status, _, r = run(path, tmp_path / "out")
    assert status == 0
    assert_follows(r, continuous_4s, transient=0.1, settled=0.002)


def test_estimators_on_a_ramp():
    h = 0.001
    bd = BackwardDifference(h)
    bd.reset(np.zeros(2))
    fd = SampledFilteredDerivative(100.0, h)
    fd.reset(np.zeros(2))
    slope = np.array([2.0, -3.0])
    for k in range(1, 400):
        v_bd = bd.update(slope * k * h)
        v_fd = fd.update(slope * k * h)
    assert v_bd == pytest.approx(slope)
    # A first-order filter tracks a ramp with zero steady-state error in its derivative.
    assert v_fd == pytest.approx(slope, rel=1e-6)
