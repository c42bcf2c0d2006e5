"""Misbehaving FMUs (``tests/data/fault_fmus/``) end a run with one clear line and rows kept."""

import json
import signal
import tempfile
from pathlib import Path

import pytest
from helpers import run_cli
from helpers.fault_runs import PLACES, fault_scenario, results

from fmu_ctrl.cli.main import main
from fmu_ctrl.scenario.scenario import scenario_schema


def run(scenario: Path, *flags: str) -> int:
    return main(["simulate", str(scenario), "--quiet", *flags])


def assert_failed_at_one_second(tmp_path: Path, message_start: str, err: str) -> dict:
    """Exit-1 checks shared by every fault striking at t = 1 s."""
    rows, summary = results(tmp_path)
    assert summary["status"] == "failed"
    assert summary["message"].startswith(message_start)
    assert err.splitlines()[0] == f"fmu-ctrl: failed: {summary['message']}"
    # Every row up to the last good sample is on disk, none after the fault.
    times = [row[0] for row in rows]
    assert times == pytest.approx([k * 0.01 for k in range(len(rows))])
    assert 0.95 <= times[-1] < 1.0
    assert summary["end_time"] == times[-1] and summary["samples"] == len(rows)
    return summary


@pytest.mark.parametrize("place", PLACES)
def test_the_fault_free_build_runs_to_the_end(tmp_path, fault_fmu, place):
    assert run(fault_scenario(tmp_path, fault_fmu("none")), place) == 0
    rows, summary = results(tmp_path)
    assert summary["status"] == "ok" and rows[-1][0] == 3.0
    assert len(rows) == 301 and summary["solver_stats"]["nfev"] > 0


def test_a_segfault_in_the_fmu_keeps_the_rows_so_far(tmp_path, fault_fmu, capsys, monkeypatch):
    scratch = tmp_path / "scratch"
    scratch.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(scratch))
    # No wall-clock bound (the suite runs in parallel on loaded machines): the message
    # says the child died of the signal, not of the watchdog.
    assert run(fault_scenario(tmp_path, fault_fmu("segfault")), "--isolate") == 1
    assert_failed_at_one_second(
        tmp_path, "FMU process killed by signal SIGSEGV at t = 0.9", capsys.readouterr().err
    )
    assert list(scratch.iterdir()) == []  # the dead child's extracted FMU is removed too


def test_a_hang_in_the_fmu_is_ended_by_the_watchdog(tmp_path, fault_fmu, capsys, monkeypatch):
    scratch = tmp_path / "scratch"
    scratch.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(scratch))
    # The message, not a wall-clock bound, says the stall watchdog (not the hard limit) fired.
    assert run(fault_scenario(tmp_path, fault_fmu("hang")), "--timeout", "2") == 1
    assert_failed_at_one_second(
        tmp_path,
        "no progress for 2 s: watchdog killed the FMU process at t = 0.9",
        capsys.readouterr().err,
    )
    assert list(scratch.iterdir()) == []


def test_a_segfault_in_process_is_what_isolation_prevents(tmp_path, fault_fmu):
    """Without the child, the whole program dies and nothing is written."""
    scenario = fault_scenario(tmp_path, fault_fmu("segfault"))
    scratch = tmp_path / "scratch"  # the dead process's extracted FMU stays here
    scratch.mkdir()
    proc = run_cli(
        "simulate", scenario, "--quiet", "--no-isolate", env={"TMPDIR": str(scratch)}
    )  # fmt: skip
    assert proc.returncode == -signal.SIGSEGV
    # The directory was checked and locked before the run; no result reached it.
    assert [p.name for p in (tmp_path / "results").iterdir()] == [".fmu-ctrl.lock"]


def test_timeout_needs_isolation(tmp_path, fault_fmu, capsys):
    scenario = fault_scenario(tmp_path, fault_fmu("none"))
    assert run(scenario, "--no-isolate", "--timeout", "5") == 2
    assert capsys.readouterr().err == (
        "fmu-ctrl: error: --timeout needs the FMU in a child process: drop --no-isolate\n"
    )


