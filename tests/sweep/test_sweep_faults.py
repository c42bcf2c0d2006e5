"""``fmu-ctrl sweep`` on local workers with faulty FMUs: one failed row per bad run."""

import contextlib
import os
import signal
import subprocess
import sys
import uuid

import pytest
from helpers.processes import process_table, processes_marked, wait_until
from helpers.sweep_cases import (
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


def servers_of(client: int, table: dict[int, tuple[int, bytes]]) -> set[int]:
    """The forkserver `client` started (a set of one, or empty before it starts)."""
    return {pid for pid, (parent, line) in table.items()
            if parent == client and b"multiprocessing.forkserver" in line}  # fmt: skip


def workers_of(client: int, table: dict[int, tuple[int, bytes]]) -> set[int]:
    """The sweep workers below `client`: processes its forkserver forked."""
    servers = servers_of(client, table)
    return {pid for pid, (parent, _) in table.items() if parent in servers}


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="PR_SET_PDEATHSIG is Linux's")
@pytest.mark.parametrize("when", ["workers running", "forkserver just started"])
def test_a_sweep_killed_outright_leaves_no_forkserver_nor_worker(tmp_path, when):
    """kill -9 of `fmu-ctrl sweep`: its forkserver and workers follow (fmu_ctrl/sweep/tether.py).

    Also when killed before the server could tie itself to the client, with
    requests for workers already queued on its socket.
    """
    long_runs = small_sweep(tmp_path, set={"simulation.stop_time": 600.0})
    command = [sys.executable, "-m", "fmu_ctrl", "sweep", str(long_runs), "--out",
               str(tmp_path / "out"), "--quiet", "--workers", "2"]  # fmt: skip
    mark = f"FMU_CTRL_TEST_MARK={uuid.uuid4().hex}"  # inherited by everything the sweep starts
    env = {**os.environ, mark.split("=")[0]: mark.split("=")[1]}
    client = subprocess.Popen(command, start_new_session=True, stderr=subprocess.DEVNULL, env=env)
    wanted = 2 if when == "workers running" else 0
    try:
        wait_until(lambda: servers_of(client.pid, table := process_table())
                   and len(workers_of(client.pid, table)) >= wanted, when, client,
                   deadline=300)  # fmt: skip
        client.kill()
        client.wait()
        # PR_SET_PDEATHSIG acts at once; a server killed early first finishes its imports
        # (seconds, more on a loaded machine): a bound against a hang, not a timing.
        wait_until(lambda: processes_marked(mark) == [], "every process gone", deadline=300)
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(client.pid, signal.SIGKILL)  # whatever is left of its session
