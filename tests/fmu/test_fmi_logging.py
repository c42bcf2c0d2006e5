"""``simulate --fmi-logging`` (fmpy's call trace) and ``--debug-logging`` (the FMU's own log)."""

import json
from pathlib import Path

from helpers import PAPER, SCENARIOS, run_cli
from helpers.fault_runs import fault_scenario

from fmu_ctrl.fmu.fmi_logging import FmiLogging, configure, fmi_settings


def short(tmp_path: Path, base: Path = PAPER, **simulation: object) -> Path:
    doc = json.loads(base.read_text())
    doc["simulation"].update(simulation)
    doc["output"] = {"directory": str(tmp_path / "out"), "figures": False}
    path = tmp_path / "short.json"
    path.write_text(json.dumps(doc))
    return path


def test_fmi_logging_to_stderr_traces_every_call(tmp_path):
    done = run_cli("simulate", short(tmp_path, stop_time=0.01), "--quiet", "--fmi-logging")
    assert done.returncode == 0, done.stderr
    lines = [line for line in done.stderr.splitlines() if line.startswith("[FMI] ")]
    assert lines[0].startswith('[FMI] fmi2Instantiate(instanceName="plant"')
    assert lines[-1].startswith("[FMI] fmi2FreeInstance(")
    assert any(line.startswith("[FMI] fmi2GetDerivatives(") and line.endswith("-> OK")
               for line in lines)  # fmt: skip
    assert fmi_settings() == FmiLogging()  # switched off again after the command


def test_debug_logging_switches_on_the_fmus_categories(tmp_path):
    log = tmp_path / "debug.log"
    done = run_cli("simulate", short(tmp_path, stop_time=0.01), "--quiet", "--debug-logging", log)
    assert done.returncode == 0, done.stderr
    lines = log.read_text().splitlines()
    assert "[logCalls] fmi2SetDebugLogging" in lines and "[logCalls] fmi2GetDerivatives" in lines
    assert "[logCalls]" not in done.stderr


def test_the_compiled_loop_takes_the_wrapped_calls_and_results_do_not_change(tmp_path):
    """Co-simulation at 1 kHz on the C controller: its raw loop would pass fmpy by; traced,
    every doStep is a line, and results.csv is byte for byte the untraced run's."""
    scenario = short(tmp_path, base=SCENARIOS / "deployed.json", stop_time=0.02)
    plain = run_cli("simulate", scenario, "--quiet", "--set", "plant.interface=co_simulation")
    assert plain.returncode == 0, plain.stderr
    expected = (tmp_path / "out" / "results.csv").read_bytes()
    log = tmp_path / "calls.log"
    traced = run_cli(
        "simulate", scenario, "--quiet", "--set", "plant.interface=co_simulation",
        "--fmi-logging", log,
    )  # fmt: skip
    assert traced.returncode == 0, traced.stderr
    assert (tmp_path / "out" / "results.csv").read_bytes() == expected
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["simulation"]["controller_implementation"] == "compiled"
    steps = [line for line in log.read_text().splitlines() if line.startswith("[FMI] fmi2DoStep(")]
    assert len(steps) == 20


def test_an_isolated_child_forwards_its_lines_even_when_the_fmu_crashes(tmp_path, fault_fmu):
    """The fault FMU segfaults at t = 1 s in a child: the log file holds the calls up to it."""
    log = tmp_path / "calls.log"
    scenario = fault_scenario(tmp_path, fault_fmu("segfault"), stop_time=1.5)
    done = run_cli("simulate", scenario, "--quiet", "--isolate", "--fmi-logging", log,
                   "--debug-logging", log)  # fmt: skip
    assert done.returncode == 1
    assert "killed by signal SIGSEGV" in done.stderr
    lines = log.read_text().splitlines()
    assert lines[0].startswith("[FMI] fmi2Instantiate(")
    assert sum(line.startswith("[FMI] fmi2GetDerivatives(") for line in lines) > 100
    assert not any("fmi2FreeInstance" in line for line in lines)  # the child died first


def test_a_log_file_that_is_a_directory_is_refused_before_the_run(tmp_path):
    done = run_cli("simulate", short(tmp_path, stop_time=0.01), "--quiet",
                   "--fmi-logging", tmp_path)  # fmt: skip
    assert done.returncode == 2
    assert done.stderr.count("\n") == 1 and "directory" in done.stderr
    assert not (tmp_path / "out" / "results.csv").exists()


def test_configure_is_per_process_and_off_by_default():
    lines: list[tuple[str, str]] = []
    configure(FmiLogging(calls=True), lambda kind, line: lines.append((kind, line)))
    try:
        from fmu_ctrl.fmu.fmi_logging import call_logger, debug_line

        call_logger()("fmi2DoStep(...) -> OK")
        debug_line("[logCalls] fmi2DoStep")  # debug is off: dropped
    finally:
        configure(FmiLogging(), lambda kind, line: None)
    assert lines == [("calls", "[FMI] fmi2DoStep(...) -> OK")]
