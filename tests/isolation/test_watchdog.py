"""The watchdog counts FMU calls, the child dies with its parent, limits hold in every loop.

Causes 9 (process group), 10, 11 and 12 of issue 11.  Every wait is for a
condition with a deadline; nothing assumes an idle machine.
"""

import json
import os
import signal
import subprocess
import sys
import uuid
from pathlib import Path

from helpers import cli_env
from helpers.fault_runs import fault_scenario, results
from helpers.processes import DEADLINE, processes_marked, wait_until

from fmu_ctrl.cli.main import main


def pid_alive(pid: int) -> bool:
    """Whether `pid` is a live process (a zombie waiting to be reaped counts as gone)."""
    try:
        return "\nState:\tZ" not in Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return False


def test_a_slow_but_healthy_co_simulation_fmu_outlives_a_short_timeout(tmp_path, fault_fmu, capsys):
    """20 ms per doStep, a row every 2 s of simulated time (100 steps, 2 s of wall time).

    With progress counted per output row the watchdog (1 s) killed it at t = 0;
    the child's start-up (seconds on a loaded machine) is not counted either.
    """
    fmu = fault_fmu("slow", "cs")
    scenario = fault_scenario(
        tmp_path, fmu, stop_time=4.0, mode="sampled", period=0.02, output_interval=2.0
    )
    status = main(["simulate", str(scenario), "--quiet", "--isolate", "--timeout", "1"])
    assert status == 0, capsys.readouterr().err
    rows, summary = results(tmp_path)
    assert summary["status"] == "ok"
    assert [row[0] for row in rows] == [0.0, 2.0, 4.0]


def test_garbage_on_the_pipe_ends_the_run_without_blocking(tmp_path, fault_fmu, capsys):
    """At t = 1 the FMU writes a 1 GiB length header into the pipe; the rows before it stay."""
    scenario = fault_scenario(tmp_path, fault_fmu("garbage"))
    assert main(["simulate", str(scenario), "--quiet", "--isolate"]) == 1
    err = capsys.readouterr().err.splitlines()
    rows, summary = results(tmp_path)
    assert summary["status"] == "failed"
    assert summary["message"].startswith(
        "malformed message on the pipe (1073741824 bytes announced, limit 64 MiB): killed the "
        "FMU process at t = "
    )
    assert err[0] == f"fmu-ctrl: failed: {summary['message']}"
    assert 0.9 < rows[-1][0] <= 1.0


