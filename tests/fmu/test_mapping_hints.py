"""What names say about the mapping (camelCase angle units, gear ratios), and the run's
degree warning over the whole first second."""

import json
import math
import warnings

import pytest
from helpers import SCENARIOS

from fmu_ctrl.cli.main import main
from fmu_ctrl.exceptions import MappingWarning
from fmu_ctrl.fmu.mapping_hints import angle_unit_of_name, gear_parameters, name_words
from fmu_ctrl.fmu.units import FirstStepCheck
from fmu_ctrl.scenario.scenario import Signal


@pytest.mark.parametrize(
    ("name", "unit"),
    [("axis[2].angleDeg", "deg"), ("shoulder_deg", "deg"), ("AxisAngleRad", "rad"),
     ("jointAngleDegrees", "deg"), ("qDEG", "deg"), ("degradation", ""), ("radius", ""),
     ("arm.joint1.angle", "")],
)  # fmt: skip
def test_angle_units_are_read_from_the_words_of_a_name(name, unit):
    assert angle_unit_of_name(name) == unit


pytestmark = pytest.mark.usefixtures("restore_sys_path")  # pythonfmu FMUs run in-process


def test_gear_parameters_are_found_by_word_and_unit_ratios_skipped():
    found = gear_parameters([("axis[1].gearRatio", "100"), ("joint2.gear_ratio", "-50"),
                             ("drive.ratio", "1"), ("gearbox", "3"), ("radius", "0.1"),
                             ("axis[3].gearRatio", "n/a")])  # fmt: skip
    assert [(g.name, g.ratio) for g in found] == [("axis[1].gearRatio", 100.0),
                                                  ("joint2.gear_ratio", -50.0)]  # fmt: skip
    assert name_words("axis[1].gearRatio") == ["axis", "1", "gear", "ratio"]


@pytest.mark.subprocess  # the geared FMU is built by pythonfmu in a subprocess
def test_inspect_hints_degrees_and_gears_of_the_geared_arm(geared_fmu, capsys):
    assert main(["inspect", str(geared_fmu)]) == 0
    text = capsys.readouterr().out
    notes = text.split("check the scales of this plant block:")[1].split("plant block")[0]
    assert "axis[2].angleDeg: no unit declared; the name says degrees: scale 0.0174533" in notes
    assert "axis[1].gearRatio = 100 looks like a gear ratio" in notes
    assert "scale 0.0166667" in notes  # axis[2]'s 1/60
    block = json.loads(text[text.index("{") :])
    assert block["plant"]["positions"] == ["axis[1].angleDeg", "axis[2].angleDeg"]


def rows(q_of_t, stop: float, dt: float = 0.01) -> list[list[float]]:
    return [[k * dt, *q_of_t(k * dt)] for k in range(round(stop / dt) + 1)]


def checked(rows_: list[list[float]]) -> list[str]:
    positions = [Signal("a.angleDeg"), Signal("b.angleDeg")]
    check = FirstStepCheck(positions, slice(1, 3))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        for row in rows_:
            check(row)
    assert [str(w.message) for w in caught if w.category is MappingWarning] == check.issued
    return check.issued


def test_a_sag_from_zero_read_in_degrees_warns_within_the_first_second():
    # Released at 0 deg, the arm sags 40 degrees in 0.6 s: read as radians, 40 rad.
    issued = checked(rows(lambda t: (-40.0 * min(t / 0.6, 1.0) ** 2, 0.0), 2.0))
    assert len(issued) == 1
    assert "plant.positions[0] ('a.angleDeg', scale 1): q1 spanned" in issued[0]
    assert "if the FMU reports degrees, use scale 0.0174533" in issued[0]


def test_motion_within_a_turn_and_motion_after_the_first_second_do_not_warn():
    assert checked(rows(lambda t: (math.sin(3 * t), -2.0 * math.cos(t)), 3.0)) == []
    assert checked(rows(lambda t: (0.0 if t < 1.05 else 40.0 * (t - 1.05), 0.0), 3.0)) == []


@pytest.mark.subprocess
def test_a_run_reading_degrees_as_radians_from_zero_warns_before_it_diverges(
    geared_fmu, tmp_path, capsys
):
    """The geared arm starts at 0 deg (q(0) = 0 passes) and sags: q2 spans a turn first."""
    document = json.loads((SCENARIOS / "vendor_arm.json").read_text())
    document["plant"] = {
        "fmu": str(geared_fmu),
        "inputs": [{"name": "axis[1].motorTorque", "scale": 0.01},
                   {"name": "axis[2].motorTorque", "scale": 1 / 60}],
        "positions": ["axis[1].angleDeg", "axis[2].angleDeg"],  # degrees read as radians
        "velocity_estimator": {"type": "backward_difference"},
    }  # fmt: skip
    document["simulation"].update(period=0.001, stop_time=2.0)
    document["output"] = {"directory": str(tmp_path / "out"), "figures": False}
    path = tmp_path / "degrees.json"
    path.write_text(json.dumps(document))
    main(["simulate", str(path), "--quiet"])
    err = capsys.readouterr().err
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["end_time"] < 1.0  # it diverges within the first second ...
    spanned = [w for w in summary["warnings"] if "spanned" in w and "first" in w]
    assert spanned and "use scale 0.0174533" in spanned[0]  # ... after the warning
    assert err.index("warning: plant.positions[") < err.index("diverged")
