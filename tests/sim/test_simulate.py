"""End-to-end: ``fmu-ctrl simulate`` on the paper's scenarios, through the console entry point."""

import csv
import json
from pathlib import Path

import numpy as np
import pytest
from helpers import PAPER, SCENARIOS, run_cli, scenario_without_figures

from fmu_ctrl.cli.main import main

FIGURES = ["positions", "velocities", "psi", "nn_weights", "control", "nussbaum"]


def read_results(directory: Path) -> dict[str, np.ndarray]:
    with (directory / "results.csv").open() as handle:
        rows = list(csv.reader(handle))
    table = np.array(rows[1:], dtype=float)
    return {name: table[:, k] for k, name in enumerate(rows[0])}


@pytest.mark.parametrize("scenario", ["paper.json", "paper_kappa_neg.json"])
def test_tracking_settles_as_the_paper_claims(scenario, tmp_path, request):
    """Max |e_i| over the last 5 s below 0.1 rad, |e_i(20 s)| below 0.01 rad, all finite.

    The kappa = -I scenario runs the very same controller: the Nussbaum gain
    finds the reversed control direction by itself.  The paper's own run is the
    shared full run (conftest ``paper_run``); the other has its figures off.
    """
    if scenario == "paper.json":
        status, out = request.getfixturevalue("paper_run")
    else:
        path, out = scenario_without_figures(SCENARIOS / scenario, tmp_path), tmp_path / "out"
        status = main(["simulate", str(path), "--out", str(out), "--quiet"])
    assert status == 0
    r = read_results(out)
    t = r["time"]
    assert t[0] == 0.0 and t[-1] == pytest.approx(20.0)
    assert all(np.all(np.isfinite(column)) for column in r.values())
    last5 = t >= 15.0
    for joint in (1, 2):
        e = r[f"e[{joint}]"]
        assert np.max(np.abs(e[last5])) < 0.1
        assert abs(e[-1]) < 0.01
        assert e == pytest.approx(r[f"q_d[{joint}]"] - r[f"q[{joint}]"], abs=1e-9)


