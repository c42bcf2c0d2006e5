"""Helpers of the ``fmu-ctrl sweep`` tests (test_sweep*.py): sweep files, running, reading.

The sweep tests are three files so that pytest-xdist's ``--dist loadfile`` can
put the Dask ones, the fault ones and the rest on different workers.
"""

import csv
import json
import shutil
from pathlib import Path

from fmu_ctrl.cli.main import main

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "scenarios" / "paper.json"

# A stall timeout well above any pause of a healthy child on a loaded machine
# (start-up is not counted: fmu_ctrl/isolation/child.py), five times the single-run
# test's 2 s (test_fault_fmus.py), yet not 30 s of a worker's wall time per test.
STALL_TIMEOUT = "10"


def write(path: Path, document: dict) -> Path:
    path.write_text(json.dumps(document))
    return path


def small_sweep(tmp_path: Path, base: Path = PAPER, **extra) -> Path:
    """Four short runs: two masses x two controllers."""
    document = {
        "name": "small",
        "base": str(base),
        "set": {"simulation.stop_time": 0.3, "simulation.output_interval": 0.05},
        "axes": [
            {"path": "plant.parameters.m2", "values": [1.5, 2.5]},
            {
                "path": "controller",
                "name": "controller",
                "values": [
                    json.loads(PAPER.read_text())["controller"],
                    {"type": "known_sign_pid", "gamma": 0.5, "gain": 20.0},
                ],
                "labels": ["nussbaum_pid", "known_sign_pid"],
            },
        ],
        **extra,
    }
    return write(tmp_path / "small.json", document)


def sweep(path: Path, out: Path, *flags: str) -> int:
    return main(["sweep", str(path), "--out", str(out), "--quiet", *flags])


def rows(out: Path) -> list[dict[str, str]]:
    with (out / "runs.csv").open(newline="") as handle:
        return list(csv.DictReader(handle))


def fault_sweep(tmp_path: Path, fault_fmu, faults: list[str]) -> Path:
    base = json.loads(PAPER.read_text())
    base["plant"] = {"fmu": str(fault_fmu("none"))}
    base["simulation"]["stop_time"] = 1.5
    document = {
        "name": "faults",
        "base": base,
        "axes": [{"path": "plant.fmu", "name": "fault", "values": [
            str(fault_fmu(f)) for f in faults], "labels": faults}],
    }  # fmt: skip
    return write(tmp_path / "faults.json", document)


def paper_fmu_scenario(folder: Path, plant_fmu: Path) -> Path:
    """The paper scenario on the built-in arm given as an FMU file (so runs are isolated)."""
    fmu = shutil.copy(plant_fmu, folder / "arm.fmu")
    document = json.loads(PAPER.read_text())
    document["plant"]["fmu"] = str(fmu)
    return write(folder / "paper_file.json", document)


def assert_hang_and_segfault_failed_alone(out) -> None:
    """The healthy run is ok; the hanging and the crashing run are one failed row each."""
    by_fault = {r["fault"]: r for r in rows(out)}
    assert by_fault["none"]["status"] == "ok"
    assert by_fault["hang"]["status"] == "failed"
    assert "watchdog killed the FMU process" in by_fault["hang"]["message"]
    assert by_fault["segfault"]["status"] == "failed"
    assert "SIGSEGV" in by_fault["segfault"]["message"]
