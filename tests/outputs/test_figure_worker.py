"""The figure worker: files written by it, a dead or hung worker replaced, failures named."""

import json
import os
import signal
import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from helpers import PAPER

from fmu_ctrl import simulate
from fmu_ctrl.exceptions import FmuCtrlWarning
from fmu_ctrl.outputs.directory import MANIFEST_NAME, OutputDirectory, OutputWriteError
from fmu_ctrl.outputs.figure_process import own_open_files
from fmu_ctrl.outputs.figure_worker import FigureFailed, figure_worker_for, render_request
from fmu_ctrl.outputs.plots import FIGURE_STEMS
from fmu_ctrl.outputs.write import write_outputs
from fmu_ctrl.scenario.scenario import load_scenario


@pytest.fixture(scope="module")
def short_run(plant_fmu_path):
    """A 0.05 s paper run with figures (PNG and SVG, low resolution) and its result."""
    scenario = load_scenario(PAPER)
    simulation = replace(scenario.simulation, stop_time=0.05, output_interval=0.01)
    output = replace(scenario.output, figures=True, figure_formats=("png", "svg"), dpi=30)
    scenario = replace(scenario, simulation=simulation, output=output)
    return scenario, simulate(scenario)


def expected_files() -> set[str]:
    figures = {f"{stem}.{fmt}" for stem in FIGURE_STEMS for fmt in ("png", "svg")}
    return figures | {"results.csv", "summary.json"}


def written_by(tmp_path: Path, short_run, spoil=None) -> tuple[set[str], list[str]]:
    """Write the run's files through a worker (spoilt by `spoil` first); return names, warnings."""
    scenario, result = short_run
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with figure_worker_for(scenario) as worker, OutputDirectory(tmp_path / "out") as folder:
            assert worker is not None
            if spoil is not None:
                spoil(worker)
            write_outputs(result, scenario, folder, figure_worker=worker)
        assert worker.process.poll() is not None  # reaped, not left behind
    messages = [str(w.message) for w in caught if issubclass(w.category, FmuCtrlWarning)]
    return {p.name for p in (tmp_path / "out").iterdir()}, messages


def test_the_worker_writes_every_figure_and_the_manifest_lists_them(tmp_path, short_run):
    names, messages = written_by(tmp_path, short_run)
    assert expected_files() <= names and messages == []
    assert not [n for n in names if n.endswith(".part")]
    manifest = json.loads((tmp_path / "out" / MANIFEST_NAME).read_text())["files"]
    assert set(manifest) == expected_files()


def test_the_workers_files_are_those_drawn_in_this_process(tmp_path, short_run):
    scenario, result = short_run
    with_worker = tmp_path / "worker"
    with_worker.mkdir()
    written_by(with_worker, short_run)
    with OutputDirectory(tmp_path / "here") as folder:
        write_outputs(result, scenario, folder)
    for stem in FIGURE_STEMS:
        for fmt in ("png", "svg"):
            name = f"{stem}.{fmt}"
            here = (tmp_path / "here" / name).read_bytes()
            assert (with_worker / "out" / name).read_bytes() == here, name


def kill(worker) -> None:
    worker.process.send_signal(signal.SIGKILL)
    worker.process.wait()


def hang(worker) -> None:
    worker.stall_timeout = 0.5  # how long silence is taken for a hang: short for the test
    worker.process.send_signal(signal.SIGSTOP)


@pytest.mark.parametrize(("spoil", "reason"), [(kill, "killed by signal 9"),
                                               (hang, "no word from it for 0.5 s")])  # fmt: skip
def test_a_dead_or_hung_worker_is_replaced_with_a_warning(tmp_path, short_run, spoil, reason):
    names, messages = written_by(tmp_path, short_run, spoil)
    assert expected_files() <= names
    assert not [n for n in names if n.endswith(".part")]
    assert len(messages) == 1 and reason in messages[0], messages
    assert "drawing the figures in this process" in messages[0]


