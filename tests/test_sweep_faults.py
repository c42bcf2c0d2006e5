"""``fmu-ctrl sweep`` on local workers with faulty FMUs: one failed row per bad run."""

from sweep_cases import (
    STALL_TIMEOUT,
    assert_hang_and_segfault_failed_alone,
    fault_sweep,
    rows,
    sweep,
)


def test_hanging_and_crashing_runs_are_one_failed_row_each(tmp_path, fault_fmu):
    path = fault_sweep(tmp_path, fault_fmu, ["none", "hang", "segfault"])
    assert sweep(path, tmp_path / "out", "--timeout", STALL_TIMEOUT, "--workers", "2") == 0
    assert_hang_and_segfault_failed_alone(tmp_path / "out")


def test_a_crash_in_a_local_worker_fails_only_its_run(tmp_path, fault_fmu):
    # In-process, the segfault kills a pool worker; its runs are retried isolated.
    path = fault_sweep(tmp_path, fault_fmu, ["none", "segfault"])
    assert sweep(path, tmp_path / "out", "--workers", "2", "--no-isolate") == 0
    by_fault = {r["fault"]: r for r in rows(tmp_path / "out")}
    assert by_fault["none"]["status"] == "ok"
    assert by_fault["segfault"]["status"] == "failed"
    assert "SIGSEGV" in by_fault["segfault"]["message"]
