"""What an isolated FMU starts stays inside the run: descriptors, daemons in new sessions.

Cause 7 of issue 24.  The fault FMU ``daemon`` starts a daemon the classic way
(fork, setsid, fork) in fmi2Instantiate, keeping every descriptor, and from
t = 1 s loops forever.  Every wait has a deadline; nothing sleeps a fixed time.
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
from helpers.processes import DEADLINE, process_table, processes_marked, wait_until

from fmu_ctrl.process.parent_death import has_ended


def with_figures(scenario: Path) -> Path:
    """Turn the scenario's figures on (one small PNG each): a figure worker runs beside the FMU."""
    doc = json.loads(scenario.read_text())
    doc["output"].update(figures=True, figure_format="png", dpi=30)
    scenario.write_text(json.dumps(doc))
    return scenario


def simulate_command(scenario: Path) -> list[str]:
    return [sys.executable, "-m", "fmu_ctrl", "simulate", str(scenario), "--quiet", "--isolate"]


def test_a_setsid_daemon_of_the_fmu_neither_holds_up_the_figures_nor_outlives_the_run(
    tmp_path, fault_fmu
):
    """Before: the daemon held the figure worker's stdin, a 0.5 s run took over 120 s."""
    pid_file = tmp_path / "daemon.pid"
    scenario = with_figures(fault_scenario(tmp_path, fault_fmu("daemon"), stop_time=0.5))
    # Files, not pipes, for the output: a daemon holding a pipe would block the reader too.
    with open(tmp_path / "out", "w") as out, open(tmp_path / "err", "w") as err:
        proc = subprocess.run(
            simulate_command(scenario), stdout=out, stderr=err, timeout=DEADLINE,
            env=cli_env(FAULT_PLANT_PID_FILE=str(pid_file)),
        )  # fmt: skip
    assert proc.returncode == 0, (tmp_path / "err").read_text()
    assert "figure worker" not in (tmp_path / "err").read_text()  # "failed (no word for 120 s)"
    assert (tmp_path / "results" / "positions.png").exists()
    daemon = int(pid_file.read_text())
    wait_until(lambda: has_ended(daemon), "the daemon ended with the run")


def figure_worker_stdin(mark: str) -> str:
    """Return the pipe (``pipe:[inode]``) on the marked figure worker's standard input."""
    for pid in processes_marked(mark):
        if b"fmu_ctrl.outputs.figure_process" in process_table().get(pid, (0, b""))[1]:
            return os.readlink(f"/proc/{pid}/fd/0")
    return ""


def test_kill_9_of_fmu_ctrl_ends_the_fmu_its_daemon_and_the_figure_worker(tmp_path, fault_fmu):
    pid_file = tmp_path / "daemon.pid"
    scenario = with_figures(fault_scenario(tmp_path, fault_fmu("daemon"), stop_time=3.0))
    mark = uuid.uuid4().hex
    proc = subprocess.Popen(
        [*simulate_command(scenario), "--timeout", "1000"],
        env=cli_env(FAULT_PLANT_PID_FILE=str(pid_file), FMU_CTRL_TEST_MARK=mark),
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    try:
        wait_until(lambda: pid_file.exists() and pid_file.read_text().endswith("\n"),
                   "the daemon started", proc)  # fmt: skip
        wait_until(lambda: figure_worker_stdin(mark), "the figure worker started", proc)
        daemon = int(pid_file.read_text())
        held = {os.readlink(f"/proc/{daemon}/fd/{fd}") for fd in os.listdir(f"/proc/{daemon}/fd")}
        assert figure_worker_stdin(mark) not in held  # the child closed what it does not need
        assert not any(link.startswith("socket:") for link in held)
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    wait_until(lambda: processes_marked(mark) == [], "every process of the run gone")


def test_an_fmu_closing_its_descriptors_ends_the_run_in_one_line_with_the_rows(tmp_path, fault_fmu):
    scenario = fault_scenario(tmp_path, fault_fmu("close_fds"))
    proc = subprocess.run(
        simulate_command(scenario), capture_output=True, text=True, timeout=DEADLINE,
        env=cli_env(),
    )  # fmt: skip
    assert proc.returncode == 1
    assert "Traceback" not in proc.stderr
    rows, summary = results(tmp_path)
    assert summary["status"] == "failed"
    assert "pipe to fmu-ctrl" in summary["message"]
    assert proc.stderr.splitlines()[0] == f"fmu-ctrl: failed: {summary['message']}"
    assert 0.95 <= rows[-1][0] < 1.0  # every row before the FMU closed the pipe
