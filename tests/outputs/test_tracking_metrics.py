"""The tracking verdict (issue 21, item 4): one definition in summary.json, runs.csv and simulate.

The definitions on small made-up results first, then a real short run of the
paper scenario through ``fmu-ctrl simulate`` and through a sweep's row.
"""

import json
from pathlib import Path

import numpy as np
import pytest
from helpers import ROOT

from fmu_ctrl.cli.main import main
from fmu_ctrl.outputs.metrics import (
    SETTLE_TIME,
    late_sign_changes,
    time_to_track,
    tracking_verdict,
    worst_joint_last_quarter,
)
from fmu_ctrl.outputs.summary import FORMAT_VERSION, summary_document
from fmu_ctrl.scenario.scenario import load_scenario
from fmu_ctrl.sweep.worker import result_row

PAPER = ROOT / "scenarios" / "paper.json"
TOLERANCE = 0.1


def results(t: np.ndarray, **columns: np.ndarray) -> np.ndarray:
    """Return made-up results: ``time`` and the given columns (``e1`` is ``e[1]``)."""
    names = ["time"] + [f"{k[:-1]}[{k[-1]}]" if k[-1].isdigit() else k for k in columns]
    data = np.zeros(len(t), dtype=[(name, float) for name in names])
    data["time"] = t
    for name, values in zip(names[1:], columns.values(), strict=True):
        data[name] = values
    return data


def test_a_run_within_the_tolerance_from_the_start_tracks_from_t0():
    t = np.linspace(0.0, 20.0, 21)
    verdict = tracking_verdict(results(t, e1=0.05 * np.ones(21), e2=-0.1 * np.ones(21)), "ok", 0.1)
    assert verdict["tracks"] is True and verdict["verdict"] == "tracks"
    assert verdict["time_to_track"] == [0.0, 0.0]  # |e| equal to the tolerance is within
    assert verdict["tolerance"] == 0.1 and verdict["settle_time"] == SETTLE_TIME == 15.0


def test_a_run_that_reenters_the_tolerance_late_has_a_time_to_track_but_does_not_track():
    t = np.linspace(0.0, 20.0, 21)
    e = np.where(t < 18.0, 0.5, 0.01)  # the last quarter (t >= 15) starts outside
    verdict = tracking_verdict(results(t, e1=np.zeros(21), e2=e), "ok", TOLERANCE)
    assert verdict["time_to_track"] == [0.0, 18.0]
    assert verdict["tracks"] is False and verdict["verdict"] == "does not track"
    assert worst_joint_last_quarter(results(t, e1=np.zeros(21), e2=e)) == (2, 0.5)


def test_a_joint_outside_at_the_last_sample_has_no_time_to_track():
    t = np.linspace(0.0, 10.0, 11)
    e = np.where(t < 10.0, 0.0, 0.2)
    assert time_to_track(t, e, TOLERANCE) is None
    assert tracking_verdict(results(t, e1=e), "ok", TOLERANCE)["time_to_track"] == [None]


def test_a_leaving_and_returning_joint_counts_from_its_last_return():
    t = np.arange(10.0)
    e = np.array([1.0, 0.0, 0.0, 0.3, 0.0, np.nan, 0.0, 0.0, 0.0, 0.0])
    assert time_to_track(t, e, TOLERANCE) == 6.0  # NaN counts as outside


def test_a_run_that_did_not_end_ok_never_tracks_but_keeps_its_times():
    t = np.linspace(0.0, 4.0, 5)
    verdict = tracking_verdict(results(t, e1=np.zeros(5)), "diverged", TOLERANCE)
    assert verdict["tracks"] is False and verdict["time_to_track"] == [0.0]
    empty = tracking_verdict(results(np.zeros(0), e1=np.zeros(0)), "failed", TOLERANCE)
    assert empty["tracks"] is False and empty["time_to_track"] == [None]


def test_late_sign_changes_of_n_count_only_the_rows_after_the_settle_time():
    t = np.arange(0.0, 30.0, 1.0)
    n = np.where((t < 5.0) | ((t > 20.0) & (t < 22.0)), -1.0, 1.0)  # 2 early flips, 2 late
    n[t == 15.0] = -1.0  # a flip up to the settle time's row is not late; back after it is
    assert late_sign_changes(results(t, N=n)) == 3


