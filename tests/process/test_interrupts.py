"""Signals during a run, its clean-up and its writing: rows and summary reach the disk.

Every wait is for a condition (a file appearing, the process ending) with a
deadline; the gap between two signals is part of the attack, not a hope that
something has happened by then.
"""

import json
import os
import signal
import subprocess
import sys
import time
import uuid
from pathlib import Path

import pytest
from helpers import ROOT, cli_env
from helpers.processes import DEADLINE, processes_marked, wait_until

from fmu_ctrl.process.interrupts import RunSignals, masked, signals_received


def start_run(tmp_path: Path, figures: bool, flags: list[str], stop_time: str):
    out, scratch = tmp_path / "out", tmp_path / "scratch"
    scratch.mkdir()
    doc = json.loads((ROOT / "scenarios" / "paper.json").read_text())
    doc["output"]["figures"] = figures
    scenario = tmp_path / "paper.json"
    scenario.write_text(json.dumps(doc))
    mark = f"FMU_CTRL_TEST_MARK={uuid.uuid4().hex}"
    proc = subprocess.Popen(
        [sys.executable, "-m", "fmu_ctrl", "simulate", str(scenario),
         "--stop-time", stop_time, "--out", str(out), "--quiet", *flags],
        env=cli_env(TMPDIR=str(scratch), FMU_CTRL_TEST_MARK=mark), stdout=subprocess.PIPE,
        stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    return proc, out, scratch, mark


def check_interrupted_files(out: Path, scratch: Path, mark: str) -> dict:
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted"
    assert summary["message"].startswith("interrupted by the user")
    lines = (out / "results.csv").read_text().splitlines()
    assert len(lines) - 1 == summary["samples"]  # header + every row computed (maybe none yet)
    assert not [p for p in out.iterdir() if p.name.endswith(".part")]
    assert list(scratch.iterdir()) == []  # extracted FMU and the child's folder removed
    assert processes_marked(mark) == []
    return summary


@pytest.mark.parametrize(
    ("signum", "flags", "gap"),
    [
        pytest.param(signal.SIGTERM, [], 0.0, id="SIGTERM-0ms"),
        pytest.param(signal.SIGINT, [], 0.01, id="SIGINT-10ms"),
        pytest.param(signal.SIGTERM, [], 0.05, id="SIGTERM-50ms"),
        pytest.param(signal.SIGTERM, ["--isolate"], 0.0, id="SIGTERM-isolated-0ms"),
        pytest.param(signal.SIGINT, ["--isolate"], 0.03, id="SIGINT-isolated-30ms"),
    ],
)
def test_two_signals_mid_run_at_any_gap_leave_rows_and_an_interrupted_summary(
    tmp_path, plant_fmu_path, signum, flags, gap
):
    """The second signal lands during the first one's clean-up (extraction folder, child)."""
    proc, out, scratch, mark = start_run(tmp_path, False, flags, "1000")
    try:
        wait_until(lambda: any(scratch.rglob("*.so")), "extracted FMU", proc)
        proc.send_signal(signum)
        time.sleep(gap)
        proc.send_signal(signum)
        _, err = proc.communicate(timeout=DEADLINE)
    finally:
        proc.kill()
    assert proc.returncode == 130, err
    summary = check_interrupted_files(out, scratch, mark)
    assert summary["end_time"] < 1000
    assert "Traceback" not in err


@pytest.mark.parametrize("gap", [0.02], ids=["20ms"])
def test_two_signals_while_figures_are_written_keep_every_file(tmp_path, plant_fmu_path, gap):
    """results.csv is on disk, the figures are being drawn: both signals are held back."""
    proc, out, scratch, mark = start_run(tmp_path, True, [], "2")
    try:
        wait_until(lambda: (out / "results.csv").exists(), "results.csv", proc)
        proc.send_signal(signal.SIGINT)
        time.sleep(gap)
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=DEADLINE)
    finally:
        proc.kill()
    assert proc.returncode == 130, err
    names = {p.name for p in out.iterdir()}
    assert {"results.csv", "summary.json", "positions.png", "nussbaum.png"} <= names
    summary = json.loads((out / "summary.json").read_text())
    # The run itself had finished: it says so, and why the exit status is 130.
    assert summary["status"] == "interrupted"
    assert "while the results were written" in summary["message"]
    assert summary["end_time"] == 2.0
    assert list(scratch.iterdir()) == [] and processes_marked(mark) == []


