"""``fmu-ctrl sweep`` on local workers with faulty FMUs: one failed row per bad run."""

import contextlib
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from sweep_cases import (
    STALL_TIMEOUT,
    assert_hang_and_segfault_failed_alone,
    fault_sweep,
    rows,
    small_sweep,
    sweep,
)


def test_hanging_and_crashing_runs_are_one_failed_row_each(tmp_path, fault_fmu):
    path = fault_sweep(tmp_path, fault_fmu, ["none", "hang", "segfault"])
    assert sweep(path, tmp_path / "out", "--timeout", STALL_TIMEOUT, "--workers", "2") == 0
    assert_hang_and_segfault_failed_alone(tmp_path / "out")


def test_a_crash_in_a_local_worker_fails_only_its_run(tmp_path, fault_fmu):
    # In-process, the segfault kills a pool worker; its runs are retried isolated.
    path = fault_sweep(tmp_path, fault_fmu, ["none", "segfault"])
    assert sweep(path, tmp_path / "out", "--workers", "2", "--no-isolate") == 0
    by_fault = {r["fault"]: r for r in rows(tmp_path / "out")}
    assert by_fault["none"]["status"] == "ok"
    assert by_fault["segfault"]["status"] == "failed"
    assert "SIGSEGV" in by_fault["segfault"]["message"]


def descendants(root: int) -> set[int]:
    """The pids of every process below `root` now (from /proc)."""
    parents = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
        except (OSError, IndexError):  # not a process, or gone meanwhile
            continue
        parents[int(entry.name)] = int(fields[1])
    found, frontier = set(), {root}
    while frontier:
        frontier = {pid for pid, parent in parents.items() if parent in frontier} - found
        found |= frontier
    return found


def alive(pids: set[int]) -> set[int]:
    return {pid for pid in pids if Path(f"/proc/{pid}").exists()}


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="PR_SET_PDEATHSIG is Linux's")
def test_a_sweep_killed_outright_leaves_no_forkserver_nor_worker(tmp_path):
    """kill -9 of `fmu-ctrl sweep`: its forkserver and workers follow (fmu_ctrl/sweep_tether.py)."""
    long_runs = small_sweep(tmp_path, set={"simulation.stop_time": 600.0})
    command = [sys.executable, "-m", "fmu_ctrl", "sweep", str(long_runs), "--out",
               str(tmp_path / "out"), "--quiet", "--workers", "2"]  # fmt: skip
    client = subprocess.Popen(command, start_new_session=True, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 300
        # Wait for the workers: grandchildren of the client (children of its forkserver).
        while len(below := descendants(client.pid)) < 4 and time.monotonic() < deadline:
            assert client.poll() is None, "the sweep ended before its workers started"
            time.sleep(0.1)
        assert len(below) >= 4, below  # forkserver, resource tracker, two workers
        client.kill()
        client.wait()
        deadline = time.monotonic() + 60  # PR_SET_PDEATHSIG acts at once; never without it
        while alive(below) and time.monotonic() < deadline:
            time.sleep(0.1)
        left = [Path(f"/proc/{p}/cmdline").read_bytes()[:80] for p in alive(below)]
        assert not left, left
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(client.pid, signal.SIGKILL)  # whatever is left of its session
