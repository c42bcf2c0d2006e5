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


def processes() -> dict[int, tuple[int, bytes]]:
    """Every process now (from /proc): pid -> (parent pid, command line)."""
    found = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            parent = int((entry / "stat").read_text().rsplit(")", 1)[1].split()[1])
            found[int(entry.name)] = (parent, (entry / "cmdline").read_bytes())
        except (OSError, IndexError):  # gone meanwhile
            continue
    return found


def servers_of(client: int, table: dict[int, tuple[int, bytes]]) -> set[int]:
    """The forkserver `client` started (a set of one, or empty before it starts)."""
    return {pid for pid, (parent, line) in table.items()
            if parent == client and b"multiprocessing.forkserver" in line}  # fmt: skip


def workers_of(client: int, table: dict[int, tuple[int, bytes]]) -> set[int]:
    """The sweep workers below `client`: processes its forkserver forked."""
    servers = servers_of(client, table)
    return {pid for pid, (parent, _) in table.items() if parent in servers}


def session_of(leader: int) -> set[int]:
    """The pids of the processes in `leader`'s process group now."""
    found = set()
    for pid in processes():
        with contextlib.suppress(ProcessLookupError):
            if os.getpgid(pid) == leader:
                found.add(pid)
    return found


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="PR_SET_PDEATHSIG is Linux's")
@pytest.mark.parametrize("when", ["workers running", "forkserver just started"])
def test_a_sweep_killed_outright_leaves_no_forkserver_nor_worker(tmp_path, when):
    """kill -9 of `fmu-ctrl sweep`: its forkserver and workers follow (fmu_ctrl/sweep_tether.py).

    Also when killed before the server could tie itself to the client, with
    requests for workers already queued on its socket.
    """
    long_runs = small_sweep(tmp_path, set={"simulation.stop_time": 600.0})
    command = [sys.executable, "-m", "fmu_ctrl", "sweep", str(long_runs), "--out",
               str(tmp_path / "out"), "--quiet", "--workers", "2"]  # fmt: skip
    client = subprocess.Popen(command, start_new_session=True, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 300
        wanted = 2 if when == "workers running" else 0
        while not (servers_of(client.pid, table := processes())
                   and len(workers_of(client.pid, table)) >= wanted):  # fmt: skip
            assert client.poll() is None, "the sweep ended before its workers started"
            assert time.monotonic() < deadline, f"not {when} within 300 s"
            time.sleep(0.01)
        client.kill()
        client.wait()
        # PR_SET_PDEATHSIG acts at once; a server killed early first finishes its imports
        # (seconds, more on a loaded machine): a bound against a hang, not a timing.
        deadline = time.monotonic() + 300
        while (left := session_of(client.pid)) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert not left, [processes().get(pid, (0, b""))[1][:80] for pid in left]
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(client.pid, signal.SIGKILL)  # whatever is left of its session
