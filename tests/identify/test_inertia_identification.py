"""``fmu-ctrl identify``: the inertia range from open-loop pulses, and the mapping checks.

Two plants with a known inertia range: the built-in arm (the exact range is the
review's, :func:`fmu_ctrl.analysis.scenario_design.builtin_inertia_range`) and the geared
vendor arm of ``tests/data/vendor/geared_arm.py``, whose range
(``M(q) + diag(N_i**2 J_i)``) is computed here from its equations.  Then the
geared arm mapped wrongly: gear factor left out, degrees read as radians.
"""

import json
import math
from pathlib import Path

import numpy as np
import pytest
from helpers import PAPER, SCENARIOS

from fmu_ctrl.analysis.scenario_design import builtin_inertia_range
from fmu_ctrl.cli.main import main
from fmu_ctrl.identify.run import identify
from fmu_ctrl.scenario.scenario import load_scenario

TOLERANCE = 0.10  # the bound; measured: ~1e-6 relative on both arms
DEG = math.pi / 180.0
GEARS, ROTORS = (100.0, 60.0), (2.0e-5, 3.0e-5)  # geared_arm.py's defaults


#: pythonfmu FMUs run in-process; every test here runs dozens of FMU instances
#: (seconds each, and a pythonfmu build: a subprocess) until the stored durations say so.
pytestmark = [pytest.mark.usefixtures("restore_sys_path"), pytest.mark.slow,
              pytest.mark.subprocess]  # fmt: skip


def geared_range() -> tuple[float, float]:
    """Return the exact range of the geared arm: M(q) + diag(N^2 J) over q2 (lc = l/2)."""
    m2, l1, l2, i1, i2 = 2.0, 1.0, 0.75, 1.66, 0.37
    k = m2 * l1 * l2 / 2.0
    r1, r2 = (n * n * j for n, j in zip(GEARS, ROTORS, strict=True))
    c = np.cos(np.linspace(-math.pi, math.pi, 3601))
    m = np.empty((c.size, 2, 2))
    m[:, 0, 0] = i1 + i2 + m2 * l1 * l1 + 2.0 * k * c + r1
    m[:, 0, 1] = m[:, 1, 0] = i2 + k * c
    m[:, 1, 1] = i2 + r2
    values = np.linalg.eigvalsh(m)
    return float(values.min()), float(values.max())


def geared_scenario(
    folder: Path,
    fmu: Path,
    *,
    gear: bool = True,
    degrees: bool = True,
    start_degrees: bool = True,
    stated: list[float] | None = None,
) -> Path:
    """Write a scenario for the geared arm, mapped right unless told otherwise."""
    document = json.loads((SCENARIOS / "vendor_arm.json").read_text())
    document.pop("description")

    def signals(names: list[str], scales: list[float]) -> list[dict]:
        return [{"name": n, "scale": s} for n, s in zip(names, scales, strict=True)]

    axes = ("axis[1]", "axis[2]")
    document["plant"] = {
        "fmu": str(fmu),
        "inputs": signals([f"{a}.motorTorque" for a in axes],
                          [1.0 / n if gear else 1.0 for n in GEARS]),
        "positions": signals([f"{a}.angleDeg" for a in axes], [DEG if degrees else 1.0] * 2),
        "start_positions": signals([f"{a}.startAngleDeg" for a in axes],
                                   [DEG if start_degrees else 1.0] * 2),
        "velocity_estimator": {"type": "backward_difference"},
    }  # fmt: skip
    document["simulation"]["period"] = 0.001
    if stated is not None:
        document["design"] = {"inertia_range": stated}
    path = folder / "geared.json"
    path.write_text(json.dumps(document))
    return path


def run_identify(capsys, *args: object) -> tuple[int, dict[str, str]]:
    """Run ``fmu-ctrl identify`` in-process; return its status and the verdict of each check."""
    status = main(["identify", *map(str, args)])
    out = capsys.readouterr().out
    verdicts = {}
    for line in out.splitlines():
        words = line.split(maxsplit=1)
        if len(words) == 2 and words[0] in ("ok", "flag", "unknown"):
            verdicts[words[1].split(":")[0]] = words[0]
    return status, verdicts


def assert_within(found: tuple[float, float], exact: tuple[float, float]) -> None:
    for f, e in zip(found, exact, strict=True):
        assert abs(f / e - 1.0) <= TOLERANCE, (found, exact)


