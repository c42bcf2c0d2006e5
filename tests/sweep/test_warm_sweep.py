"""Warm sweep workers give the cold path's ``runs.csv``; a crash or a hang is still one failed row.

Warm (the default): a worker keeps each plant FMU's instance between its runs
and resets it (fmu_ctrl/fmu/warm.py), and an isolated run goes to the isolation
child the worker keeps for its FMU, which keeps the instance the same way
(fmu_ctrl/isolation/kept.py); cold (``run_sweep(..., warm=False)``): every run
extracts, loads and instantiates afresh, isolated in a new child.  Each sweep
here repeats an FMU over several runs on one worker, so all runs but the first
are warm.
"""

import copy
import json
from pathlib import Path

import pytest
from helpers import PAPER, SCENARIOS
from helpers.kept_runs import in_one_worker
from helpers.sweep_cases import STALL_TIMEOUT, write

from fmu_ctrl.files import file_sha256
from fmu_ctrl.sweep.executor import LocalExecutor
from fmu_ctrl.sweep.file import load_sweep
from fmu_ctrl.sweep.output import runs_csv
from fmu_ctrl.sweep.run import run_sweep
from fmu_ctrl.sweep.worker import RunTask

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


@pytest.mark.parametrize("isolate", [False, None])
def test_vendor_arm_sweep_warm_equals_cold(tmp_path, vendor_fmu_shared, isolate):
    # In the worker's process, and isolated (None): all three runs in the worker's kept child.
    base = json.loads((SCENARIOS / "vendor_arm.json").read_text())
    base["plant"]["fmu"] = str(vendor_fmu_shared)
    path = write(tmp_path / "vendor.json", {
        "name": "vendor", "base": base, "set": {"simulation.stop_time": 0.3},
        "axes": [{"path": "controller.gamma", "values": [0.4, 0.5, 0.7]}],
    })  # fmt: skip
    assert assert_warm_is_cold(path, tmp_path, isolate).count(b",ok,") == 3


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


def test_segfault_in_process_warm_equals_cold_and_fails_alone(tmp_path, fault_fmu):
    # In-process: the segfault kills the worker, whose runs are retried isolated
    # (in a kept child when warm).  One failed row per bad run, every row as cold.
    path = fault_runs(tmp_path, fault_fmu, ["none", "segfault"])
    lines = assert_warm_is_cold(path, tmp_path, isolate=False).decode().splitlines()[1:]
    by_fault: dict[str, list[str]] = {}
    for line in lines:
        by_fault.setdefault(line.split(",")[1], []).append(line.split(",")[3])
    assert by_fault == {"none": ["ok"] * 3, "segfault": ["failed"] * 3}


def isolated_tasks(fmu: Path, stops: list[float], warm: bool) -> list[RunTask]:
    """Isolated runs of the paper's controller on the fault plant `fmu`, one per stop time.

    The fault plants fault from t = 1 s on (tests/data/fault_fmus/fault_plant.c):
    a run to 1.5 s crashes or hangs, one to 0.5 s is healthy.
    """
    base = json.loads(PAPER.read_text())
    base["plant"] = {"fmu": str(fmu)}
    tasks = []
    for i, stop in enumerate(stops):
        document = copy.deepcopy(base)
        document["simulation"].update(stop_time=stop, output_interval=0.05)
        document["controller"]["gamma"] = 0.4 + 0.1 * i
        tasks.append(RunTask(f"r{i}", document, file_sha256(fmu), True,
                             float(STALL_TIMEOUT), warm=warm))  # fmt: skip
    return tasks


@pytest.mark.parametrize("fault, why", [("segfault", "SIGSEGV"), ("hang", "watchdog killed")])
def test_isolated_runs_keep_their_child_and_a_fault_fails_one_run(tmp_path, fault_fmu, fault, why):
    # One worker: healthy runs share one kept child; the crash (or the hang, killed
    # by the watchdog) is one failed row; the next run is fine, in a new child.
    stops = [0.5, 0.5, 1.5, 0.5] if fault == "segfault" else [0.5, 1.5, 0.5]
    fmu = fault_fmu(fault)
    (tmp_path / "w").mkdir(), (tmp_path / "c").mkdir()
    warm, children = in_one_worker(isolated_tasks(fmu, stops, True), tmp_path / "w")
    cold, _ = in_one_worker(isolated_tasks(fmu, stops, False), tmp_path / "c")
    assert warm == cold
    assert [row["status"] for row in warm] == ["failed" if s > 1 else "ok" for s in stops]
    assert why in warm[stops.index(1.5)]["message"]
    assert children == 2  # the first child ran every run up to the fault