def test_paper_run_writes_results_summary_and_figures(paper_run):
    status, out = paper_run
    assert status == 0
    for name in FIGURES:
        assert (out / f"{name}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "ok" and summary["end_time"] == 20.0
    assert len(summary["metrics"]["max_abs_e_last_quarter"]) == 2
    assert summary["fmu"]["guid"] and len(summary["fmu"]["sha256"]) == 64
    assert len(summary["scenario"]["content_hash"]) == 64
    assert summary["solver_stats"]["nfev"] > 0
    assert set(summary["timing"]) == {"wall_time_s"}


def test_paper_run_matches_the_independent_implementation(paper_run):
    """zeta rises to about 16.5 within 2 s and ends near 16.75 (docs/theory.md §9)."""
    _, out = paper_run
    r = read_results(out)
    summary = json.loads((out / "summary.json").read_text())
    zeta_at_2 = np.interp(2.0, r["time"], r["zeta"])
    assert 16.0 < zeta_at_2 < 17.0
    assert summary["nussbaum"]["final_zeta"] == pytest.approx(16.75, abs=0.1)
    # N(zeta) = zeta^2 cos(zeta): zeta passes pi/2, 3pi/2, ..., 9pi/2 on its way up.
    assert summary["nussbaum"]["N_sign_changes"] == 5
    assert 500 < max(summary["metrics"]["max_abs_u"]) < 2000


def test_results_columns_and_recorded_terms(paper_run):
    _, out = paper_run
    r = read_results(out)
    header = list(r)
    assert header[0] == "time"
    for name in ("q_d[1]", "q[2]", "qd_d[1]", "qd[2]", "e[1]", "Psi[2]", "u[1]", "tau[2]"):
        assert name in header
    for name in ("zeta", "N", "kappa_Delta", "K_eff", "psi_hat_norm"):
        assert name in header
    assert r["N"] == pytest.approx(r["zeta"] ** 2 * np.cos(r["zeta"]), rel=1e-9, abs=1e-9)
    for j in (1, 2):
        # kappa = I: the applied torque is the command.
        assert r[f"tau[{j}]"] == pytest.approx(r[f"u[{j}]"], rel=1e-9, abs=1e-9)
        parts = r[f"u_P[{j}]"] + r[f"u_I[{j}]"] + r[f"u_D[{j}]"]
        assert parts == pytest.approx(r[f"u[{j}]"], rel=1e-8, abs=1e-8)
    assert np.diff(r["time"]) == pytest.approx(0.01)


def test_stop_time_override(tmp_path, plant_fmu_path):
    path = scenario_without_figures(PAPER, tmp_path)
    args = ["simulate", str(path), "--out", str(tmp_path / "out")]
    assert main([*args, "--stop-time", "0.5", "--quiet"]) == 0
    r = read_results(tmp_path / "out")
    assert r["time"][-1] == pytest.approx(0.5)


def test_console_script_runs_and_prints_a_summary(tmp_path, plant_fmu_path):
    """The installed entry point, as a user types it."""
    # Figures off: their cost is a run's, and test_paper_run_writes_... checks them.
    path = scenario_without_figures(PAPER, tmp_path)
    proc = run_cli("simulate", path, "--out", tmp_path / "out", "--stop-time", "1")
    assert proc.returncode == 0, proc.stderr
    assert "status      ok at t = 1 s" in proc.stdout
    assert "Traceback" not in proc.stderr
    # stderr is a pipe here, not a terminal: no progress bar.
    assert "simulating" not in proc.stderr


def paper_with_typo() -> str:
    doc = json.loads((SCENARIOS / "paper.json").read_text())
    doc["plant"]["colour"] = 1
    return json.dumps(doc)


@pytest.mark.parametrize(
    ("document", "field"),
    [
        ("{oops", "not valid JSON"),
        ('{"plant": {"fmu": "builtin"}}', "reference: required key is missing"),
        (paper_with_typo(), "plant.colour: unknown key"),
    ],
)
def test_bad_scenario_exits_2_with_one_line(tmp_path, document, field):
    path = tmp_path / "bad.json"
    path.write_text(document)
    proc = run_cli("simulate", path, cwd=tmp_path)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and str(path) in lines[0] and field in lines[0]
    assert not (tmp_path / "results").exists()


def test_missing_scenario_file_exits_2(tmp_path, capsys):
    assert main(["simulate", str(tmp_path / "nope.json")]) == 2
    err = capsys.readouterr().err
    assert err.strip() == f"fmu-ctrl: error: {tmp_path / 'nope.json'}: no such file"


def test_missing_fmu_file_exits_2(tmp_path, capsys):
    doc = json.loads((SCENARIOS / "paper.json").read_text())
    doc["plant"]["fmu"] = "vendor/arm.fmu"
    path = tmp_path / "vendor.json"
    path.write_text(json.dumps(doc))
    assert main(["simulate", str(path)]) == 2
    assert "plant.fmu: no such FMU file: vendor/arm.fmu" in capsys.readouterr().err


def test_build_plant_writes_a_usable_fmu(tmp_path, capsys):
    from fmpy import read_model_description

    target = tmp_path / "TwoLinkArm.fmu"
    assert main(["build-plant", "-o", str(target)]) == 0
    description = read_model_description(str(target))
    assert description.modelName == "TwoLinkArm"
    assert f"wrote {target}" in capsys.readouterr().out


def test_three_link_arm_runs_the_same_controller(tmp_path, plant_fmu_path):
    """Nothing assumes two joints: the paper's controller on the built-in three-link arm."""
    path = scenario_without_figures(SCENARIOS / "three_link.json", tmp_path)
    assert main(["simulate", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 0
    r = read_results(tmp_path / "out")
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["fmu"]["model_name"] == "ThreeLinkArm"
    assert len(summary["metrics"]["max_abs_e_last_quarter"]) == 3
    last5 = r["time"] >= 15.0
    for joint in (1, 2, 3):
        assert np.max(np.abs(r[f"e[{joint}]"][last5])) < 0.1
        assert abs(r[f"e[{joint}]"][-1]) < 0.01
    assert "u[3]" in r and "tau[3]" in r and "Psi[3]" in r
