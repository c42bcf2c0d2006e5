"""The output directory: checked before the run, locked during it, stale files removed."""

import errno
import hashlib
import json
import os
from pathlib import Path

import pytest
from helpers import PAPER, ROOT

from fmu_ctrl.cli.main import main
from fmu_ctrl.outputs import write as output
from fmu_ctrl.outputs.directory import LOCK_NAME, MANIFEST_NAME, OutputDirectory


def short_scenario(tmp_path: Path, **output_keys) -> Path:
    doc = json.loads((ROOT / "scenarios" / "paper.json").read_text())
    doc["simulation"]["stop_time"] = 0.02
    doc["output"] = {"directory": str(tmp_path / "default_out"), "figures": False} | output_keys
    path = tmp_path / "short.json"
    path.write_text(json.dumps(doc))
    return path


@pytest.fixture
def no_run(monkeypatch):
    """Fail the test if the scenario is run at all: the directory must be refused first."""

    def refuse(*_args, **_kwargs):
        raise AssertionError("the run started before the output directory was checked")

    monkeypatch.setattr("fmu_ctrl.sim.master.simulate", refuse)


def bad_directories(tmp_path: Path) -> dict[str, tuple[Path, str]]:
    a_file = tmp_path / "a_file"
    a_file.write_text("mine")
    loop = tmp_path / "loop"
    loop.symlink_to(tmp_path / "loop2")
    (tmp_path / "loop2").symlink_to(loop)
    taken = tmp_path / "taken"
    (taken / "results.csv").mkdir(parents=True)
    if os.geteuid() == 0:  # root writes through any mode bits: use a directory no one can write
        read_only, reason = Path("/proc/self"), "cannot create .fmu-ctrl.lock"
    else:
        read_only, reason = tmp_path / "ro", "cannot create .fmu-ctrl.lock: Permission denied"
        read_only.mkdir(mode=0o555)
    return {
        "existing file": (a_file, "exists and is not a directory"),
        "under a file": (a_file / "out", "a parent is not a directory"),
        "symlink loop": (loop, "Too many levels of symbolic links"),
        "results.csv is a directory": (taken, "results.csv exists and is not a regular file"),
        "read-only": (read_only, reason),
    }


@pytest.mark.parametrize(
    "case",
    ["existing file", "under a file", "symlink loop", "results.csv is a directory", "read-only"],
)
def test_an_unusable_output_directory_is_refused_before_the_run(
    tmp_path, plant_fmu_path, capsys, no_run, case
):
    directory, reason = bad_directories(tmp_path)[case]
    status = main(["simulate", str(short_scenario(tmp_path)), "--out", str(directory), "--quiet"])
    err = capsys.readouterr().err.splitlines()
    assert status == 2
    assert len(err) == 1, err
    assert err[0].startswith(f"fmu-ctrl: error: {directory}: cannot write results there: ")
    assert reason in err[0]


def test_a_second_run_into_a_locked_directory_is_refused(tmp_path, plant_fmu_path, capsys, no_run):
    out = tmp_path / "out"
    with OutputDirectory(out):  # another run holds it
        status = main(["simulate", str(short_scenario(tmp_path)), "--out", str(out), "--quiet"])
        assert sorted(p.name for p in out.iterdir()) == [LOCK_NAME]  # the other run's
    assert status == 2
    assert capsys.readouterr().err == (
        f"fmu-ctrl: error: {out}: cannot write results there: another fmu-ctrl run is writing "
        f"there (it holds {LOCK_NAME})\n"
    )
    assert not out.exists()  # the holder made it and wrote nothing: it leaves nothing


def test_a_write_failure_after_the_run_names_the_file_and_keeps_the_rest(
    tmp_path, plant_fmu_path, capsys, monkeypatch
):
    real = output.atomic_write_bytes

    def disk_full_at_summary(path: Path, payload: bytes) -> None:
        if path.name == "summary.json":
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))
        real(path, payload)

    monkeypatch.setattr(output, "atomic_write_bytes", disk_full_at_summary)
    out = tmp_path / "out"
    status = main(["simulate", str(short_scenario(tmp_path)), "--out", str(out), "--quiet"])
    assert status == 1
    assert capsys.readouterr().err == (
        f"fmu-ctrl: error: could not write {out}/summary.json: No space left on device "
        "(kept: results.csv)\n"
    )
    assert (out / "results.csv").read_text().count("\n") == 1 + 3  # header, t = 0, 0.01, 0.02


