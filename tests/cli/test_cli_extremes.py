"""Numeric extremes, devices and closed pipes on the command line: one line, no traceback."""

import subprocess
import sys

import pytest
from helpers import ROOT, cli_env

from fmu_ctrl.cli.main import main

PAPER = str(ROOT / "scenarios" / "paper.json")
TOO_LARGE = "check-gains: the gains or the period are beyond what a double-precision review"


@pytest.mark.parametrize(
    ("flags", "start"),
    [
        pytest.param(["--gamma", "1e200"], TOO_LARGE, id="gamma-1e200"),
        pytest.param(["--kp", "1e308", "--ki", "1e308", "--kd", "1e308"], TOO_LARGE,
                     id="pid-1e308"),
        pytest.param(["--period", "1e300"], TOO_LARGE, id="period-1e300"),
        pytest.param(["--k-eff", "/dev/zero"], "/dev/zero: not a regular file", id="k-eff-device"),
    ],
)  # fmt: skip
def test_check_gains_extremes_are_one_line_and_status_2(capsys, flags, start):
    assert main(["check-gains", PAPER, *flags]) == 2
    captured = capsys.readouterr()
    assert captured.err.startswith(f"fmu-ctrl: error: {start}")
    assert captured.err.count("\n") == 1


def test_a_report_under_a_file_is_one_line(tmp_path, capsys):
    a_file = tmp_path / "a_file"
    a_file.write_text("mine")
    assert main(["check-gains", PAPER, "--report", str(a_file / "review.md")]) == 2
    assert capsys.readouterr().err == (
        f"fmu-ctrl: error: {a_file}/review.md: cannot write the report: a parent is not a "
        "directory\n"
    )
    assert a_file.read_text() == "mine"


def test_validate_refuses_a_device_before_reading_it(capsys):
    assert main(["validate", "/dev/zero"]) == 2
    assert capsys.readouterr().err == (
        "fmu-ctrl: error: /dev/zero: not a regular file (a device); not read\n"
    )


def test_a_closed_pipe_ends_with_one_line_and_no_traceback():
    """``fmu-ctrl validate ... | head -1``: the reader leaves after the first line."""
    many = [PAPER] * 400  # more than one buffer of output
    proc = subprocess.Popen(
        [sys.executable, "-m", "fmu_ctrl", "validate", *many],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=cli_env(),
    )  # fmt: skip
    first = proc.stdout.readline()
    proc.stdout.close()  # what head does after its line
    err = proc.stderr.read().decode()
    proc.wait(timeout=600)  # only ends a hung process; loaded machines are slow
    assert first == f"{PAPER}: ok\n".encode()
    assert err == "fmu-ctrl: error: output closed early (broken pipe)\n"
    assert proc.returncode == 1


def test_a_stop_time_whose_row_count_overflows_is_one_line(capsys):
    """--stop-time 1e308 over 0.01 s: OverflowError in the bounds check before (issue 24)."""
    paper = ROOT / "scenarios" / "paper.json"
    assert main(["validate", str(paper), "--stop-time", "1e308"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"fmu-ctrl: error: {paper}: --stop-time: the run needs about inf MiB")
    assert err.count("\n") == 1


def test_a_set_path_of_5000_segments_is_one_line(tmp_path, capsys):
    """A deep `set` path built 5000 nested objects and a RecursionError (issue 24)."""
    import json

    sweep = tmp_path / "deep.json"
    sweep.write_text(json.dumps({
        "name": "deep", "base": str(ROOT / "scenarios" / "paper.json"),
        "set": {".".join(["a"] * 5000): 1},
        "axes": [{"path": "plant.parameters.m2", "values": [1.0]}],
    }))  # fmt: skip
    assert main(["sweep", str(sweep), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.endswith(": 5000 segments, more than 32 (no scenario key is nested that deep)\n")
    assert err.count("\n") == 1 and not (tmp_path / "out").exists()