def test_a_figure_the_worker_cannot_draw_is_named(tmp_path, short_run):
    scenario, result = short_run
    columns = [n for n in result.data.dtype.names if n != "zeta"]  # the Nussbaum figure needs it
    data = np.array(result.data[columns])
    with figure_worker_for(scenario) as worker:
        worker.render(render_request(data, {"scenario": "x"}, [], tmp_path))
        assert "nussbaum.png" in worker.file_names()
        with pytest.raises(FigureFailed, match="could not be drawn .*zeta") as failed:
            worker.wait_for("nussbaum.png")  # the first file of that figure: the last attempted
        assert failed.value.name == "nussbaum.png"


def test_a_file_the_worker_cannot_write_ends_the_run_with_its_name(tmp_path, short_run):
    scenario, result = short_run

    def unwritable(worker) -> None:
        # The worker writes where the request says: a folder that is not there.
        worker.render = lambda request: type(worker).render(
            worker, request | {"directory": str(tmp_path / "gone")}
        )

    with pytest.raises(OutputWriteError, match=r"could not write .*/out/positions\.png: No such"):
        written_by(tmp_path, short_run, unwritable)
    assert (tmp_path / "out" / "results.csv").exists()
    assert not (tmp_path / "out" / "summary.json").exists()


def test_the_forked_helper_reads_its_files_at_offsets_of_its_own(tmp_path):
    """matplotlib reads glyphs by seek-then-read on font files the two processes share."""
    path = tmp_path / "font"
    path.write_bytes(bytes(range(256)) * 4)
    fd = os.open(path, os.O_RDONLY)
    try:
        os.lseek(fd, 10, os.SEEK_SET)
        pid = os.fork()
        if pid == 0:  # the helper's side: its offset starts where the parent's was
            code = 1
            try:
                own_open_files()
                code = 0 if os.lseek(fd, 0, os.SEEK_CUR) == 10 else 2
                os.lseek(fd, 500, os.SEEK_SET)
            finally:
                os._exit(code)
        _, status = os.waitpid(pid, 0)
        assert os.waitstatus_to_exitcode(status) == 0
        assert os.lseek(fd, 0, os.SEEK_CUR) == 10  # the helper's seek did not move it here
    finally:
        os.close(fd)


def workers_started_by_simulate(tmp_path, monkeypatch, document: dict) -> tuple[int, list]:
    """Run ``simulate`` on `document` (0.05 s); return its exit status and the workers started."""
    import fmu_ctrl.outputs.figure_worker as figure_worker
    from fmu_ctrl.cli.main import main

    started = []
    real_start = figure_worker.start_figure_worker
    monkeypatch.setattr(figure_worker, "start_figure_worker",
                        lambda: started.append(real_start()) or started[-1])  # fmt: skip
    path = tmp_path / "scenario.json"
    path.write_text(json.dumps(document))
    command = ["simulate", str(path), "--out", str(tmp_path / "out"), "--stop-time", "0.05"]
    return main([*command, "--quiet"]), started


def test_a_scenario_refused_after_the_worker_started_leaves_no_worker(tmp_path, monkeypatch):
    """simulate starts the worker before checking the scenario; a bad one stops and reaps it."""
    document = json.loads(PAPER.read_text())
    document["controller"]["gamma"] = -1.0
    status, started = workers_started_by_simulate(tmp_path, monkeypatch, document)
    assert status == 2
    assert len(started) == 1 and started[0] is not None
    assert started[0].process.returncode == -signal.SIGKILL  # asked nothing: killed, reaped
    assert not (tmp_path / "out").exists()


def test_a_scenario_without_figures_starts_no_worker(tmp_path, monkeypatch):
    document = json.loads(PAPER.read_text())
    document["output"] = {"figures": False}
    status, started = workers_started_by_simulate(tmp_path, monkeypatch, document)
    assert status == 0 and started == []
    assert not [p for p in (tmp_path / "out").iterdir() if p.suffix == ".png"]
