"""Units of a vendor FMU: inspect's scales and hints, the warning at run start (issue 15).

The FMUs are the pythonfmu vendor arm (``tests/data/vendor/vendor_arm.py``, angles
declared ``unit="deg"``) and its variant ``vendor_arm_unitless.py``, whose
``*_deg`` outputs report degrees but declare no unit.
"""

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest
from helpers import ROOT

from fmu_ctrl.cli.main import main
from fmu_ctrl.fmu.interface import FmuUnit, FmuVariable
from fmu_ctrl.fmu.units import (
    ANGLE,
    ANGULAR_RATE,
    command_scale,
    command_unit_label,
    first_step_warnings,
    measured_scale,
    start_warnings,
)
from fmu_ctrl.scenario.scenario import Signal

VENDOR = ROOT / "tests" / "data" / "vendor"
ANGLES = ["arm.joint1.angle_deg", "arm.joint2.angle_deg"]
DEGREE_HINT = "`deg` in the name: degrees? scale 0.0174533"


def build(script: str, dest: Path) -> Path:
    env = {**os.environ, "PYTHONDONTWRITEBYTECODE": "1"}
    command = [sys.executable, "-m", "pythonfmu", "build", "-f", script]
    if script != "vendor_arm.py":  # a variant imports its parent module
        command.append("vendor_arm.py")
    proc = subprocess.run(
        [*command, "-d", str(dest)], cwd=VENDOR, capture_output=True, text=True, env=env
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return dest / f"{Path(script).stem}.fmu"


@pytest.fixture(scope="module")
def unitless_fmu(tmp_path_factory) -> Path:
    return build("vendor_arm_unitless.py", tmp_path_factory.mktemp("unitless"))


@pytest.fixture(scope="module")
def declared_fmu(tmp_path_factory) -> Path:
    return build("vendor_arm.py", tmp_path_factory.mktemp("declared"))


def inspect_output(fmu: Path, capsys) -> tuple[str, dict]:
    assert main(["inspect", str(fmu)]) == 0
    text = capsys.readouterr().out
    return text, json.loads(text[text.index("{") :])["plant"]


def test_inspect_flags_unitless_deg_outputs_with_a_degree_hint(unitless_fmu, capsys):
    text, block = inspect_output(unitless_fmu, capsys)
    assert f"no unit declared (2): {', '.join(ANGLES)}" in text
    for name in ANGLES:
        assert f"{name}: no unit declared; {DEGREE_HINT}" in text
    assert block["positions"] == ANGLES  # the FMU does not say degrees: a hint, not a guess


def test_inspect_takes_the_scale_from_the_declared_units_base_unit(declared_fmu, capsys):
    text, block = inspect_output(declared_fmu, capsys)
    assert block["positions"] == [{"name": n, "scale": math.pi / 180} for n in ANGLES]
    assert "no unit declared" not in text and "check the scales" not in text


def test_a_scale_one_mapping_of_degrees_warns_before_it_diverges(unitless_fmu, tmp_path, capsys):
    doc = json.loads((ROOT / "scenarios" / "vendor_arm.json").read_text())
    doc["plant"].update(fmu=str(unitless_fmu), positions=ANGLES)  # scale 1: q(0) reads 90 rad
    doc["simulation"].update(stop_time=0.05)
    doc["output"] = {"figures": False}
    path = tmp_path / "scale1.json"
    path.write_text(json.dumps(doc))
    status = main(["simulate", str(path), "--out", str(tmp_path / "out"), "--quiet"])
    err = capsys.readouterr().err.splitlines()
    assert status == 1
    warning = next(i for i, line in enumerate(err) if line.startswith("fmu-ctrl: warning: "))
    diverged = next(i for i, line in enumerate(err) if line.startswith("fmu-ctrl: diverged: "))
    assert warning < diverged
    assert "plant.positions[0] ('arm.joint1.angle_deg', scale 1): q1(0) = 90 rad" in err[warning]
    assert "use scale 0.0174533" in err[warning]
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert [f"fmu-ctrl: warning: {w}" for w in summary["warnings"]] == err[warning:diverged]


def test_plant_kappa_on_a_vendor_fmu_says_what_it_is_for(unitless_fmu, tmp_path, capsys):
    doc = json.loads((ROOT / "scenarios" / "vendor_arm.json").read_text())
    doc["plant"].update(fmu=str(unitless_fmu), kappa=[[1.0, 0.0], [0.0, 1.0]])
    doc["simulation"].update(stop_time=0.05)
    path = tmp_path / "kappa.json"
    path.write_text(json.dumps(doc))
    assert main(["simulate", str(path), "--out", str(tmp_path / "o"), "--no-isolate"]) == 2
    err = capsys.readouterr().err
    assert "plant.kappa: the FMU has no parameter 'kappa[1,1]'" in err
    assert "plant.kappa is for FMUs that expose kappa[i,j]" in err
    assert "control direction is exactly what the controller does not need to know" in err


def variable(name: str, unit: str = "") -> FmuVariable:
    return FmuVariable(name, "output", "continuous", "Real", unit, "", "")


def test_scales_follow_factor_and_refuse_to_guess_offsets_and_other_dimensions():
    deg = FmuUnit("deg", ANGLE, math.pi / 180)
    assert measured_scale(variable("q1", "deg"), deg, ANGLE).scale == math.pi / 180
    assert measured_scale(variable("q1", "deg"), deg, ANGLE).note == ""
    rpm = FmuUnit("rpm", ANGULAR_RATE, 2 * math.pi / 60)
    assert measured_scale(variable("w1", "rpm"), rpm, ANGULAR_RATE).scale == 2 * math.pi / 60
    shifted = FmuUnit("degOff", ANGLE, math.pi / 180, 1.0)
    assert "offset 1" in measured_scale(variable("q", "degOff"), shifted, ANGLE).note
    metre = FmuUnit("mm", (("m", 1),), 1e-3)
    assert "is not rad" in measured_scale(variable("x", "mm"), metre, ANGLE).note
    undefined = FmuUnit("deg", (), None)
    assert "no BaseUnit" in measured_scale(variable("q", "deg"), undefined, ANGLE).note
    assert "scale 1 assumes rad" in measured_scale(variable("q_1"), None, ANGLE).note
    knm = FmuUnit("kN.m", (("kg", 1), ("m", 2), ("s", -2)), 1000.0)
    assert command_scale(variable("tau", "kN.m"), knm).scale == pytest.approx(1e-3)
    assert command_unit_label(["N.m", "N.m"], [1.0, -1.0]) == "N.m"
    assert command_unit_label(["kN.m"], [1e-3]) == "0.001 kN.m"
    assert command_unit_label([""], [1.0]) == "FMU input, no unit declared"


def test_start_check_passes_a_plausible_pose_and_names_a_jump():
    positions = [Signal("q[1]"), Signal("q[2]")]
    assert start_warnings([math.pi / 2, -math.pi / 2], positions) == []
    assert start_warnings([1.2, 15.0], positions)[0].startswith("plant.positions[1] ('q[2]'")
    jumps = first_step_warnings([0.0, 0.0], [0.1, 4.0], 0.01, positions)
    assert len(jumps) == 1 and "q2 jumped +4 rad in the first 0.01 s" in jumps[0]


def test_a_declared_angle_unit_settles_the_scale_and_silences_the_unit_checks(declared_fmu):
    """Degrees declared as a unit with factor pi/180 settle scale pi/180; scale 1 is not settled."""
    from fmpy import read_model_description

    from fmu_ctrl.builtin.build import builtin_plant_fmu
    from fmu_ctrl.fmu.preflight import positions_settled_by_units

    vendor = read_model_description(str(declared_fmu))
    degree = [Signal(name, math.pi / 180) for name in ANGLES]
    assert positions_settled_by_units(vendor, degree) == (True, True)
    assert positions_settled_by_units(vendor, [Signal(ANGLES[0]), Signal("no_such")]) == (
        False,
        False,
    )
    builtin = read_model_description(str(builtin_plant_fmu()))
    assert positions_settled_by_units(builtin, [Signal("q[1]"), Signal("q[2]", 2.0)]) == (
        True,
        False,
    )
    q0, q1 = [0.0, 0.0], [4.0, 4.0]
    assert len(first_step_warnings(q0, q1, 0.01, degree)) == 2
    assert first_step_warnings(q0, q1, 0.01, degree, (True, False)) == [
        first_step_warnings(q0, q1, 0.01, degree)[1]
    ]


def test_a_diverging_built_in_run_is_not_taken_for_a_unit_error(tmp_path, capsys):
    """The built-in arm declares q in rad: a run that spins its joints is told it diverged, only."""
    doc = json.loads((ROOT / "scenarios" / "paper.json").read_text())
    doc["controller"] = {"type": "known_sign_pid", "gamma": 0.5, "gain": 200.0, "direction": 1}
    doc["plant"]["kappa"] = [[-1.0, 0.0], [0.0, -1.0]]  # told the wrong sign: it spins away
    doc["simulation"].update(stop_time=1.0)
    doc["output"] = {"figures": False}
    path = tmp_path / "wrong_sign.json"
    path.write_text(json.dumps(doc))
    status = main(["simulate", str(path), "--out", str(tmp_path / "out"), "--quiet"])
    err = capsys.readouterr().err
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert status == 1 and summary["status"] == "diverged", err
    assert "spanned" not in err and "jumped" not in err and summary["warnings"] == []