def test_stale_files_of_an_earlier_run_go_and_the_users_own_files_stay(
    tmp_path, plant_fmu_path, monkeypatch
):
    monkeypatch.chdir(tmp_path)
    Path("notes.txt").write_text("mine")
    Path("control.png").write_text("my own picture, not in any manifest")
    assert main(["simulate", str(short_scenario(tmp_path)), "--out", ".", "--quiet"]) == 0
    listed = json.loads(Path(MANIFEST_NAME).read_text())["files"]
    assert sorted(listed) == ["results.csv", "summary.json"]
    assert listed["results.csv"] == sha256(Path("results.csv"))
    # An earlier run's figure, recorded in the manifest as fmu-ctrl's own, with its content.
    Path("positions.png").write_text("figure of the earlier run")
    listed |= {"positions.png": sha256(Path("positions.png")), "../x": "0" * 64}
    Path(MANIFEST_NAME).write_text(json.dumps({"files": listed}))
    Path("../x").write_text("outside: a manifest can never reach it")
    scenario = short_scenario(tmp_path, csv=False)
    assert main(["simulate", str(scenario), "--out", ".", "--quiet"]) == 0
    names = {p.name for p in Path().iterdir()}
    assert "positions.png" not in names and "results.csv" not in names  # stale: removed
    assert {"notes.txt", "control.png", "summary.json"} <= names
    assert Path("../x").exists()
    assert list(json.loads(Path(MANIFEST_NAME).read_text())["files"]) == ["summary.json"]


def sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def test_a_planted_manifest_removes_nothing_of_the_users(tmp_path, plant_fmu_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    Path("thesis.tex").write_text("years of work")
    Path("notes.txt").write_text("mine")
    planted = {"thesis.tex": "0" * 64, "notes.txt": sha256(Path("thesis.tex"))}
    Path(MANIFEST_NAME).write_text(json.dumps({"files": planted}))  # names, not content
    assert main(["simulate", str(short_scenario(tmp_path)), "--out", ".", "--quiet"]) == 0
    Path(MANIFEST_NAME).write_text(json.dumps({"files": ["thesis.tex", "notes.txt"]}))  # old layout
    # The manifest no longer shows results.csv as fmu-ctrl's: refused, nothing removed.
    assert main(["simulate", str(short_scenario(tmp_path)), "--out", ".", "--quiet"]) == 2
    assert Path("results.csv").is_file()
    assert Path("thesis.tex").read_text() == "years of work"
    assert Path("notes.txt").read_text() == "mine"


@pytest.mark.parametrize("name", ["results.csv", "summary.json"])
def test_a_users_own_results_file_is_never_replaced(tmp_path, capsys, name):
    """A folder that is not an fmu-ctrl folder: the user's results.csv stays, the run is refused."""
    from fmu_ctrl.cli.main import main

    out = tmp_path / "mine"
    out.mkdir()
    (out / name).write_text("the user's own data\n")
    status = main(["simulate", str(PAPER), "--quiet", "-o", str(out), "--set",
                   "simulation.stop_time=0.05", "--set", "output.figures=false"])  # fmt: skip
    assert status == 2
    err = capsys.readouterr().err
    assert err == (
        f"fmu-ctrl: error: {out}: cannot write results there: {name} is there and fmu-ctrl did "
        "not write it (not in .fmu-ctrl-manifest.json with this content); move it or choose "
        "another folder\n"
    )
    assert (out / name).read_text() == "the user's own data\n"


@pytest.mark.parametrize("name", ["positions.png", "results.mat"])
def test_a_users_own_figure_or_mat_file_is_never_replaced(tmp_path, capsys, name):
    """A file named like one of the run's figures (or results.mat): refused, the file untouched."""
    from fmu_ctrl.cli.main import main

    out = tmp_path / "mine"
    out.mkdir()
    (out / name).write_bytes(b"the user's own picture")
    status = main(["simulate", str(PAPER), "--quiet", "-o", str(out), "--set",
                   "simulation.stop_time=0.05"])  # fmt: skip
    assert status == 2
    assert f"{name} is there and fmu-ctrl did not write it" in capsys.readouterr().err
    assert (out / name).read_bytes() == b"the user's own picture"
    assert not (out / "results.csv").exists()