def test_a_third_signal_leaves_at_once_and_still_removes_temporary_folders(
    tmp_path, plant_fmu_path
):
    proc, out, scratch, mark = start_run(tmp_path, False, ["--isolate"], "1000")
    try:
        wait_until(lambda: any(scratch.rglob("*.so")), "extracted FMU", proc)
        for _ in range(3):
            proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=DEADLINE)
    finally:
        proc.kill()
    assert proc.returncode == 130
    # Either the run's normal ending won the race or the third signal cut it short.
    assert "received three times: leaving at once" in err or (out / "summary.json").exists()
    assert list(scratch.iterdir()) == []
    assert processes_marked(mark) == []


def test_a_signal_inside_a_masked_block_is_held_until_it_ends():
    """Deterministic: the signal is sent to this process from inside the block."""
    with RunSignals() as signals:
        with pytest.raises(KeyboardInterrupt), signals.interruptible():
            with masked():
                os.kill(os.getpid(), signal.SIGINT)
                for _ in range(1000):  # the handler runs between bytecodes: give it many
                    pass
                assert signals_received() == 1  # arrived, recorded, not raised here
            pytest.fail("the held-back interrupt must be raised when the block ends")


def test_a_second_signal_never_raises_again():
    before = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    with RunSignals() as signals:
        with pytest.raises(KeyboardInterrupt), signals.interruptible():
            os.kill(os.getpid(), signal.SIGTERM)
            for _ in range(1000):
                pass
        # Clean-up after the first interrupt: a second one is only counted.
        with signals.interruptible():
            os.kill(os.getpid(), signal.SIGINT)
            for _ in range(1000):
                pass
        assert signals_received() == 2 and signals.interrupted
    # A library caller's handlers come back, interrupted or not.
    assert {s: signal.getsignal(s) for s in before} == before


def run_probe(probe: str) -> subprocess.CompletedProcess:
    """Run Python code in a fresh interpreter (its signal handlers are its own)."""
    return subprocess.run([sys.executable, "-c", probe], env=cli_env(), capture_output=True,
                          text=True, timeout=600)  # fmt: skip


def test_a_signal_after_an_interrupted_run_ends_neither_kills_nor_raises():
    """The second SIGTERM/SIGINT may land after the command's block: it is ignored there."""
    probe = (
        "import os, signal\n"
        "from fmu_ctrl.process.interrupts import RunSignals, signals_received\n"
        "for signum in (signal.SIGTERM, signal.SIGINT):\n"
        "    with RunSignals(leaving_after_interrupt=True):\n"
        "        os.kill(os.getpid(), signum)\n"
        "    os.kill(os.getpid(), signum)  # ignored from here on\n"
        "    assert signals_received() == 1, signals_received()\n"
        "print('alive')\n"
    )
    done = run_probe(probe)
    assert (done.returncode, done.stdout.strip()) == (0, "alive"), done.stderr


def test_an_interrupted_command_ignores_signals_while_the_interpreter_winds_down():
    """Python's teardown restores default handlers: SIGTERM there would end with -15, not 130."""
    probe = (
        "import signal, sys\n"
        "import fmu_ctrl.cli.main as cli\n"
        "import fmu_ctrl.cli.simulate as simulate\n"
        "for status in (0, 130):\n"
        "    simulate.run = lambda args, status=status: status\n"
        "    assert cli.main(['simulate', 'x.json']) == status\n"
        "    print(status, signal.getsignal(signal.SIGTERM) is signal.SIG_IGN,\n"
        "          signal.getsignal(signal.SIGINT) is signal.SIG_IGN)\n"
    )
    done = run_probe(probe)
    assert done.stdout.split("\n")[:2] == ["0 False False", "130 True True"], done.stderr