def test_a_quick_flip_and_back_between_rows_counts_through_the_switch_counter():
    t = np.arange(0.0, 30.0, 1.0)
    first = np.where(t < 3.0, 0.0, 1.0)  # one early switch: not late
    second = np.where(t < 17.0, 1.0, 3.0)  # flip and back between 16 s and 17 s
    n = np.ones_like(t)  # N says nothing: the counters are read first
    data = results(t, switches1=first, switches2=second, N=n)
    assert late_sign_changes(data) == 2


def test_no_late_sign_change_is_counted_in_a_run_shorter_than_the_settle_time():
    t = np.linspace(0.0, 10.0, 11)
    flipping = np.where(np.arange(11) % 2, 1.0, -1.0)
    assert late_sign_changes(results(t, N=flipping)) == 0
    assert late_sign_changes(results(t, switches1=np.arange(11.0))) == 0


def test_a_known_sign_controller_has_no_late_sign_changes():
    t = np.linspace(0.0, 30.0, 31)
    assert late_sign_changes(results(t, N=-np.ones(31))) == 0  # known-sign PID: N = -d
    assert late_sign_changes(results(t, N=np.zeros(31))) == 0  # computed torque
    assert late_sign_changes(results(t, e1=np.zeros(31))) == 0  # no N column at all


def write_paper(folder: Path, stop_time: float, **output) -> Path:
    document = json.loads(PAPER.read_text())
    document["simulation"]["stop_time"] = stop_time
    document["output"] = {"figures": False, **output}
    path = folder / "paper_short.json"
    path.write_text(json.dumps(document))
    return path


def test_a_short_paper_run_ends_ok_says_it_does_not_track_and_exits_0(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["simulate", str(write_paper(tmp_path, 2.0)), "--out", str(out), "--quiet"]) == 0
    err = capsys.readouterr().err.splitlines()
    assert err[-1] == (
        "fmu-ctrl: run ended ok but does not track: max |e[2]| over the last quarter "
        "5.72 rad > 0.1 rad"
    )
    summary = json.loads((out / "summary.json").read_text())
    assert summary["format_version"] == FORMAT_VERSION >= 4  # the tracking block came with 4
    assert summary["status"] == "ok"
    assert summary["tracking"] == {
        "verdict": "does not track",
        "tolerance": 0.1,
        "tracks": False,
        "time_to_track": [None, None],
        "late_sign_changes": 0,
        "settle_time": 15.0,
    }


def test_the_scenario_tolerance_decides_the_verdict_and_silences_the_line(tmp_path, capsys):
    out = tmp_path / "out"
    path = write_paper(tmp_path, 2.0, tracking_tolerance=10.0)
    assert main(["simulate", str(path), "--out", str(out)]) == 0
    captured = capsys.readouterr()
    assert "does not track" not in captured.err
    assert "tracking    tracks (tolerance 10 rad); time to track 0 s, 0 s;" in captured.out
    tracking = json.loads((out / "summary.json").read_text())["tracking"]
    assert tracking["tracks"] is True and tracking["tolerance"] == 10.0


@pytest.mark.parametrize("value", [0, -0.1, "0.1"])
def test_a_bad_tracking_tolerance_is_one_line_naming_the_field(tmp_path, capsys, value):
    path = write_paper(tmp_path, 2.0, tracking_tolerance=value)
    assert main(["simulate", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(path) in err[0] and "output.tracking_tolerance" in err[0]


def test_a_sweep_row_and_summary_json_give_the_same_verdict(tmp_path):
    from fmu_ctrl.sim.master import simulate

    scenario = load_scenario(write_paper(tmp_path, 2.0, tracking_tolerance=4.0))
    result = simulate(scenario)
    tracking = summary_document(result, scenario)["tracking"]
    row = result_row(result, scenario)
    assert row["tracks"] is tracking["tracks"] is False  # joint 2 ends within, not its tail
    assert row["joint_time_to_track"] == tracking["time_to_track"]
    assert tracking["time_to_track"][0] is not None and tracking["time_to_track"][1] is not None
    assert row["time_to_track"] == max(tracking["time_to_track"])
    assert row["late_sign_changes"] == tracking["late_sign_changes"] == 0
    assert row["peak_abs_e"] == max(summary_document(result, scenario)["metrics"]["max_abs_e"])