@pytest.mark.parametrize("name", ["paper.json", "paper_kappa_neg.json", "three_link.json"])
def test_the_builtin_arm_range_is_found_within_ten_percent(name):
    scenario = load_scenario(SCENARIOS / name)
    found = identify(scenario)
    exact = builtin_inertia_range(scenario.plant.parameters, scenario.plant.builtin_model)
    assert_within(found.inertia_range, exact)
    n = scenario.joints  # fresh instances: 4**n poses and a probe, n + 1 runs each; the release
    assert found.experiments == (4**n + 1) * (n + 1) + 1


def test_the_geared_arm_range_is_found_and_the_design_block_written(geared_fmu, tmp_path, capsys):
    out = tmp_path / "design.json"
    status, verdicts = run_identify(capsys, geared_scenario(tmp_path, geared_fmu), "-o", out)
    assert status == 0, verdicts
    assert "flag" not in verdicts.values()
    assert verdicts["gear"] == verdicts["start pose"] == verdicts["first second"] == "ok"
    block = json.loads(out.read_text())
    assert list(block) == ["design"] and list(block["design"]) == ["inertia_range"]
    assert_within(tuple(block["design"]["inertia_range"]), geared_range())
    # The rounded range never lies inside the estimate: low rounded down, high up.
    low, high = block["design"]["inertia_range"]
    exact = geared_range()
    assert low <= exact[0] * (1 + 1e-3) and high >= exact[1] * (1 - 1e-3)


def test_a_gear_factor_left_out_is_flagged(geared_fmu, tmp_path, capsys):
    status, verdicts = run_identify(capsys, geared_scenario(tmp_path, geared_fmu, gear=False),
                                    "--grid", 2)  # fmt: skip
    assert status == 1
    assert verdicts["gear"] == "flag"
    assert verdicts["gravity per unit of q"] == verdicts["first second"] == "ok"


def test_a_stated_range_off_by_the_gear_is_flagged(geared_fmu, tmp_path, capsys):
    scenario = geared_scenario(tmp_path, geared_fmu, gear=False, stated=list(geared_range()))
    status, verdicts = run_identify(capsys, scenario, "--grid", 2)
    assert status == 1 and verdicts["stated inertia range"] == "flag"


def test_degrees_read_as_radians_are_flagged(geared_fmu, tmp_path, capsys):
    scenario = geared_scenario(tmp_path, geared_fmu, degrees=False, start_degrees=False)
    status, verdicts = run_identify(capsys, scenario, "--grid", 2)
    assert status == 1
    assert verdicts["first second"] == verdicts["gravity per unit of q"] == "flag"
    assert verdicts["gear"] == "ok"


def test_a_position_scale_that_disagrees_with_the_start_pose_is_flagged(
    geared_fmu, tmp_path, capsys
):
    scenario = geared_scenario(tmp_path, geared_fmu, degrees=False)
    status, verdicts = run_identify(capsys, scenario, "--grid", 2)
    assert status == 1 and verdicts["start pose"] == "flag"


@pytest.mark.parametrize("change", ["missing", "unknown name"])
def test_bad_start_positions_are_one_line_of_bad_input(geared_fmu, tmp_path, capsys, change):
    path = geared_scenario(tmp_path, geared_fmu)
    document = json.loads(path.read_text())
    if change == "missing":
        del document["plant"]["start_positions"]
    else:
        document["plant"]["start_positions"][1]["name"] = "axis[2].startAngle"
    path.write_text(json.dumps(document))
    assert main(["identify", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "plant.start_positions" in err[0], err
    if change != "missing":
        assert "plant.start_positions[1]" in err[0] and "axis[2].startAngleDeg" in err[0], err


def test_the_printed_block_is_json_to_paste(capsys):
    assert main(["identify", str(PAPER), "--grid", "2"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[-2] == "design block for the scenario:"
    low, high = json.loads(lines[-1])["design"]["inertia_range"]
    assert_within((low, high), builtin_inertia_range({}))


def test_a_gain_bound_below_k_min_of_the_identified_range_is_flagged(tmp_path, capsys):
    document = json.loads((SCENARIOS / "deployed.json").read_text())
    path = tmp_path / "deployed.json"
    path.write_text(json.dumps(document))
    status, verdicts = run_identify(capsys, path, "--grid", 2)
    assert status == 0, verdicts  # u_max 150 N m holds the paper's arm, the window is open
    assert verdicts["gain window"] == verdicts["holding torque"] == "ok"
    document["controller"]["deployment"]["gain_bound"] = 1.0e-3
    path.write_text(json.dumps(document))
    status, verdicts = run_identify(capsys, path, "--grid", 2)
    assert status == 1 and verdicts["gain window"] == "flag"
