"""A Dask cluster that stops running a sweep mid-way ends it, bounded, with the finished runs kept.

Issue 24: workers that all left the scheduler mid-sweep, or a scheduler that
went quiet after the handshake, left the remaining runs waiting forever.  Here
the first run finishes and the others are held in the worker until it is
killed (or the scheduler is stopped with SIGSTOP); the bounds are lowered, not
waited for.  The scheduler and the worker are processes of their own, so that
they can be killed and stopped.
"""

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from distributed import Client
from helpers.sweep_cases import rows, small_sweep, sweep

import fmu_ctrl.sweep.dask_cluster as dask_cluster
from fmu_ctrl.sweep.run import JOURNAL

#: Seconds within which a test's processes must be up, or a run finished (a bound, not a wait).
UP_WITHIN = 120.0


def until(condition, what: str) -> None:
    """Return once `condition()` holds; fail the test after :data:`UP_WITHIN` seconds."""
    deadline = time.monotonic() + UP_WITHIN
    while not condition():
        assert time.monotonic() < deadline, f"{what} not within {UP_WITHIN:g} s"
        time.sleep(0.05)


def started(*module_and_flags: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", *module_and_flags],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)  # fmt: skip


@pytest.fixture
def cluster(tmp_path):
    """A scheduler process and one worker process (no nanny: killed, it stays gone)."""
    file = tmp_path / "scheduler.json"
    scheduler = started("distributed.cli.dask_scheduler", "--scheduler-file", str(file),
                        "--host", "127.0.0.1", "--port", "0", "--no-dashboard")  # fmt: skip
    until(lambda: file.exists() and file.stat().st_size > 0, "the scheduler")
    address = json.loads(file.read_text())["address"]
    worker = started("distributed.cli.dask_worker", address, "--no-nanny",
                     "--nthreads", "1", "--no-dashboard")  # fmt: skip
    with Client(address, timeout=f"{UP_WITHIN}s") as client:  # the worker joined: then the sweep
        client.wait_for_workers(1, timeout=UP_WITHIN)
    yield {"address": address, "scheduler": scheduler, "worker": worker}
    for process in (worker, scheduler):
        process.send_signal(signal.SIGCONT)
        process.kill()
        process.wait()


@pytest.fixture
def held_runs(tmp_path, monkeypatch):
    """Let the first run that starts finish; hold every other in its worker."""
    marker = str(tmp_path / "first-run-started")

    def first_only(task, fmu_bytes=None):  # pickled by value: a worker process runs it
        import os
        import threading

        from fmu_ctrl.sweep.worker import run_task

        try:
            os.close(os.open(marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY))
        except FileExistsError:
            threading.Event().wait(600)  # until the test kills this worker
        return run_task(task, fmu_bytes)

    monkeypatch.setattr(dask_cluster, "run_task", first_only)
    monkeypatch.setattr(dask_cluster, "CONNECT_TIMEOUT", 1.0)
    monkeypatch.setattr(dask_cluster, "WORKER_TIMEOUT", 1.0)


def after_the_first_run(out: Path, action) -> threading.Thread:
    """Start a thread that calls `action` once the journal holds a finished run."""
    journal = out / JOURNAL

    def watch() -> None:
        until(lambda: journal.exists() and journal.read_bytes().count(b"\n") >= 1, "a run")
        action()

    thread = threading.Thread(target=watch, daemon=True)
    thread.start()
    return thread


def stopped_with_one_run(tmp_path, capsys, address: str, action) -> None:
    """Sweep on `address`, `action` after the first run: exit 1, one line, that run kept."""
    path, out = small_sweep(tmp_path), tmp_path / "out"
    watcher = after_the_first_run(out, action)
    started_at = time.monotonic()
    assert sweep(path, out, "--dask", address) == 1
    ended_in = time.monotonic() - started_at
    watcher.join()
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert err.startswith(f"fmu-ctrl: error: --dask {address}: no worker"), err
    assert "for 1 s with 3 runs left; 1 finished runs kept in" in err, err
    assert "--resume" in err
    assert len(rows(out)) == 1 and (out / JOURNAL).read_bytes().count(b"\n") == 1
    assert ended_in < UP_WITHIN
    # The rest, resumed on local workers: all four, the first not run again.
    assert sweep(path, out, "--resume", "--workers", "1") == 0
    assert len(rows(out)) == 4 and (out / JOURNAL).read_bytes().count(b"\n") == 4


def test_workers_that_leave_mid_sweep_end_it_with_the_finished_runs_kept(
    tmp_path, capsys, cluster, held_runs
):
    stopped_with_one_run(tmp_path, capsys, cluster["address"], cluster["worker"].kill)


def test_a_scheduler_that_goes_quiet_mid_sweep_ends_it_with_the_finished_runs_kept(
    tmp_path, capsys, cluster, held_runs
):
    stop = lambda: os.kill(cluster["scheduler"].pid, signal.SIGSTOP)  # noqa: E731
    stopped_with_one_run(tmp_path, capsys, cluster["address"], stop)
