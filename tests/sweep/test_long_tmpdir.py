"""``fmu-ctrl sweep`` with a long ``$TMPDIR``: local workers start (their socket elsewhere).

Issue 24: a ``$TMPDIR`` over ~100 characters made the sweep end in a traceback
``OSError: AF_UNIX path too long`` from multiprocessing's forkserver, whose
socket goes into a folder made in the temporary folder.  That folder is now
made in a short parent instead (fmu_ctrl/sweep/executor.py); with none
usable, one line names TMPDIR and the limit.
"""

import subprocess
import sys

from helpers import cli_env, run_cli
from helpers.sweep_cases import rows, small_sweep


def long_tmpdir(tmp_path):
    folder = tmp_path / ("t" * 60) / ("m" * 60)
    folder.mkdir(parents=True)
    assert len(str(folder)) > 120
    return folder


def test_a_sweep_runs_with_a_long_tmpdir(tmp_path):
    temp, out = long_tmpdir(tmp_path), tmp_path / "out"
    done = run_cli("sweep", small_sweep(tmp_path), "--out", out, "--workers", "1",
                   "--quiet", env={"TMPDIR": str(temp)})  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert "Traceback" not in done.stderr
    assert len(rows(out)) == 4
    assert list(temp.iterdir()) == []  # the sweep's own temporary folder removed


def test_without_a_short_parent_a_long_tmpdir_is_one_line(tmp_path):
    temp, out = long_tmpdir(tmp_path), tmp_path / "out"
    script = (
        "import sys, fmu_ctrl.sweep.executor as e; e.SHORT_TEMP_PARENTS = ();"
        "from fmu_ctrl.cli.main import main; sys.exit(main(sys.argv[1:]))"
    )
    arguments = ["sweep", str(small_sweep(tmp_path)), "--out", str(out), "--workers", "1"]
    done = subprocess.run([sys.executable, "-c", script, *arguments], capture_output=True,
                          text=True, timeout=600, env=cli_env(TMPDIR=str(temp)))  # fmt: skip
    assert done.returncode == 2, done.stderr
    assert done.stderr.count("\n") == 1 and "Traceback" not in done.stderr, done.stderr
    assert done.stderr.startswith(f"fmu-ctrl: error: TMPDIR={temp}: longer than the 71 bytes")