@pytest.mark.parametrize("place", PLACES)
def test_fmi2_error_from_get_derivatives(tmp_path, fault_fmu, capsys, place):
    assert run(fault_scenario(tmp_path, fault_fmu("derivative_error")), place) == 1
    summary = assert_failed_at_one_second(
        tmp_path,
        "derivative_error_me.fmu: evaluating derivatives failed: fmi2GetDerivatives failed "
        "with status 3 (error). (FMU says: [logStatusError] fmi2GetDerivatives: injected fault "
        "at t = 1",
        capsys.readouterr().err,
    )
    assert "(stopped at t = 0.9" in summary["message"]


@pytest.mark.parametrize(
    ("fault", "what"),
    [
        ("nan_derivative", "non-finite derivative der(v[1]) = nan (status OK) at t = 1"),
        ("nan_output", "non-finite output q[2] = nan (status OK) at t = 1"),
    ],
)
@pytest.mark.parametrize("place", PLACES)
def test_nan_with_status_ok_names_the_variable(tmp_path, fault_fmu, capsys, fault, what, place):
    assert run(fault_scenario(tmp_path, fault_fmu(fault)), place) == 1
    assert_failed_at_one_second(tmp_path, f"{fault}_me.fmu: {what}", capsys.readouterr().err)


@pytest.mark.parametrize("place", PLACES)
def test_wrong_guid_is_refused_at_instantiation(tmp_path, fault_fmu, capsys, place):
    fmu = fault_fmu("none", wrong_guid=True)
    assert run(fault_scenario(tmp_path, fmu), place) == 1
    assert capsys.readouterr().err.splitlines() == [
        f"fmu-ctrl: error: {fmu.name}: fmi2Instantiate failed: Failed to instantiate model "
        "(FMU says: [logStatusError] fmi2Instantiate: wrong GUID "
        "{00000000-0000-0000-0000-000000000001}, expected {0f1e2d3c-fa17-4b1d-9e57-000000000001})"
    ]
    assert not (tmp_path / "results").exists()  # nothing ran, so nothing is written


SCHEMA = scenario_schema()["properties"]
SAMPLED_MODES = [
    m for m in SCHEMA["simulation"]["properties"]["mode"]["enum"] if m != "continuous"
]  # fmt: skip


@pytest.mark.skipif(
    not SAMPLED_MODES,
    reason="no sampled/co-simulation mode in fmu_ctrl yet (simulation.mode accepts only "
    "'continuous'); this test activates when it lands",
)
def test_do_step_discard_does_not_retry_forever(tmp_path, fault_fmu, capsys):
    """A CS FMU that discards every step from t = 1 on: stop, do not spin.

    The master should read fmi2LastSuccessfulTime, retry at most a few times,
    then end as failed naming fmi2DoStep and the time.
    """
    # Only the keys the schema knows: written before the sampled mode's exact fields were known.
    sampled = {"mode": SAMPLED_MODES[0]}
    if "period" in SCHEMA["simulation"]["properties"]:
        sampled["period"] = 1e-3
    scenario = fault_scenario(tmp_path, fault_fmu("discard", "cs"), **sampled)
    if "interface" in SCHEMA["plant"]["properties"]:
        doc = json.loads(scenario.read_text())
        doc["plant"]["interface"] = "co_simulation"
        scenario.write_text(json.dumps(doc))
    assert run(scenario, "--timeout", "20") == 1
    rows, summary = results(tmp_path)
    assert summary["status"] == "failed"
    assert "fmi2DoStep" in summary["message"] and "t = 1" in summary["message"]
    assert 0.95 <= rows[-1][0] <= 1.0


def test_nan_output_of_a_co_simulation_fmu_in_sampled_mode(tmp_path, fault_fmu, capsys):
    """The sampled master checks every read, not only the recorded samples."""
    scenario = fault_scenario(tmp_path, fault_fmu("nan_output", "cs"), mode="sampled", period=1e-3)
    doc = json.loads(scenario.read_text())
    doc["plant"]["interface"] = "co_simulation"
    scenario.write_text(json.dumps(doc))
    assert run(scenario, "--no-isolate") == 1
    rows, summary = results(tmp_path)
    assert summary["status"] == "failed"
    assert summary["message"].startswith(
        "nan_output_cs.fmu: non-finite output q[2] = nan (status OK) at t = 1"
    )
    assert capsys.readouterr().err.splitlines()[0] == f"fmu-ctrl: failed: {summary['message']}"
    assert 0.95 <= rows[-1][0] < 1.0
