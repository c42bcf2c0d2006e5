"""Sweeps get what a scenario file gets (issue 24, cause 5).

Every expanded run is checked as ``validate`` checks a file (the resource
bounds included), axes that overflow a double are refused, the number of runs
is bounded, the figures take any label, ``run_outputs`` writes every run's
files and a base scenario without ``name`` can be swept.
"""

import hashlib
import json
import math
from pathlib import Path

import pytest
from helpers.sweep_cases import PAPER, sweep, write

from fmu_ctrl.cli.main import main
from fmu_ctrl.exceptions import ScenarioError
from fmu_ctrl.outputs.directory import MANIFEST_NAME
from fmu_ctrl.sweep.file import MAX_RUNS, load_sweep
from fmu_ctrl.sweep.run import sweep_directory, write_sweep_outputs

SHORT = {"simulation.stop_time": 0.3, "simulation.output_interval": 0.05}


def refused(tmp_path: Path, capsys, document: dict) -> str:
    """Run ``fmu-ctrl validate``-like expansion through the CLI; return the one error line."""
    path = write(tmp_path / "s.json", document)
    assert main(["sweep", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert not (tmp_path / "out").exists()  # refused before anything ran or was written
    return err


def test_a_run_beyond_the_resource_bounds_is_refused_at_expansion(tmp_path, capsys):
    axis = {"path": "simulation.stop_time", "values": [0.3, 1e12]}
    err = refused(tmp_path, capsys, {"base": str(PAPER), "axes": [axis]})
    assert err.startswith(
        f"fmu-ctrl: error: {tmp_path / 's.json'} (run simulation.stop_time=1000000000000.0)"
    )
    assert ": simulation.stop_time: the run needs about" in err and "max_memory_mib" in err


@pytest.mark.parametrize(
    ("axis", "field"),
    [
        ({"linspace": {"start": -1e308, "stop": 1e308, "num": 3}}, "axes[0].linspace"),
        ({"uniform": [-1e308, 1e308]}, "axes[0].uniform"),
        ({"log_uniform": [1e-300, 1e300]}, "axes[0].log_uniform"),
    ],
)
def test_an_axis_that_overflows_a_double_is_refused(tmp_path, capsys, axis, field):
    document = {"base": str(PAPER), "set": SHORT, "axes": [{"path": "controller.gamma", **axis}]}
    if "linspace" not in axis:
        document["samples"] = 4
    err = refused(tmp_path, capsys, document)
    assert f": {field}: gives " in err and "not a finite number" in err


def test_the_number_of_runs_is_bounded_before_expanding(tmp_path, capsys):
    axes = [
        {"path": "controller.gamma", "linspace": {"start": 0.1, "stop": 1.0, "num": 10000}},
        {"path": "plant.parameters.m2", "linspace": {"start": 1.0, "stop": 2.0, "num": 10000}},
    ]
    err = refused(tmp_path, capsys, {"base": str(PAPER), "axes": axes})
    assert f": axes: the sweep has 1e+08 runs (10000 x 10000), more than {MAX_RUNS}" in err


def test_a_base_scenario_without_a_name_can_be_swept(tmp_path):
    base = json.loads(PAPER.read_text())
    del base["name"]
    base["plant"]["fmu"] = "builtin"
    axis = {"path": "controller.gamma", "values": [0.5, 1.0]}
    swept = load_sweep(write(tmp_path / "s.json", {"base": base, "set": SHORT, "axes": [axis]}))
    assert len(swept.runs) == 2


@pytest.mark.parametrize(
    "labels",
    [[1e308, -1e308], [math.inf, 1.0], [math.nan, 1.0], [5e-324, 1.0]],
    ids=["huge", "inf", "nan", "tiny"],
)
def test_figures_take_non_finite_and_huge_labels(tmp_path, labels):
    from fmu_ctrl.sweep.plots import sweep_figures

    axes = [{"path": "controller.gamma", "values": [0.5, 1.0]}]
    one = load_sweep(write(tmp_path / "s.json", {"base": str(PAPER), "set": SHORT, "axes": axes}))
    axes.append({"path": "plant.parameters.m2", "values": [1.0, 2.0]})
    two = load_sweep(write(tmp_path / "t.json", {"base": str(PAPER), "set": SHORT, "axes": axes}))
    for swept, metric in ((one, 1e308), (two, math.inf)):  # a journal may hold any of them
        records = {
            f"{k:016x}": {"labels": {"controller.gamma": v, "plant.parameters.m2": v},
                          "status": status, "tracks": False, "max_abs_e_last_quarter": m}
            for k, (v, status, m) in enumerate(zip(labels, ["ok", "diverged"], [metric, 0.1],
                                                   strict=True))
        }  # fmt: skip
        figures = sweep_figures(records, swept)
        assert figures and all(p.startswith(b"\x89PNG") for p in figures.values())


def test_run_outputs_are_written_for_every_run(tmp_path):
    axis = {"path": "controller.gamma", "values": [0.5, 1.0]}
    document = {"base": str(PAPER), "set": SHORT, "axes": [axis],
                "run_outputs": {"csv": True, "summary": True}}  # fmt: skip
    path = write(tmp_path / "s.json", document)
    assert sweep(path, tmp_path / "out", "--workers", "1") == 0
    folders = sorted((tmp_path / "out" / "runs").iterdir())
    assert len(folders) == 2
    for folder in folders:
        assert (folder / "results.csv").is_file() and (folder / "summary.json").is_file()


def test_scenario_error_names_the_run(tmp_path):
    axis = {"path": "controller.gamma", "values": [-1.0]}
    with pytest.raises(ScenarioError, match=r"\(run controller.gamma=-1.0\): controller.gamma"):
        load_sweep(write(tmp_path / "s.json", {"base": str(PAPER), "axes": [axis]}))


# ------------------------------------------------------- the output folder (cause 3)


def two_runs(tmp_path: Path) -> Path:
    axis = {"path": "controller.gamma", "values": [0.5, 1.0]}
    return write(tmp_path / "s.json", {"base": str(PAPER), "set": SHORT, "axes": [axis]})


def refused_folder(path: Path, out: Path, capsys, *flags: str) -> str:
    assert main(["sweep", str(path), "--out", str(out), "--quiet", *flags]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    return err


@pytest.mark.parametrize("name", ["runs.csv", "sweep.json", "envelope_line.png"])
def test_the_users_own_files_of_a_sweeps_names_are_never_replaced(tmp_path, capsys, name):
    path = two_runs(tmp_path)
    (tmp_path / name).write_text("mine")
    err = refused_folder(path, tmp_path, capsys)
    assert f"{name} is there and fmu-ctrl did not write it" in err
    # A planted manifest naming it (with some content's hash) shows nothing.
    planted = {name: hashlib.sha256(b"other").hexdigest(), "runs.jsonl": "0" * 64}
    (tmp_path / MANIFEST_NAME).write_text(json.dumps({"files": planted}))
    assert f"{name} is there" in refused_folder(path, tmp_path, capsys)
    assert (tmp_path / name).read_text() == "mine"
    assert not (tmp_path / "runs.jsonl").exists()


@pytest.mark.parametrize("resume", [[], ["--resume"]])
def test_a_symlinked_journal_is_refused(tmp_path, capsys, resume):
    secret = tmp_path / "secret.txt"
    secret.write_text("keep me")
    out = tmp_path / "out"
    out.mkdir()
    (out / "runs.jsonl").symlink_to(secret)
    err = refused_folder(two_runs(tmp_path), out, capsys, *resume)
    assert "runs.jsonl exists and is not a regular file" in err
    assert secret.read_text() == "keep me"


def test_a_second_sweep_into_a_locked_folder_is_refused(tmp_path, capsys):
    out = tmp_path / "out"
    with sweep_directory(out, resume=False):  # a first sweep holds the folder
        err = refused_folder(two_runs(tmp_path), out, capsys)
    assert "another fmu-ctrl run is writing there (it holds .fmu-ctrl.lock)" in err


def fake_records(labels: list[float]) -> dict[str, dict]:
    return {
        f"{k:016x}": {"run_id": f"{k:016x}", "labels": {"controller.gamma": v}, "status": "ok",
                      "end_time": 0.3, "tracks": True, "max_abs_e_last_quarter": 0.01,
                      "message": ""}
        for k, v in enumerate(labels)
    }  # fmt: skip


def test_the_sweeps_own_files_are_replaced_and_stale_ones_removed(tmp_path):
    from fmu_ctrl.sweep.run import SweepProgress

    swept = load_sweep(two_runs(tmp_path))
    out = tmp_path / "out"
    progress = SweepProgress(total=2, resumed=0)
    with sweep_directory(out, resume=False) as directory:
        (out / "runs.jsonl").write_text("")
        write_sweep_outputs(fake_records([0.5, 1.0]), swept, progress, directory, {})
    assert (out / "envelope_line.png").is_file()
    with sweep_directory(out, resume=False) as directory:  # its own files: not foreign
        (out / "runs.jsonl").write_text("")
        written = write_sweep_outputs(fake_records([]), swept, progress, directory, {})
    assert [p.name for p in written] == ["runs.csv", "sweep.json"]
    assert not (out / "envelope_line.png").exists()  # the earlier sweep's figure: stale
    manifest = json.loads((out / MANIFEST_NAME).read_text())["files"]
    assert sorted(manifest) == ["runs.csv", "runs.jsonl", "sweep.json"]


def test_a_torn_last_journal_line_is_dropped_on_resume(tmp_path, capsys):
    path, out = two_runs(tmp_path), tmp_path / "out"
    assert sweep(path, out, "--workers", "1") == 0
    first = (out / "runs.csv").read_bytes()
    journal = out / "runs.jsonl"
    lines = journal.read_bytes().splitlines(keepends=True)
    journal.write_bytes(lines[0] + lines[1][:25])  # killed while writing the second record
    capsys.readouterr()
    # Without --resume the unfinished journal is not truncated: it says how to keep it.
    assert "--resume keeps its runs" in refused_folder(path, out, capsys)
    assert sweep(path, out, "--workers", "1", "--resume") == 0
    err = capsys.readouterr().err
    assert (
        err.count("\n") == 1 and "its last line was cut short" in err and "dropped 25 bytes" in err
    )
    records = [json.loads(line) for line in journal.read_text().splitlines()]
    assert len(records) == 2 and records[0] != records[1]
    assert (out / "runs.csv").read_bytes() == first
