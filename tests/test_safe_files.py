"""The one safe writer and the one bounded reader (fmu_ctrl/files.py): issue 24, causes 2 and 4.

Every `-o`/`--report` of the tool replaces only a regular file, atomically,
at the umask's mode, and never writes through a link or into a device or a
FIFO; every input file is read only if it is a regular file, up to a limit.
The CLI cases run as a user would (a subprocess with a timeout), since
before the fix a FIFO blocked the command for good.
"""

import errno
import os
import stat
from pathlib import Path

import pytest
from helpers import PAPER, run_cli

from fmu_ctrl.exceptions import InputError
from fmu_ctrl.files import NotARegularFile, read_regular_file, replace_file

#: Bound on a command refused before any work (a hang fails the test instead of stalling it).
QUICK = 120.0


def planted(tmp_path: Path, kind: str, name: str) -> tuple[Path, Path]:
    """Put `kind` (symlink, fifo, directory) at tmp_path/name; return it and a file of the user."""
    target, mine = tmp_path / name, tmp_path / "mine.txt"
    mine.write_text("the user's own file")
    if kind == "symlink":
        target.symlink_to(mine)
    elif kind == "fifo":
        os.mkfifo(target)
    else:
        target.mkdir()
    return target, mine


def assert_refused(proc, target: Path, kind: str) -> None:
    article = {"symlink": "a symbolic link", "fifo": "a FIFO", "directory": "a directory"}[kind]
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr == (
        f"fmu-ctrl: error: {target}: not a regular file ({article}); fmu-ctrl replaces only "
        "regular files\n"
    )


@pytest.mark.parametrize("kind", ["symlink", "fifo", "directory"])
@pytest.mark.parametrize("command", ["export-ssp", "export-controller"])
def test_an_export_replaces_only_a_regular_file(tmp_path, command, kind):
    target, mine = planted(tmp_path, kind, "out.zip")
    proc = run_cli(command, PAPER, "-o", target, timeout=QUICK)
    assert_refused(proc, target, kind)
    assert mine.read_text() == "the user's own file"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mine.txt", "out.zip"]


@pytest.mark.parametrize("kind", ["symlink", "fifo"])
def test_a_report_replaces_only_a_regular_file(tmp_path, kind):
    target, mine = planted(tmp_path, kind, "review.md")
    proc = run_cli("check-gains", PAPER, "--report", target, timeout=QUICK)
    assert_refused(proc, target, kind)
    assert mine.read_text() == "the user's own file"


def test_the_exported_controller_fmu_has_the_umask_mode(tmp_path):
    target = tmp_path / "controller.fmu"
    proc = run_cli("export-controller", PAPER, "-o", target, timeout=QUICK * 3)
    assert proc.returncode == 0, proc.stderr
    assert stat.S_IMODE(target.stat().st_mode) == 0o644  # cli_env's umask 022, not mkstemp's 0600
    assert [p.name for p in tmp_path.iterdir()] == ["controller.fmu"]


def fake_sweep(tmp_path: Path) -> Path:
    """A runs.csv of two runs, with a folder to plant envelope figures in."""
    folder = tmp_path / "sweep"
    folder.mkdir()
    runs = folder / "runs.csv"
    runs.write_text("run_id,status,tracks,m2\na,ok,true,1.5\nb,ok,false,2.5\n")
    return runs


@pytest.mark.parametrize("kind", ["symlink", "fifo"])
def test_an_envelope_figure_that_is_not_a_regular_file_is_not_copied(tmp_path, kind):
    """A "figure" linked to a secret is not copied beside the report; a FIFO does not block."""
    runs = fake_sweep(tmp_path)
    figure, secret = planted(runs.parent, kind, "envelope_line.png")
    report = tmp_path / "review" / "review.md"
    proc = run_cli("check-gains", PAPER, "--sweep", runs, "--report", report, timeout=QUICK * 3)
    why = {"symlink": "a symbolic link", "fifo": "not a regular file (a FIFO)"}[kind]
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr == f"fmu-ctrl: error: {figure}: {why}; not read\n"
    assert not (report.parent / "review_envelope_line.png").exists()
    assert secret.read_text() == "the user's own file"


def test_the_writer_leaves_the_old_file_when_the_disk_is_full(tmp_path):
    target = tmp_path / "out.ssp"
    target.write_bytes(b"old")

    def full(handle) -> None:
        handle.write(b"half")
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    with pytest.raises(OSError, match="No space left"):
        replace_file(target, full)
    assert target.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["out.ssp"]  # no temporary file left


def test_the_writer_refuses_a_device(tmp_path):
    with pytest.raises(NotARegularFile, match=r"/dev/null: not a regular file \(a device\)"):
        replace_file(Path("/dev/null"), b"x")


@pytest.mark.parametrize(
    ("path", "reason"),
    [
        ("/dev/zero", "not a regular file (a device); not read"),
        ("/proc/self/mem", "cannot read: Input/output error"),
    ],
)
def test_the_reader_refuses_what_is_not_a_regular_file_at_once(path, reason):
    with pytest.raises(InputError) as caught:
        read_regular_file(Path(path), 1 << 20)
    assert str(caught.value) == f"{path}: {reason}"


def test_the_reader_refuses_a_fifo_without_blocking_and_a_file_above_its_limit(tmp_path):
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    with pytest.raises(NotARegularFile, match="a FIFO"):
        read_regular_file(fifo, 10)
    big = tmp_path / "big"
    big.write_bytes(b"x" * 11)
    with pytest.raises(InputError, match="larger than 10 bytes"):
        read_regular_file(big, 10)
    assert read_regular_file(big, 11) == b"x" * 11


@pytest.mark.parametrize(
    ("content", "reason"),
    [
        (
            "run_id,status,tracks\na,ok\n",
            "not a sweep's runs.csv: line 2 has 2 fields, the header 3",
        ),
        ('run_id,status,tracks\na,"x"y,true\n', "not a sweep's runs.csv: ',' expected after '\"'"),
        (None, "not a regular file (a FIFO); not read"),
    ],
)
def test_check_gains_sweep_reads_only_a_regular_well_formed_runs_csv(tmp_path, content, reason):
    runs = tmp_path / "runs.csv"
    if content is None:
        os.mkfifo(runs)
    else:
        runs.write_text(content)
    proc = run_cli("check-gains", PAPER, "--sweep", runs, timeout=QUICK * 3)
    assert proc.returncode == 2
    assert proc.stderr == f"fmu-ctrl: error: {runs}: {reason}\n"


@pytest.mark.parametrize("command", ["validate", "simulate"])
def test_a_fifo_as_scenario_is_refused_at_once(tmp_path, command):
    fifo = tmp_path / "scenario.json"
    os.mkfifo(fifo)
    proc = run_cli(command, fifo, timeout=QUICK)
    assert proc.returncode == 2
    assert proc.stderr == f"fmu-ctrl: error: {fifo}: not a regular file (a FIFO); not read\n"
