"""A sweep's ``runs.csv`` and ``sweep.json`` carry summary.json's tracking verdict (issue 21)."""

import json
from pathlib import Path

import pytest
from helpers.sweep_cases import PAPER, rows, small_sweep, sweep, write

from fmu_ctrl.review.sweep_review import read_envelope
from fmu_ctrl.sweep.file import load_sweep

#: runs.csv's columns before issue 21: kept, in this order.
FORMAT_1_COLUMNS = ["run_id", "plant.parameters.m2", "controller", "status", "tracks", "end_time",
                    "max_abs_e_last_quarter", "rms_e_last_quarter", "final_abs_e", "max_abs_u",
                    "final_zeta", "N_sign_changes"]  # fmt: skip
#: Between the two known-sign PID runs' max |e| over the last quarter (0.51, 0.54 rad)
#: and the Nussbaum PID's (above 1 rad) at 0.3 s: some runs track, some do not.
TOLERANCE = 0.6


@pytest.fixture(scope="module")
def tolerant_sweep(tmp_path_factory) -> tuple[Path, Path]:
    """The four-run sweep with a tolerance some runs meet, run once (read-only)."""
    folder = tmp_path_factory.mktemp("tracking_sweep")
    path = small_sweep(folder, tracking_tolerance=TOLERANCE)
    assert sweep(path, folder / "out", "--workers", "1") == 0
    return path, folder / "out"


def test_runs_csv_adds_the_tracking_columns_and_keeps_the_old_ones(tolerant_sweep):
    _, out = tolerant_sweep
    header = (out / "runs.csv").read_text().splitlines()[0].split(",")
    added = ["late_sign_changes", "peak_abs_e", "time_to_track", "time_to_track[1]",
             "time_to_track[2]"]  # fmt: skip
    assert header == FORMAT_1_COLUMNS + added + ["message"]


def test_tracks_in_runs_csv_is_the_last_quarter_within_the_tolerance(tolerant_sweep):
    _, out = tolerant_sweep
    table = rows(out)
    for row in table:
        within = float(row["max_abs_e_last_quarter"]) <= TOLERANCE
        assert row["tracks"] == ("true" if row["status"] == "ok" and within else "false")
        assert float(row["peak_abs_e"]) >= float(row["max_abs_e_last_quarter"])
        assert row["late_sign_changes"] == "0"  # 0.3 s runs: nothing after 15 s
        joints = [row["time_to_track[1]"], row["time_to_track[2]"]]
        latest = "" if "" in joints else max(joints, key=float)
        assert row["time_to_track"] == latest
    verdicts = {(r["controller"], r["tracks"]) for r in table}
    assert verdicts == {("known_sign_pid", "true"), ("nussbaum_pid", "false")}


def test_sweep_json_states_its_format_and_the_definition(tolerant_sweep):
    _, out = tolerant_sweep
    document = json.loads((out / "sweep.json").read_text())
    assert document["format_version"] == 2
    tracking = document["tracking"]
    assert tracking["tolerance"] == TOLERANCE and tracking["settle_time"] == 15.0
    assert tracking["runs_tracking"] == 2 and tracking["runs_with_late_sign_changes"] == 0
    assert "last quarter" in tracking["definition"]


def test_the_sweep_review_reads_the_new_columns_as_metrics_not_axes(tolerant_sweep):
    _, out = tolerant_sweep
    envelope = read_envelope(out / "runs.csv")
    assert set(envelope.boundary) == {"plant.parameters.m2", "controller"}
    assert envelope.tracking == 2
    assert envelope.boundary["controller"] == (["known_sign_pid"], ["nussbaum_pid"])
    assert envelope.criterion == (
        "status ok and max |e_i| over the last quarter <= 0.6 rad on every joint"
    )


def test_resume_runs_again_a_journal_record_without_a_verdict(tmp_path, tolerant_sweep):
    path, done = tolerant_sweep
    journal = [json.loads(line) for line in (done / "runs.jsonl").read_text().splitlines()]
    del journal[0]["tracks"]  # as an earlier fmu-ctrl wrote it
    (tmp_path / "out").mkdir()
    lines = "".join(json.dumps(record) + "\n" for record in journal)
    (tmp_path / "out" / "runs.jsonl").write_text(lines)
    assert sweep(path, tmp_path / "out", "--workers", "1", "--resume") == 0
    timing = json.loads((tmp_path / "out" / "sweep.json").read_text())["timing"]
    assert timing["resumed_runs"] == 3 and timing["runs_this_invocation"] == 1
    assert (tmp_path / "out" / "runs.csv").read_bytes() == (done / "runs.csv").read_bytes()


def test_a_sweep_without_a_tolerance_takes_the_base_scenarios_else_0_1(tmp_path):
    assert load_sweep(small_sweep(tmp_path)).tracking_tolerance == 0.1
    base = json.loads(PAPER.read_text())
    base["output"] = {"tracking_tolerance": 0.25}
    path = small_sweep(tmp_path, base=write(tmp_path / "base.json", base))
    assert load_sweep(path).tracking_tolerance == 0.25
    document = json.loads(path.read_text())
    document["tracking_tolerance"] = 0.3
    assert load_sweep(write(path, document)).tracking_tolerance == 0.3
