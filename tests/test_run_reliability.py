"""Runs that must end cleanly: divergence, determinism, SIGTERM, instance clean-up."""

import csv
import json
import time
from pathlib import Path

from fmu_ctrl.cli import main

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = ROOT / "scenarios"


def read_csv_rows(path: Path) -> list[list[str]]:
    with path.open(newline="") as handle:
        return list(csv.reader(handle))


def test_mixed_sign_kappa_ends_as_diverged_within_30_s(tmp_path, plant_fmu_path, capsys):
    """kappa = diag(1, -1) blows up near t = 1.7 s; the default |u| limit ends it (DESIGN.md 4)."""
    started = time.monotonic()
    status = main(["simulate", str(SCENARIOS / "kappa_mixed_signs.json"), "--out", str(tmp_path),
                   "--quiet"])  # fmt: skip
    elapsed = time.monotonic() - started
    assert status == 1
    assert elapsed < 30.0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["status"] == "diverged"
    assert summary["message"].startswith("|u| exceeded 100000 (stopped at t = 1.7")
    assert 1.5 < summary["end_time"] < 2.0
    rows = read_csv_rows(tmp_path / "results.csv")
    assert float(rows[-1][0]) == summary["end_time"]
    assert len(rows) - 1 == summary["samples"]
    assert "fmu-ctrl: diverged: |u| exceeded 100000" in capsys.readouterr().err


def test_same_scenario_twice_gives_byte_identical_results(tmp_path, plant_fmu_path):
    """Only the wall-clock figures, all under the one key ``timing``, may differ."""
    outputs = [tmp_path / "a", tmp_path / "b"]
    for out in outputs:
        assert main(["simulate", str(SCENARIOS / "paper.json"), "--out", str(out), "--quiet"]) == 0
    a, b = outputs
    assert (a / "results.csv").read_bytes() == (b / "results.csv").read_bytes()
    summaries = [json.loads((out / "summary.json").read_text()) for out in outputs]
    assert summaries[0]["timing"].keys() == summaries[1]["timing"].keys() == {"wall_time_s"}
    texts = [json.dumps({k: v for k, v in s.items() if k != "timing"}) for s in summaries]
    assert texts[0] == texts[1]
    # And nothing outside "timing" is wall-clock: the raw files differ at most in that line.
    lines = [(out / "summary.json").read_text().splitlines() for out in outputs]
    differing = [x for x, y in zip(*lines, strict=True) if x != y]
    assert all('"wall_time_s"' in line for line in differing)
