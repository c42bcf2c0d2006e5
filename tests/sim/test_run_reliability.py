"""Runs that must end cleanly: divergence, determinism, SIGTERM, instance clean-up."""

import csv
import json
import os
import tempfile
from pathlib import Path

import pytest
from helpers import SCENARIOS

from fmu_ctrl.cli.main import main


def read_csv_rows(path: Path) -> list[list[str]]:
    with path.open(newline="") as handle:
        return list(csv.reader(handle))


def test_mixed_sign_kappa_ends_as_diverged_after_bounded_work(tmp_path, plant_fmu_path, capsys):
    """kappa = diag(1, -1) blows up near t = 1.7 s; the default |u| limit ends it (theory §9).

    The solver's work, not the wall clock, shows that the run stopped instead of
    crawling on: measured 15806 right-hand-side evaluations (the whole 20 s paper
    run takes 6611); with the limits off LSODA had spent 101342 by t = 1.773 s.
    """
    status = main(["simulate", str(SCENARIOS / "kappa_mixed_signs.json"), "--out", str(tmp_path),
                   "--quiet"])  # fmt: skip
    assert status == 1
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["solver_stats"]["nfev"] < 50_000
    assert summary["status"] == "diverged"
    assert summary["message"].startswith("|u| exceeded 100000 (stopped at t = 1.7")
    assert 1.5 < summary["end_time"] < 2.0
    rows = read_csv_rows(tmp_path / "results.csv")
    assert float(rows[-1][0]) == summary["end_time"]
    assert len(rows) - 1 == summary["samples"]
    assert "fmu-ctrl: diverged: |u| exceeded 100000" in capsys.readouterr().err


def test_same_scenario_twice_gives_byte_identical_results(tmp_path, plant_fmu_path):
    """Only the wall-clock figures, all under the one key ``timing``, may differ."""
    doc = json.loads((SCENARIOS / "paper.json").read_text())
    doc["output"]["figures"] = False  # not compared: the numbers are
    scenario = tmp_path / "paper.json"
    scenario.write_text(json.dumps(doc))
    outputs = [tmp_path / "a", tmp_path / "b"]
    for out in outputs:
        assert main(["simulate", str(scenario), "--out", str(out), "--quiet"]) == 0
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


def resident_bytes() -> int:
    """Resident set size of this process (Linux /proc/self/statm)."""
    return int(Path("/proc/self/statm").read_text().split()[1]) * os.sysconf("SC_PAGE_SIZE")


@pytest.mark.skipif(not Path("/proc/self/statm").exists(), reason="needs Linux /proc")
def test_500_instantiate_free_cycles_leak_neither_memory_nor_folders(
    tmp_path, plant_fmu_path, monkeypatch
):
    """Each cycle extracts, loads, instantiates, terminates, frees and deletes the FMU.

    Measured: about 2 MB of growth over cycles 50..500 (allocator noise and
    the loader's bookkeeping); a leaked instance or library would cost far more.
    """
    from fmu_ctrl.fmu.plant import ModelExchangePlant
    from fmu_ctrl.fmu.preflight import resolve_fmu
    from fmu_ctrl.scenario.scenario import load_scenario

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    plant_config = load_scenario(SCENARIOS / "paper.json").plant
    fmu = resolve_fmu(plant_config)
    baseline = 0
    for cycle in range(500):
        with ModelExchangePlant(fmu, plant_config, 2) as plant:
            assert plant.states()[0] == pytest.approx(1.5707963267948966)
        if cycle == 49:
            baseline = resident_bytes()
    growth = resident_bytes() - baseline
    assert growth < 10 * 2**20, f"RSS grew by {growth / 2**20:.1f} MB over 450 cycles"
    assert list(tmp_path.iterdir()) == []
