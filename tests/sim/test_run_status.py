"""How a run ends: RunStatus, the one ending of both loops, a failing solver."""

import csv
import json

import pytest
from helpers import PAPER
from scipy.integrate import RK45

from fmu_ctrl.cli.main import main
from fmu_ctrl.exceptions import SimulationError
from fmu_ctrl.sim import continuous
from fmu_ctrl.sim.status import RunStatus, loop_ending

FAILURE = "step size collapsed on purpose"


class FailingRK45(RK45):
    """RK45 that fails, as scipy's solvers do, from its 40th step on."""

    def _step_impl(self):
        self.calls = getattr(self, "calls", 0) + 1
        if self.calls >= 40:
            return False, FAILURE
        return super()._step_impl()


def test_a_failing_solver_ends_failed_with_its_message_and_rows_kept(
    tmp_path, monkeypatch, capsys, plant_fmu_path
):
    monkeypatch.setitem(continuous.SOLVERS, "RK45", FailingRK45)
    document = json.loads(PAPER.read_text())
    document["simulation"].update(solver="RK45", stop_time=2.0)
    scenario = tmp_path / "failing.json"
    scenario.write_text(json.dumps(document))
    out = tmp_path / "out"
    status = main(["simulate", str(scenario), "--out", str(out), "--quiet", "--no-isolate"])
    assert status == 1
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "failed"
    assert f"solver RK45 failed: {FAILURE}" in summary["message"]
    with (out / "results.csv").open() as handle:
        rows = list(csv.reader(handle))[1:]
    assert len(rows) > 2  # the rows up to the failure are kept
    assert 0.0 < float(rows[-1][0]) < 2.0
    assert f"failed: solver RK45 failed: {FAILURE}" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("body", "status", "message"),
    [
        (lambda: "", RunStatus.OK, ""),
        (lambda: "|q| exceeded 1 rad", RunStatus.DIVERGED, "|q| exceeded 1 rad"),
    ],
)
def test_loop_ending_of_a_returning_body(body, status, message):
    assert loop_ending(body) == (status, message)


def raise_(error: BaseException):
    raise error


def test_loop_ending_of_a_raising_body():
    assert loop_ending(lambda: raise_(SimulationError("plant broke"))) == (
        RunStatus.FAILED,
        "plant broke",
    )
    assert loop_ending(lambda: raise_(KeyboardInterrupt()))[0] is RunStatus.INTERRUPTED


def test_exit_codes_and_summary_words():
    assert {s.value: s.exit_code for s in RunStatus} == {
        "ok": 0,
        "diverged": 1,
        "failed": 1,
        "interrupted": 130,
    }
    assert json.dumps({"status": RunStatus.FAILED}) == '{"status": "failed"}'
