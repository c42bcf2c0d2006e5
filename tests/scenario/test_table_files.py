"""Table files of a scenario (reference.file, disturbance.file): each problem one line."""

import json
import math
from pathlib import Path

import pytest
from helpers import run_cli
from helpers.table_inputs import TABLE_SCENARIO, TABLES, disturbed, document, write_table

from fmu_ctrl.exceptions import ScenarioError
from fmu_ctrl.scenario.scenario import scenario_from_dict

DATA = TABLES


COSINE_ROWS = [[0.01 * k, math.cos(0.01 * k), -math.cos(0.01 * k)] for k in range(401)]


def bad_table(tmp_path: Path, case: str) -> tuple[dict, str]:
    """A scenario whose table has one problem, and the message expected (its end)."""
    header, rows = "time,q_d[1],q_d[2]", [list(r) for r in COSINE_ROWS]
    doc = document(TABLE_SCENARIO)
    doc["reference"]["file"] = "ref.csv"
    expected = {
        "decreasing": "ref.csv: time 0.1 (row 12) follows 0.1: times must increase",
        "missing column": "ref.csv: column q_d[1] is missing",
        "unknown column": "ref.csv: unknown column 'qd[2]' (expected q_d[1], ...)",
        "nan": "ref.csv: line 6, q_d[2]: nan is not a finite number",
        "few rows": "ref.csv: has 3 rows, at least 4 are needed",
        "short": "ref.csv: covers 0 to 4 s, the run 0 to 5 s (simulation.stop_time)",
        "text": "ref.csv: line 3, q_d[1]: 'one' is not a number",
        "missing file": "ref.csv: no such file",
    }[case]
    if case == "decreasing":
        rows[11][0] = rows[10][0]
    elif case == "missing column":
        header = "time,q_d[2],q_d[3]"
    elif case == "unknown column":
        header = "time,q_d[1],qd[2]"
    elif case == "few rows":
        rows = rows[:3]
    elif case == "short":
        doc["simulation"]["stop_time"] = 5.0
    if case != "missing file":
        write_table(tmp_path / "ref.csv", header, rows)
    text = (tmp_path / "ref.csv").read_text() if case != "missing file" else ""
    if case == "nan":
        lines = text.splitlines()
        lines[5] = lines[5].rsplit(",", 1)[0] + ",nan"
        (tmp_path / "ref.csv").write_text("\n".join(lines) + "\n")
    if case == "text":
        lines = text.splitlines()
        lines[2] = "0.01,one,-1.0"
        (tmp_path / "ref.csv").write_text("\n".join(lines) + "\n")
    return doc, f"reference.file: {expected}"


@pytest.mark.parametrize(
    "case",
    ["decreasing", "missing column", "unknown column", "nan", "few rows", "short", "text",
     "missing file"],
)  # fmt: skip
def test_bad_reference_tables_are_one_line_errors(tmp_path, case):
    doc, expected = bad_table(tmp_path, case)
    with pytest.raises(ScenarioError) as caught:
        scenario_from_dict(doc, base_dir=tmp_path)
    assert str(caught.value) == f"<dict>: {expected}"


def test_a_disturbance_of_another_joint_count_is_refused(tmp_path):
    doc = disturbed(tmp_path, "continuous")
    write_table(tmp_path / "tau.csv", "time,tau_d[1]", [[0.0, 1.0], [1.0, 1.0]])
    with pytest.raises(ScenarioError, match=r"disturbance.file: tau.csv: has 1 tau_d columns, "
                                            r"the reference has 2 joints"):  # fmt: skip
        scenario_from_dict(doc, base_dir=tmp_path)


def test_a_disturbance_time_three_times_is_refused(tmp_path):
    doc = disturbed(tmp_path, "continuous")
    rows = [[0.0, 0.0, 0.0], [0.5, 1.0, 1.0], [0.5, 2.0, 2.0], [0.5, 3.0, 3.0], [1.0, 0.0, 0.0]]
    write_table(tmp_path / "tau.csv", "time,tau_d[1],tau_d[2]", rows)
    with pytest.raises(ScenarioError, match="time 0.5 appears more than twice"):
        scenario_from_dict(doc, base_dir=tmp_path)


@pytest.mark.parametrize(
    ("change", "field", "reason"),
    [
        ({"joints": [{"amplitude": 1.0, "angular_frequency": 1.0}]}, "reference.joints",
         "is for a sinusoid"),
        ({"type": "sinusoid"}, "reference.joints", "required key is missing"),
        ({"file": None}, "reference.file", "required key is missing"),
    ],
)  # fmt: skip
def test_table_and_sinusoid_keys_do_not_mix(change, field, reason):
    doc = document(TABLE_SCENARIO)
    doc["reference"].update(change)
    doc["reference"] = {k: v for k, v in doc["reference"].items() if v is not None}
    with pytest.raises(ScenarioError, match=f"{field}: {reason}"):
        scenario_from_dict(doc, base_dir=DATA)


def test_computed_torque_is_refused_with_a_table():
    doc = document(TABLE_SCENARIO)
    doc["controller"] = {"type": "computed_torque", "kp": 25.0, "kd": 10.0}
    with pytest.raises(ScenarioError, match="controller.type: computed_torque takes qdd_d"):
        scenario_from_dict(doc, base_dir=DATA)


def test_validate_names_the_file_and_field_exit_2(tmp_path):
    """The command line: one line, exit status 2, no traceback."""
    doc, expected = bad_table(tmp_path, "nan")
    path = tmp_path / "mine.json"
    path.write_text(json.dumps(doc))
    done = run_cli("validate", path)
    assert done.returncode == 2
    assert done.stderr.strip().splitlines() == [f"fmu-ctrl: error: {path}: {expected}"]


def test_a_stop_time_past_the_table_is_refused_from_the_command_line(tmp_path):
    """--stop-time changes the run after the file's checks: the table must still cover it."""
    done = run_cli("simulate", TABLE_SCENARIO, "--stop-time", 12, "--out", tmp_path / "o")
    assert done.returncode == 2
    assert done.stderr.strip().splitlines() == [
        f"fmu-ctrl: error: {TABLE_SCENARIO}: --stop-time: 12 s is past the end of "
        "reference.file (10 s)"
    ]
