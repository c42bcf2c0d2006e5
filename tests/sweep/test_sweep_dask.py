"""``fmu-ctrl sweep --dask``: real Dask workers give the local rows, faults included."""

import json

import pytest
from helpers.sweep_cases import (
    STALL_TIMEOUT,
    assert_hang_and_segfault_failed_alone,
    fault_sweep,
    paper_fmu_scenario,
    rows,
    small_sweep,
    sweep,
)


@pytest.fixture
def paper_fmu_file(tmp_path, plant_fmu_path):
    """The paper scenario on the built-in arm given as an FMU file (so runs are isolated)."""
    return paper_fmu_scenario(tmp_path, plant_fmu_path)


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


def test_hanging_and_crashing_runs_are_one_failed_row_each_on_dask(
    tmp_path, fault_fmu, dask_cluster
):
    path = fault_sweep(tmp_path, fault_fmu, ["none", "hang", "segfault"])
    assert sweep(path, tmp_path / "out", "--timeout", STALL_TIMEOUT, "--dask", dask_cluster) == 0
    assert_hang_and_segfault_failed_alone(tmp_path / "out")
