"""``fmu-ctrl sweep``: sweep files, local execution, resume, the envelope in the review.

Faults in sweeps: test_sweep_faults.py; on a Dask cluster: test_sweep_dask.py.
"""

import hashlib
import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from helpers.sweep_cases import PAPER, rows, small_sweep, sweep, write

from fmu_ctrl.cli.main import main
from fmu_ctrl.sweep.file import load_sweep
from fmu_ctrl.sweep.fmu_cache import local_fmu


@pytest.fixture(scope="module")
def small_sweep_done(tmp_path_factory) -> tuple[Path, Path]:
    """The four-run sweep run once on one local worker: its file and output (read-only)."""
    folder = tmp_path_factory.mktemp("small_sweep")
    path = small_sweep(folder)
    assert sweep(path, folder / "out", "--workers", "1") == 0
    return path, folder / "out"


def test_rerun_and_resume_give_the_same_bytes(tmp_path, small_sweep_done):
    path, done = small_sweep_done
    shutil.copytree(done, tmp_path / "a")
    first = (done / "runs.csv").read_bytes()
    journal = tmp_path / "a" / "runs.jsonl"
    lines = journal.read_text().splitlines()
    journal.write_text("\n".join(lines[:2]) + "\n")  # as if stopped after two runs
    assert sweep(path, tmp_path / "a", "--workers", "1", "--resume") == 0
    summary = json.loads((tmp_path / "a" / "sweep.json").read_text())
    assert summary["timing"]["resumed_runs"] == 2
    assert summary["timing"]["runs_this_invocation"] == 2
    assert (tmp_path / "a" / "runs.csv").read_bytes() == first
    assert sweep(path, tmp_path / "b", "--workers", "2") == 0
    assert (tmp_path / "b" / "runs.csv").read_bytes() == first


def test_check_gains_adds_the_envelope_to_the_report(tmp_path, capsys, small_sweep_done):
    _, out = small_sweep_done
    tracking = sum(r["tracks"] == "true" for r in rows(out))
    report = tmp_path / "review" / "review.md"
    main(["check-gains", str(PAPER), "--sweep", str(out / "runs.csv"), "--report", str(report)])
    assert f"envelope        {tracking}/4 runs of the sweep track" in capsys.readouterr().out
    text = report.read_text()
    assert "## Envelope (sweep)" in text and f"**{tracking} track" in text
    assert "| `plant.parameters.m2` |" in text
    assert (report.parent / "review_envelope_line.png").is_file()
    assert "![review_envelope_line.png](review_envelope_line.png)" in text


def test_the_fmu_is_sent_when_the_worker_does_not_see_its_path(
    tmp_path, plant_fmu_path, monkeypatch
):
    monkeypatch.setenv("FMU_CTRL_CACHE_DIR", str(tmp_path / "cache"))
    content = plant_fmu_path.read_bytes()
    sha = hashlib.sha256(content).hexdigest()
    local = local_fmu(str(tmp_path / "elsewhere.fmu"), sha, content)
    assert local.read_bytes() == content and local.name == f"{sha}.fmu"
    with pytest.raises(FileNotFoundError):
        local_fmu(str(tmp_path / "elsewhere.fmu"), "0" * 64, None)


# ------------------------------------------------------------------ the sweep file


def test_grid_and_samples_expand_deterministically(tmp_path):
    document = {
        "base": str(PAPER),
        "axes": [
            {"path": "simulation.stop_time", "linspace": {"start": 1.0, "stop": 2.0, "num": 3}},
            {"path": "plant.parameters.m1", "relative": 0.3},
            {"path": "plant.kappa", "random_kappa": {"definite": "either", "skew": 0.5}},
        ],
        "samples": 10,
        "sampling": "latin_hypercube",
        "seed": 3,
    }
    sweep_a = load_sweep(write(tmp_path / "a.json", document))
    sweep_b = load_sweep(write(tmp_path / "b.json", document))
    assert len(sweep_a.runs) == 30
    assert [r.run_id for r in sweep_a.runs] == [r.run_id for r in sweep_b.runs]
    masses = [r.document["plant"]["parameters"]["m1"] for r in sweep_a.runs[:10]]
    assert all(3.5 <= m <= 6.5 for m in masses)
    # A Latin hypercube puts one sample in each tenth of the range.
    assert sorted(int((m - 3.5) / 0.3) for m in masses) == list(range(10))
    signs = set()
    for run in sweep_a.runs:
        kappa = np.array(run.document["plant"]["kappa"])
        eigenvalues = np.linalg.eigvalsh((kappa + kappa.T) / 2)
        assert np.all(eigenvalues > 0) or np.all(eigenvalues < 0)
        signs.add(bool(eigenvalues[0] > 0))
    assert signs == {True, False}


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"axes": [{"path": "simulation.stop_time"}]}, "small.json: axes[0]: give exactly one of"),
        ({"colour": 1}, "small.json: colour: unknown key"),
        ({"samples": 5}, "small.json: samples: only with a sampled axis"),
        (
            {"axes": [{"path": "controller.gamma", "values": [-1.0]}]},
            "small.json (run controller.gamma=-1.0): controller.gamma: -1.0 is less than",
        ),
        (
            {"axes": [{"path": "reference.joints[5].amplitude", "values": [1.0]}]},
            "small.json: axes[0].path: reference.joints[5].amplitude: no element [5]",
        ),
        (
            {"axes": [{"path": "plant.kappa", "values": [[[1.0, 2.0], [3.0, -1.0]]]}],
             "set": {"controller": {"type": "known_sign_pid", "gamma": 0.5, "gain": 5.0}}},
            "plant.kappa: has a symmetric part of mixed signs",
        ),
    ],
)  # fmt: skip
def test_a_bad_sweep_file_is_one_line_and_exit_2(tmp_path, capsys, change, message):
    path = small_sweep(tmp_path)
    document = json.loads(path.read_text()) | change
    write(path, document)
    assert sweep(path, tmp_path / "out") == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and message in err, err


def test_a_duplicate_key_in_a_sweep_file_is_refused(tmp_path, capsys):
    path = tmp_path / "dup.json"
    path.write_text('{"base": "x.json", "base": "y.json", "axes": []}')
    assert sweep(path, tmp_path / "out") == 2
    assert capsys.readouterr().err.strip().endswith("dup.json: base: duplicate key")


def test_a_worker_resolves_each_plant_once_and_an_edited_fmu_anew(tmp_path, plant_fmu_path):
    from dataclasses import replace

    from fmu_ctrl.scenario.scenario import load_scenario
    from fmu_ctrl.sweep.worker import resolved_fmu

    plant = load_scenario(PAPER).plant
    assert resolved_fmu(plant, None) is resolved_fmu(plant, None)
    first = shutil.copy(plant_fmu_path, tmp_path / "arm.fmu")
    as_file = replace(plant, fmu=str(first))
    found = resolved_fmu(as_file, "a" * 64)
    assert found.path == Path(first) and resolved_fmu(as_file, "a" * 64) is found
    assert resolved_fmu(as_file, "b" * 64) is not found  # another content hash: resolved again
