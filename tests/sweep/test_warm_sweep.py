"""Warm sweep workers give the cold path's ``runs.csv``; a crash or a hang is still one failed row.

Warm (the default): a worker keeps each plant FMU's instance between its runs
and resets it (fmu_ctrl/fmu/warm.py); cold (``run_sweep(..., warm=False)``):
every run extracts, loads and instantiates afresh.  Each sweep here repeats an
FMU over several runs on one worker, so all runs but the first are warm.
"""

import json
from pathlib import Path

from helpers import PAPER, SCENARIOS
from helpers.sweep_cases import STALL_TIMEOUT, write

from fmu_ctrl.sweep.executor import LocalExecutor
from fmu_ctrl.sweep.file import load_sweep
from fmu_ctrl.sweep.output import runs_csv
from fmu_ctrl.sweep.run import run_sweep

#: κ = s I for these s: both signs, small and large.
SCALES = [-1.0, 0.5, 2.0, -30.0]


def kappa_axis() -> dict:
    return {"path": "plant.kappa", "name": "kappa_scale",
            "values": [[[s, 0.0], [0.0, s]] for s in SCALES], "labels": SCALES}  # fmt: skip


def csv_of(path: Path, out: Path, warm: bool, isolate: bool | None = None) -> bytes:
    """Return ``runs.csv`` of the sweep at `path` run on one local worker, warm or cold."""
    sweep = load_sweep(path)
    records, progress = run_sweep(sweep, out, LocalExecutor(1), quiet=True, isolate=isolate,
                                  timeout=float(STALL_TIMEOUT), warm=warm)  # fmt: skip
    assert progress.done == len(sweep.runs)
    return runs_csv(records, sweep)


def assert_warm_is_cold(path: Path, tmp_path: Path, isolate: bool | None = None) -> bytes:
    warm = csv_of(path, tmp_path / "warm", True, isolate)
    assert warm == csv_of(path, tmp_path / "cold", False, isolate)
    return warm


def test_builtin_arm_sweep_warm_equals_cold(tmp_path):
    # Sampled co-simulation with the deployment layer, and continuous model exchange.
    for name, base, stop in (("cs", SCENARIOS / "deployed.json", 0.5), ("me", PAPER, 0.3)):
        path = write(tmp_path / f"{name}.json", {
            "name": name, "base": str(base), "axes": [kappa_axis()],
            "set": {"simulation.stop_time": stop, "simulation.output_interval": 0.05},
        })  # fmt: skip
        table = assert_warm_is_cold(path, tmp_path / name)
        assert table.count(b",ok,") >= 2


def test_vendor_arm_sweep_warm_equals_cold(tmp_path, vendor_fmu_shared):
    # In the worker's process (isolated runs start a child per run: cold either way).
    base = json.loads((SCENARIOS / "vendor_arm.json").read_text())
    base["plant"]["fmu"] = str(vendor_fmu_shared)
    path = write(tmp_path / "vendor.json", {
        "name": "vendor", "base": base, "set": {"simulation.stop_time": 0.3},
        "axes": [{"path": "controller.gamma", "values": [0.4, 0.5, 0.7]}],
    })  # fmt: skip
    assert assert_warm_is_cold(path, tmp_path, isolate=False).count(b",ok,") == 3


def fault_runs(tmp_path: Path, fault_fmu, faults: list[str]) -> Path:
    """Three gains on the healthy fault plant (no-op fmi2Reset), then one run of each fault."""
    base = json.loads(PAPER.read_text())
    base["plant"] = {"fmu": str(fault_fmu("none"))}
    base["simulation"]["stop_time"] = 1.5
    return write(tmp_path / "faults.json", {
        "name": "faults", "base": base, "axes": [
            {"path": ["plant.fmu"], "name": "fault", "labels": faults,
             "values": [str(fault_fmu(f)) for f in faults]},
            {"path": "controller.gamma", "values": [0.4, 0.5, 0.7]}],
    })  # fmt: skip


def test_fault_fmus_warm_equal_cold_and_fail_alone(tmp_path, fault_fmu):
    # In-process: the segfault kills the worker, whose runs are retried isolated;
    # isolated: the hang is killed by the watchdog.  One failed row per bad run,
    # and every row as the cold path gives it.
    for isolate, bad in ((False, "segfault"), (None, "hang")):
        (tmp_path / bad).mkdir()
        path = fault_runs(tmp_path / bad, fault_fmu, ["none", bad])
        lines = assert_warm_is_cold(path, tmp_path / bad, isolate).decode().splitlines()[1:]
        by_fault: dict[str, list[str]] = {}
        for line in lines:
            fault = line.split(",")[1]
            by_fault.setdefault(fault, []).append(line.split(",")[3])
        assert by_fault == {"none": ["ok"] * 3, bad: ["failed"] * 3}
