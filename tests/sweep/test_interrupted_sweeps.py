"""An interrupted sweep leaves no extraction or isolation folder in the temporary folder.

Issue 24: after Ctrl-C or SIGTERM of ``fmu-ctrl sweep``, the workers' folders
(``fmu-ctrl-isolated-*``, the extracted FMUs) stayed in ``$TMPDIR``.  Every
wait has a deadline; nothing sleeps a fixed time.
"""

import json
import shutil
import signal
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest
from helpers import PAPER, cli_env
from helpers.processes import DEADLINE, wait_until
from helpers.sweep_cases import write


def slow_sweep(tmp_path, fault_fmu):
    """Four isolated runs of 20 ms per co-simulation step: still running when interrupted."""
    base = json.loads(PAPER.read_text())
    base["plant"] = {"fmu": str(fault_fmu("slow", "cs"))}
    base["simulation"].update(mode="sampled", period=0.01, stop_time=100.0, output_interval=0.1)
    document = {"name": "slow", "base": base,
                "axes": [{"path": "controller.gamma", "values": [0.4, 0.5, 0.6, 0.7]}]}  # fmt: skip
    return write(tmp_path / "slow.json", document)


@pytest.fixture
def scratch():
    """A temporary folder of a short path (the forkserver's socket path must fit AF_UNIX)."""
    folder = Path(tempfile.mkdtemp(prefix="fmu-ctrl-test-", dir="/tmp"))
    yield folder
    shutil.rmtree(folder, ignore_errors=True)


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_an_interrupted_sweep_leaves_no_temporary_folder(tmp_path, fault_fmu, scratch, signum):
    proc = subprocess.Popen(
        [sys.executable, "-m", "fmu_ctrl", "sweep", str(slow_sweep(tmp_path, fault_fmu)),
         "--out", str(tmp_path / "out"), "--quiet", "--workers", "2"],
        env=cli_env(TMPDIR=str(scratch)), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
        text=True,
    )  # fmt: skip
    try:
        wait_until(lambda: any(scratch.rglob("*.so")), "an FMU extracted by a run", proc)
        proc.send_signal(signum)
        _, err = proc.communicate(timeout=DEADLINE)
    finally:
        proc.kill()
        proc.wait()
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    # The whole tree left, if any: which process still wrote there says where to look.
    assert sorted(str(p.relative_to(scratch)) for p in scratch.rglob("*")) == [], err
