"""What the isolation watchdog counts as progress and which time its messages name.

Cause 9 of issue 24: a sampled run's failure message named the time of the
last progress report (sent every 256 control periods) instead of the last
row; extracting a large FMU (no FMU call for a while) was taken for a stall.
"""

import pytest
from helpers.fault_runs import fault_scenario, results

import fmu_ctrl.fmu.plant_base as plant_base
from fmu_ctrl.cli.main import main
from fmu_ctrl.isolation.child import IsolatedChild
from fmu_ctrl.scenario.scenario import load_scenario


@pytest.mark.parametrize("implementation", ["python", "auto"])
def test_a_sampled_failure_names_a_time_no_older_than_the_last_row(
    tmp_path, fault_fmu, implementation
):
    """1 ms periods, a row every 10 ms, a segfault at t = 1 s: not the report of t = 0.768 s.

    The per-step loop in Python reports progress every 256 periods; the loop
    in C after its chunks of steps: the message names the later of that and
    the last row.
    """
    scenario = fault_scenario(
        tmp_path, fault_fmu("segfault", "cs"), mode="sampled", period=1e-3, output_interval=0.01,
        controller_implementation=implementation,
    )  # fmt: skip
    assert main(["simulate", str(scenario), "--quiet", "--isolate"]) == 1
    rows, summary = results(tmp_path)
    prefix, suffix = "FMU process killed by signal SIGSEGV at t = ", " s"
    assert summary["message"].startswith(prefix) and summary["message"].endswith(suffix)
    named = float(summary["message"][len(prefix) : -len(suffix)])
    assert rows[-1][0] <= named < 1.0
    assert 0.9 < rows[-1][0]


def test_extracting_a_large_fmu_is_not_a_stall(tmp_path, fault_fmu, monkeypatch):
    """Extraction that makes no FMU call for 4 stall timeouts: the run goes on (forked child)."""
    real_extract = plant_base.extract
    stall_timeout = 0.5

    def slow_extract(*args, **kwargs):
        import time

        end = time.monotonic() + 4 * stall_timeout  # the slow work of the attack, not a wait
        while time.monotonic() < end:
            sum(range(10_000))  # busy, holding the GIL as a slow unzip in Python would
        return real_extract(*args, **kwargs)

    monkeypatch.setattr(plant_base, "extract", slow_extract)
    scenario = load_scenario(fault_scenario(tmp_path, fault_fmu("none"), stop_time=0.1))
    with IsolatedChild(scenario, stall_timeout=stall_timeout, method="fork") as child:
        result = child.run()
    assert result.status.value == "ok", result.message
