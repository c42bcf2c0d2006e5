"""``fmu-ctrl sweep``: sweep files, local and Dask execution, failed rows, resume."""

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from distributed import LocalCluster

from fmu_ctrl.cli import main
from fmu_ctrl.sweep_file import load_sweep
from fmu_ctrl.sweep_worker import local_fmu

ROOT = Path(__file__).resolve().parent.parent
PAPER = ROOT / "scenarios" / "paper.json"


def write(path: Path, document: dict) -> Path:
    path.write_text(json.dumps(document))
    return path


def small_sweep(tmp_path: Path, base: Path = PAPER, **extra) -> Path:
    """Four short runs: two masses x two controllers."""
    document = {
        "name": "small",
        "base": str(base),
        "set": {"simulation.stop_time": 0.3, "simulation.output_interval": 0.05},
        "axes": [
            {"path": "plant.parameters.m2", "values": [1.5, 2.5]},
            {
                "path": "controller",
                "name": "controller",
                "values": [
                    json.loads(PAPER.read_text())["controller"],
                    {"type": "known_sign_pid", "gamma": 0.5, "gain": 20.0},
                ],
                "labels": ["nussbaum_pid", "known_sign_pid"],
            },
        ],
        **extra,
    }
    return write(tmp_path / "small.json", document)


def sweep(path: Path, out: Path, *flags: str) -> int:
    return main(["sweep", str(path), "--out", str(out), "--quiet", *flags])


def rows(out: Path) -> list[dict[str, str]]:
    import csv

    with (out / "runs.csv").open(newline="") as handle:
        return list(csv.DictReader(handle))


@pytest.fixture(scope="module")
def dask_cluster():
    """Two real ``dask worker`` processes under nannies (daemonic: isolation must cope)."""
    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        yield cluster.scheduler_address


@pytest.fixture
def paper_fmu_file(tmp_path, plant_fmu_path) -> Path:
    """The paper scenario on the built-in arm given as an FMU file (so runs are isolated)."""
    fmu = shutil.copy(plant_fmu_path, tmp_path / "arm.fmu")
    document = json.loads(PAPER.read_text())
    document["plant"]["fmu"] = str(fmu)
    return write(tmp_path / "paper_file.json", document)


def test_local_and_dask_cluster_give_identical_runs_csv(tmp_path, paper_fmu_file, dask_cluster):
    path = small_sweep(tmp_path, base=paper_fmu_file)
    # A generous watchdog: a child's start-up on a loaded machine is no stall.
    assert sweep(path, tmp_path / "local", "--workers", "2", "--timeout", "600") == 0
    assert sweep(path, tmp_path / "dask", "--dask", dask_cluster, "--timeout", "600") == 0
    local = (tmp_path / "local" / "runs.csv").read_bytes()
    assert local == (tmp_path / "dask" / "runs.csv").read_bytes()
    table = rows(tmp_path / "local")
    assert len(table) == 4 and {r["status"] for r in table} == {"ok"}
    assert table == sorted(table, key=lambda r: r["run_id"])
    summary = json.loads((tmp_path / "dask" / "sweep.json").read_text())
    assert summary["finished"] == 4 and summary["timing"]["executor"]["kind"] == "dask"
    assert (tmp_path / "local" / "envelope_line.png").stat().st_size > 0


def test_rerun_and_resume_give_the_same_bytes(tmp_path):
    path = small_sweep(tmp_path)
    assert sweep(path, tmp_path / "a", "--workers", "1") == 0
    first = (tmp_path / "a" / "runs.csv").read_bytes()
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


def test_check_gains_adds_the_envelope_to_the_report(tmp_path, capsys):
    out = tmp_path / "out"
    assert sweep(small_sweep(tmp_path), out, "--workers", "1") == 0
    tracking = sum(r["tracks"] == "true" for r in rows(out))
    report = tmp_path / "review" / "review.md"
    main(["check-gains", str(PAPER), "--sweep", str(out / "runs.csv"), "--report", str(report)])
    assert f"envelope        {tracking}/4 runs of the sweep track" in capsys.readouterr().out
    text = report.read_text()
    assert "## Envelope (sweep)" in text and f"**{tracking} track" in text
    assert "| `plant.parameters.m2` |" in text
    assert (report.parent / "review_envelope_line.png").is_file()
    assert "![review_envelope_line.png](review_envelope_line.png)" in text


def fault_sweep(tmp_path: Path, fault_fmu, faults: list[str]) -> Path:
    base = json.loads(PAPER.read_text())
    base["plant"] = {"fmu": str(fault_fmu("none"))}
    base["simulation"]["stop_time"] = 1.5
    document = {
        "name": "faults",
        "base": base,
        "axes": [{"path": "plant.fmu", "name": "fault", "values": [
            str(fault_fmu(f)) for f in faults], "labels": faults}],
    }  # fmt: skip
    return write(tmp_path / "faults.json", document)


@pytest.mark.parametrize("place", ["local", "dask"])
def test_hanging_and_crashing_runs_are_one_failed_row_each(tmp_path, fault_fmu, place, request):
    path = fault_sweep(tmp_path, fault_fmu, ["none", "hang", "segfault"])
    where = ["--workers", "2"]
    if place == "dask":
        where = ["--dask", request.getfixturevalue("dask_cluster")]
    assert sweep(path, tmp_path / "out", "--timeout", "30", *where) == 0
    by_fault = {r["fault"]: r for r in rows(tmp_path / "out")}
    assert by_fault["none"]["status"] == "ok"
    assert by_fault["hang"]["status"] == "failed"
    assert "watchdog killed the FMU process" in by_fault["hang"]["message"]
    assert by_fault["segfault"]["status"] == "failed"
    assert "SIGSEGV" in by_fault["segfault"]["message"]


def test_a_crash_in_a_local_worker_fails_only_its_run(tmp_path, fault_fmu):
    # In-process, the segfault kills a pool worker; its runs are retried isolated.
    path = fault_sweep(tmp_path, fault_fmu, ["none", "segfault"])
    assert sweep(path, tmp_path / "out", "--workers", "2", "--no-isolate") == 0
    by_fault = {r["fault"]: r for r in rows(tmp_path / "out")}
    assert by_fault["none"]["status"] == "ok"
    assert by_fault["segfault"]["status"] == "failed"
    assert "SIGSEGV" in by_fault["segfault"]["message"]


def test_the_fmu_is_sent_when_the_worker_does_not_see_its_path(tmp_path, plant_fmu_path):
    import hashlib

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

    from fmu_ctrl.scenario import load_scenario
    from fmu_ctrl.sweep_worker import resolved_fmu

    plant = load_scenario(PAPER).plant
    assert resolved_fmu(plant, None) is resolved_fmu(plant, None)
    first = shutil.copy(plant_fmu_path, tmp_path / "arm.fmu")
    as_file = replace(plant, fmu=str(first))
    found = resolved_fmu(as_file, "a" * 64)
    assert found.path == Path(first) and resolved_fmu(as_file, "a" * 64) is found
    assert resolved_fmu(as_file, "b" * 64) is not found  # another content hash: resolved again