def test_the_isolated_child_dies_when_fmu_ctrl_is_killed(tmp_path, fault_fmu):
    """kill -9 of fmu-ctrl while the FMU spins forever: the child must not spin on."""
    scenario = fault_scenario(tmp_path, fault_fmu("hang"), stop_time=3.0)
    scratch = tmp_path / "scratch"
    scratch.mkdir()
    mark = f"FMU_CTRL_TEST_MARK={uuid.uuid4().hex}"
    proc = subprocess.Popen(
        [sys.executable, "-m", "fmu_ctrl", "simulate", str(scenario), "--quiet", "--isolate",
         "--timeout", "1000"],
        env=cli_env() | {"TMPDIR": str(scratch), "FMU_CTRL_TEST_MARK": mark},
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    try:
        wait_until(lambda: any(scratch.rglob("*.so")), "FMU extracted by the child")
        assert len(processes_marked(mark)) >= 2  # fmu-ctrl and its child
    finally:
        proc.kill()
        proc.wait()
    wait_until(lambda: processes_marked(mark) == [], "every process gone")


def test_a_daemon_forked_by_the_fmu_does_not_outlive_the_run(tmp_path, fault_fmu, monkeypatch):
    pid_file = tmp_path / "daemon.pid"
    monkeypatch.setenv("FAULT_PLANT_PID_FILE", str(pid_file))
    scenario = fault_scenario(tmp_path, fault_fmu("fork"), stop_time=0.5)
    assert main(["simulate", str(scenario), "--quiet", "--isolate"]) == 0
    wait_until(pid_file.exists, "daemon pid written")
    daemon = int(pid_file.read_text())
    wait_until(lambda: not pid_alive(daemon), "daemon killed")


def test_the_wall_time_limit_holds_inside_one_co_simulation_period(tmp_path, fault_fmu, capsys):
    """1000 doStep calls of 20 ms per period (20 s), a 1 s budget: stopped inside the first period.

    (A million calls of a fast FMU no longer outlast 1 s: the compiled loop runs them in C.)
    """
    scenario = fault_scenario(
        tmp_path, fault_fmu("slow", "cs"), stop_time=1.0, mode="sampled", period=0.5,
        output_interval=0.5, substeps=1000, limits={"max_wall_time": 1.0},
    )  # fmt: skip
    assert main(["simulate", str(scenario), "--quiet", "--no-isolate"]) == 1
    rows, summary = results(tmp_path)
    assert summary["status"] == "diverged"
    assert summary["message"] == "wall-time limit of 1 s reached (stopped at t = 0 s)"
    assert [row[0] for row in rows] == [0.0]
    assert capsys.readouterr().err.splitlines()[0] == f"fmu-ctrl: diverged: {summary['message']}"


def test_an_fmu_calling_exit_in_process_does_not_look_like_success(tmp_path, fault_fmu):
    scenario = fault_scenario(tmp_path, fault_fmu("exit"))
    scratch = tmp_path / "scratch"
    scratch.mkdir()
    proc = subprocess.run(
        [sys.executable, "-m", "fmu_ctrl", "simulate", str(scenario), "--quiet", "--no-isolate"],
        capture_output=True, text=True, timeout=DEADLINE, env=cli_env() | {"TMPDIR": str(scratch)},
    )  # fmt: skip
    assert proc.returncode == 1
    assert proc.stderr == (
        "fmu-ctrl: failed: the FMU ended the program (exit() called inside an FMU function); "
        "the results of this run are lost (use --isolate)\n"
    )
    assert list(scratch.iterdir()) == []


def test_an_fmu_calling_exit_when_isolated_keeps_the_rows(tmp_path, fault_fmu, capsys):
    scenario = fault_scenario(tmp_path, fault_fmu("exit"))
    assert main(["simulate", str(scenario), "--quiet", "--isolate"]) == 1
    rows, summary = results(tmp_path)
    assert summary["message"].startswith("FMU process exited with status 0 before reporting")
    assert 0.9 < rows[-1][0] <= 1.0


def test_an_fmu_that_changes_directory_cannot_move_a_relative_output(tmp_path, fault_fmu):
    scenario = fault_scenario(tmp_path, fault_fmu("chdir"), stop_time=0.1)
    doc = json.loads(scenario.read_text())
    doc["output"]["directory"] = "relative_out"
    scenario.write_text(json.dumps(doc))
    proc = subprocess.run(
        [sys.executable, "-m", "fmu_ctrl", "simulate", str(scenario), "--quiet", "--no-isolate"],
        capture_output=True, text=True, timeout=DEADLINE, env=cli_env(), cwd=tmp_path,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "relative_out" / "summary.json").is_file()
    assert not Path("/relative_out").exists()


def test_a_hung_child_group_is_killed_by_signal_not_left_running(tmp_path, fault_fmu, capsys):
    """The hang at t = 1 is ended by the watchdog counting FMU calls, not output rows."""
    scenario = fault_scenario(tmp_path, fault_fmu("hang"))
    assert main(["simulate", str(scenario), "--quiet", "--timeout", "2"]) == 1
    rows, summary = results(tmp_path)
    assert summary["message"].startswith("no progress for 2 s: watchdog killed the FMU process")
    assert 0.9 < rows[-1][0] <= 1.0
    assert os.getpgid(0) == os.getpgrp()  # the test process itself was left alone
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_a_pickle_on_the_pipe_is_not_run_and_rows_stay(tmp_path, fault_fmu, capsys, monkeypatch):
    """At t = 1 the FMU writes a framed pickle that would create a file: data only, run failed."""
    marker = tmp_path / "pwned"
    monkeypatch.setenv("FAULT_PLANT_MARKER", str(marker))
    scenario = fault_scenario(tmp_path, fault_fmu("pickle"))
    assert main(["simulate", str(scenario), "--quiet", "--isolate"]) == 1
    err = capsys.readouterr().err.splitlines()
    assert not marker.exists()  # nothing the child sent was executed
    rows, summary = results(tmp_path)
    assert summary["status"] == "failed"
    assert summary["message"].startswith(
        "malformed message on the pipe (a message of unknown kind b'c'): killed the FMU process "
        "at t = "
    )
    assert err[0] == f"fmu-ctrl: failed: {summary['message']}" and "Traceback" not in err
    assert 0.9 < rows[-1][0] <= 1.0
