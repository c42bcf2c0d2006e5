"""``fmu_ctrl.sweep(...)`` and ``fmu-ctrl sweep --set`` (issue 23)."""

import csv
import io
import json
from pathlib import Path

import pytest

import fmu_ctrl
from fmu_ctrl.cli.main import main
from fmu_ctrl.sweep.output import cell

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "scenarios" / "paper.json"


def two_runs(**extra) -> dict:
    return {
        "$schema": "../fmu_ctrl/sweep/sweep.schema.json",  # accepted, as in a scenario
        "name": "two",
        "base": str(PAPER),
        "axes": [{"path": "controller.gamma", "values": [0.5, 1.0]}],
        **extra,
    }


SET = {"simulation.stop_time": 0.2, "simulation.output_interval": 0.05, "controller.k_delta": 0.2}


def test_set_is_the_sweep_files_set_and_the_api_returns_the_rows(tmp_path):
    path = tmp_path / "two.json"
    path.write_text(json.dumps(two_runs()), "utf-8")
    flags = [f"--set={key}={json.dumps(value)}" for key, value in SET.items()]
    out = tmp_path / "cli"
    assert main(["sweep", str(path), "-o", str(out), "--workers", "1", "--quiet", *flags]) == 0
    expected = (out / "runs.csv").read_bytes()

    rows = fmu_ctrl.sweep(two_runs(set=SET), workers=1, out=tmp_path / "api", base_dir=tmp_path)
    assert (tmp_path / "api" / "runs.csv").read_bytes() == expected
    table = list(csv.DictReader(io.StringIO(expected.decode("utf-8"))))
    assert [{k: cell(v) for k, v in row.items()} for row in rows] == table
    assert sorted(row["controller.gamma"] for row in rows) == [0.5, 1.0]
    assert all(row["status"] == "ok" and row["end_time"] == 0.2 for row in rows)
    assert fmu_ctrl.sweep.file.load_sweep  # the package is still a package


def test_a_bad_sweep_override_is_a_scenario_error():
    with pytest.raises(fmu_ctrl.ScenarioError, match=r"^<sweep dict> \(run controller.gamma=0.5\)"
                       r": controller.k_delta: -1 is less than"):  # fmt: skip
        fmu_ctrl.sweep(two_runs(), overrides={"controller.k_delta": -1})


def test_run_scenarios_returns_a_row_per_document_in_order_on_kept_workers(tmp_path):
    from fmu_ctrl.exceptions import ScenarioError
    from fmu_ctrl.sweep.api import run_scenarios
    from fmu_ctrl.sweep.executor import LocalExecutor

    base = json.loads(PAPER.read_text())
    base["simulation"].update(stop_time=0.2, output_interval=0.05)
    documents = []
    for gamma in (1.0, 0.5, 1.0):  # the same scenario twice: two rows, the same id
        document = json.loads(json.dumps(base))
        document["controller"]["gamma"] = gamma
        documents.append(document)
    sweep_rows = fmu_ctrl.sweep(two_runs(set={k: v for k, v in SET.items() if "k_delta" not in k}),
                                workers=1)  # fmt: skip
    with LocalExecutor(1) as executor:
        batches = [run_scenarios(documents, executor) for _ in range(2)]
    first, second = batches  # the second batch on warm workers: the same rows
    assert [{**b, "wall_time": a["wall_time"]} for a, b in zip(first, second, strict=True)] == first
    rows = batches[0]
    assert rows[0]["run_id"] == rows[2]["run_id"] != rows[1]["run_id"]
    by_gamma = {row["controller.gamma"]: row for row in sweep_rows}
    for row, gamma in zip(rows, (1.0, 0.5, 1.0), strict=True):
        assert row["status"] == "ok" and row["run_id"] == by_gamma[gamma]["run_id"]
        assert row["max_abs_e_last_quarter"] == by_gamma[gamma]["max_abs_e_last_quarter"]
    bad = [documents[0], {**documents[1], "controller": {"type": "nussbaum_pid", "gamma": -1}}]
    with pytest.raises(ScenarioError, match=r"^documents\[1\]: controller"):
        run_scenarios(bad, executor)
