"""A third-party-style FMI 3.0 co-simulation plant (PythonFMU3) plugs in by mapping.

``tests/data/vendor/vendor_arm_fmi3.py`` is the FMI 2.0 vendor arm's variables
and physics behind PythonFMU3's FMI 3.0 wrapper.  Mapped by the same names and
scales (the scenario's plant block is untouched but for the file), the closed
loop on it must write the same results.csv as on the FMI 2.0 PythonFMU arm: the
master reads and writes the same numbers through ``fmi3GetFloat64`` /
``fmi3DoStep`` as through ``fmi2GetReal`` / ``fmi2DoStep``.  Measured: identical
to the last digit written (difference 0); the bound is 1e-9.
"""

import csv
import json
from pathlib import Path

import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu
from helpers import SCENARIOS, run_cli
from helpers.vendor_fmus import build_vendor_fmu

TOLERANCE = 1.0e-9
STOP = 2.0  # s: 10 000 control periods of 0.2 ms

pytestmark = pytest.mark.usefixtures("restore_sys_path")  # pythonfmu FMUs run in-process


@pytest.fixture(scope="module")
def fmus(tmp_path_factory: pytest.TempPathFactory) -> dict[int, Path]:
    folder = tmp_path_factory.mktemp("vendor3")
    return {
        2: build_vendor_fmu("vendor_arm.py", folder),
        3: build_vendor_fmu("vendor_arm_fmi3.py", folder, "vendor_arm.py", builder="pythonfmu3"),
    }


def results(fmu: Path, folder: Path) -> list[dict[str, str]]:
    """Run the vendor scenario on `fmu` (in its own process) and return its results.csv rows."""
    document = json.loads((SCENARIOS / "vendor_arm.json").read_text())
    document["plant"]["fmu"] = str(fmu)
    document["simulation"]["stop_time"] = STOP
    document["output"] = {"directory": str(folder / "out"), "figures": False}
    scenario = folder / "scenario.json"
    scenario.write_text(json.dumps(document))
    proc = run_cli("simulate", scenario)
    assert proc.returncode == 0, proc.stderr
    with (folder / "out" / "results.csv").open(newline="") as handle:
        return list(csv.DictReader(handle))


def test_the_pythonfmu3_arm_is_a_valid_fmi3_cosimulation_fmu(fmus):
    description = read_model_description(str(fmus[3]))
    assert description.fmiVersion == "3.0"
    assert description.coSimulation is not None and description.modelExchange is None
    assert validate_fmu(str(fmus[3])) == []
    names = {v.name for v in description.modelVariables}
    assert {"arm.joint1.torque_cmd", "arm.joint2.angle_deg", "arm.joint1.angle0_deg"} <= names


def test_fmi3_and_fmi2_vendor_arms_give_the_same_results(fmus, tmp_path):
    (tmp_path / "2").mkdir(), (tmp_path / "3").mkdir()
    two, three = results(fmus[2], tmp_path / "2"), results(fmus[3], tmp_path / "3")
    assert len(two) == len(three) == round(STOP / 0.01) + 1
    assert list(two[0]) == list(three[0])
    worst = max(abs(float(a[k]) - float(b[k])) for a, b in zip(two, three, strict=True)
                for k in a)  # fmt: skip
    assert worst <= TOLERANCE
    for version, method in (("2", "fmi2DoStep"), ("3", "fmi3DoStep")):
        summary = json.loads((tmp_path / version / "out" / "summary.json").read_text())
        assert summary["status"] == "ok"
        assert summary["fmu"]["fmi_version"] == f"{version}.0"
        assert summary["simulation"]["plant_step"]["method"] == method
