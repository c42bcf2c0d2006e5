"""Signal mapping, preflight and ``fmu-ctrl inspect`` on the built-in plant FMU."""

import json
import zipfile
from pathlib import Path

import numpy as np
import pytest
from helpers import PAPER, SCENARIOS

from fmu_ctrl.cli.main import main
from fmu_ctrl.exceptions import FmuError
from fmu_ctrl.fmu.plant import open_plant
from fmu_ctrl.scenario.scenario import load_scenario


def write_scenario(tmp_path: Path, fmu: Path | str, **plant) -> Path:
    doc = json.loads(PAPER.read_text())
    doc["plant"] = {"fmu": str(fmu), **plant}
    path = tmp_path / "s.json"
    path.write_text(json.dumps(doc))
    return path


def preflight_error(tmp_path: Path, fmu: Path | str, mode: str = "continuous", **plant) -> str:
    scenario = load_scenario(write_scenario(tmp_path, fmu, **plant))
    with pytest.raises(FmuError) as info:
        open_plant(scenario.plant, scenario.joints, mode).close()
    message = str(info.value)
    assert "\n" not in message
    return message


def test_misspelt_input_names_the_field_and_close_candidates(tmp_path, plant_fmu_path):
    message = preflight_error(tmp_path, plant_fmu_path, inputs=["u[1]", "u2"])
    assert message == (f"{plant_fmu_path}: plant.inputs[1]: no variable 'u2'; close: u[2]")


@pytest.mark.parametrize(
    ("plant", "expected"),
    [
        ({"inputs": ["u[1]", "q[2]"]}, "plant.inputs[1]: 'q[2]' has causality output, needs input"),
        ({"positions": ["q[1]", "m1"]}, "plant.positions[1]: 'm1' has causality parameter"),
        ({"parameters": {"u[1]": 1.0}}, "plant.parameters.u[1]: 'u[1]' has causality input"),
        ({"velocities": ["qd[1]", "qdot[2]"]}, "give plant.velocity_estimator"),
        ({"torques": ["tau[1]", "energy2"]}, "plant.torques[1]: no variable 'energy2'"),
    ],
)
def test_preflight_rejects_wrong_mappings(tmp_path, plant_fmu_path, plant, expected):
    assert expected in preflight_error(tmp_path, plant_fmu_path, **plant)


def test_continuous_mode_refuses_a_co_simulation_only_fmu(tmp_path, plant_fmu_path):
    cs_only = tmp_path / "cs_only.fmu"
    with zipfile.ZipFile(plant_fmu_path) as src, zipfile.ZipFile(cs_only, "w") as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == "modelDescription.xml":
                text = data.decode()
                start = text.index("<ModelExchange")
                end = text.index("</ModelExchange>") + len("</ModelExchange>")
                data = (text[:start] + text[end:]).encode()
            dst.writestr(item, data)
    message = preflight_error(tmp_path, cs_only)
    assert message == f"{cs_only}: has no model_exchange interface (offers: co_simulation)"


def test_missing_platform_binary_is_one_line(tmp_path, plant_fmu_path):
    stripped = tmp_path / "no_binary.fmu"
    with zipfile.ZipFile(plant_fmu_path) as src, zipfile.ZipFile(stripped, "w") as dst:
        for item in src.infolist():
            if not item.filename.startswith("binaries/"):
                dst.writestr(item, src.read(item))
    message = preflight_error(tmp_path, stripped)
    assert message.endswith(
        "no binary for linux64 (looked for binaries/linux64/TwoLinkArm.so; "
        "binaries in the FMU: none); it ships C sources: compile them with "
        "plant.compile_sources: true or simulate --compile-sources"
    )


def test_input_scale_reverses_the_command(tmp_path, plant_fmu_path):
    """A scale of -1 on both inputs with kappa = I is the plant kappa = -I, exactly."""
    doc = json.loads(PAPER.read_text())
    doc["plant"]["inputs"] = [{"name": "u[1]", "scale": -1.0}, {"name": "u[2]", "scale": -1.0}]
    scaled = tmp_path / "scaled.json"
    scaled.write_text(json.dumps(doc))
    args = ["--stop-time", "3", "--quiet"]
    assert main(["simulate", str(scaled), "--out", str(tmp_path / "a"), *args]) == 0
    neg = str(SCENARIOS / "paper_kappa_neg.json")
    assert main(["simulate", neg, "--out", str(tmp_path / "b"), *args]) == 0
    a = np.genfromtxt(tmp_path / "a" / "results.csv", delimiter=",", names=True)
    b = np.genfromtxt(tmp_path / "b" / "results.csv", delimiter=",", names=True)
    assert a["q1"] == pytest.approx(b["q1"], abs=1e-12)
    assert a["u2"] == pytest.approx(b["u2"], rel=1e-9, abs=1e-9)


def test_position_scale_converts_units(tmp_path, plant_fmu_path):
    """Positions read with scale 2 look twice as large to the controller."""
    scenario = load_scenario(
        write_scenario(tmp_path, plant_fmu_path, positions=[{"name": "q[1]", "scale": 2.0}, "q[2]"])
    )
    with open_plant(scenario.plant, 2, "continuous") as plant:
        y = plant.evaluate_outputs(0.0, plant.states())
        assert y[0] == pytest.approx(np.pi) and y[1] == pytest.approx(-np.pi / 2)


def test_inspect_prints_the_interface_and_a_usable_plant_block(tmp_path, capsys, plant_fmu_path):
    assert main(["inspect", str(plant_fmu_path)]) == 0
    out = capsys.readouterr().out
    assert "interfaces   model exchange, co-simulation" in out
    assert "states       4: q[1], q[2], qd[1], qd[2]" in out
    assert "kappa[2,1]" in out and "N.m" in out
    block = json.loads(out[out.index('{\n  "plant"') :])["plant"]
    assert block["inputs"] == ["u[1]", "u[2]"]
    assert block["positions"] == ["q[1]", "q[2]"]
    assert block["velocities"] == ["qd[1]", "qd[2]"]
    assert block["parameters"]["m1"] == 5.0
    # The block drops into a scenario as it is.
    scenario = load_scenario(write_scenario(tmp_path, block.pop("fmu"), **block))
    assert [s.name for s in scenario.plant.inputs] == ["u[1]", "u[2]"]


def test_inspect_a_missing_file_exits_2(tmp_path, capsys):
    assert main(["inspect", str(tmp_path / "none.fmu")]) == 2
    assert capsys.readouterr().err.strip().endswith("none.fmu: no such FMU file")
