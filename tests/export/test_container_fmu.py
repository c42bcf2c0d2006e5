"""export-container: plant and controller FMUs as one FMPy container FMU (Loop.fmu) that fmpy
validates and simulates to the q(t) of ``fmu-ctrl simulate`` with the one-sample delay, the
mapping's scales and the controller's parameters carried by the container, not by connections."""

import json
import zipfile

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu
from helpers import ROOT
from helpers.scaled_loop import EVERY, GAMMA, PERIOD, SCALES, STOP, loop_scenario, simulated_plant_q

from fmu_ctrl.cli.main import main

OUTPUTS = ["plant.q[1]", "plant.q[2]"]


def container_q(fmu, **start_values) -> np.ndarray:
    """plant.q of FMPy's simulate_fmu of the container, every EVERY periods from t = 0."""
    result = simulate_fmu(str(fmu), stop_time=STOP, step_size=PERIOD,
                          output_interval=EVERY * PERIOD, output=OUTPUTS,
                          start_values=start_values)  # fmt: skip
    return np.column_stack([result[name] for name in OUTPUTS])


@pytest.fixture(scope="module")
def loop(tmp_path_factory):
    folder = tmp_path_factory.mktemp("container")
    scenario = loop_scenario(folder, "scaled-loop")
    fmu = folder / "Loop.fmu"
    assert main(["export-container", str(scenario), "-o", str(fmu)]) == 0
    return folder, scenario, fmu, simulated_plant_q(folder, scenario)


def test_the_container_is_valid_and_carries_the_scenario(loop):
    _, _, fmu, _ = loop
    assert validate_fmu(str(fmu)) == []
    md = read_model_description(str(fmu))
    assert md.fmiVersion == "2.0" and md.coSimulation.modelIdentifier == "container_fmu"
    starts = {v.name: v.start for v in md.modelVariables}
    assert float(starts["controller.gamma"]) == GAMMA
    assert float(starts["controller.q_scale[2]"]) == SCALES["positions"]
    assert float(starts["controller.u_scale[1]"]) == SCALES["inputs"]
    assert starts["controller.external_reference"] == "false"
    assert float(starts["plant.q0[1]"]) == pytest.approx(np.pi / 2)
    assert float(md.defaultExperiment.stepSize) == PERIOD
    with zipfile.ZipFile(fmu) as archive:
        names = set(archive.namelist())
        config = json.loads(archive.read("resources/container.json"))
    assert {"binaries/linux64/container_fmu.so", "resources/plant/modelDescription.xml",
            "resources/controller/binaries/linux64/NussbaumPID.so"} <= names  # fmt: skip
    assert config["fixedStepSize"] == PERIOD and config["parallelDoStep"] is False
    assert len(config["connections"]) == 6  # q, qd in; u_plant out; per joint, no scale field


def test_fmpy_simulating_the_container_gives_our_delayed_sampled_run(loop):
    folder, scenario, fmu, q_ours = loop
    q_container = container_q(fmu)
    assert q_container.shape == q_ours.shape == (round(STOP / (EVERY * PERIOD)) + 1, 2)
    assert np.max(np.abs(q_container - q_ours)) <= 1e-9
    # Without the delay fmu-ctrl runs another loop: the comparison can tell them apart.
    q_undelayed = simulated_plant_q(folder, loop_scenario(folder, "undelayed", delay=False))
    assert np.max(np.abs(q_container - q_undelayed)) > 1e-4


def test_the_container_applies_parameters_that_differ_from_its_fmus_defaults(loop, tmp_path):
    """A container of the unscaled loop, given the scales and gamma as start values, is the
    scaled loop: the container sets them on its controller FMU (its defaults are 1 and 0.5)."""
    _, _, _, q_ours = loop
    default = loop_scenario(tmp_path, "default-loop", scaled=False)
    fmu = tmp_path / "DefaultLoop.fmu"
    assert main(["export-container", str(default), "-o", str(fmu)]) == 0
    bases = (("positions", "q"), ("velocities", "qd"), ("inputs", "u"))
    starts = {f"controller.{base}_scale[{i}]": SCALES[key] for i in (1, 2) for key, base in bases}
    q_set = container_q(fmu, **starts, **{"controller.gamma": GAMMA})
    assert np.max(np.abs(q_set - q_ours)) <= 1e-9
    assert np.max(np.abs(container_q(fmu) - q_ours)) > 1e-3  # the defaults are another loop


def test_the_container_is_the_same_bytes_each_time(loop, tmp_path):
    _, scenario, fmu, _ = loop
    again = tmp_path / "Loop.fmu"
    assert main(["export-container", str(scenario), "-o", str(again)]) == 0
    assert again.read_bytes() == fmu.read_bytes()


def test_a_plant_without_velocities_is_refused_in_one_line(tmp_path, capsys):
    doc = json.loads((ROOT / "scenarios" / "paper.json").read_text())
    doc["plant"] |= {"velocities": [], "velocity_estimator": {"type": "backward_difference"}}
    doc["simulation"] = {"mode": "sampled", "period": 1e-3, "stop_time": 1.0}
    path = tmp_path / "no-velocities.json"
    path.write_text(json.dumps(doc))
    assert main(["export-container", str(path), "-o", str(tmp_path / "x.fmu")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "plant.velocities" in err[0] and str(path) in err[0]
    assert not (tmp_path / "x.fmu").exists()


def test_the_sign_switching_pid_with_its_layer_runs_in_the_container(tmp_path):
    """unknown_direction_deployed.json (SignSwitchingPID.fmu, the layer on) at 1 kHz for 1 s."""
    doc = json.loads((ROOT / "scenarios" / "unknown_direction_deployed.json").read_text())
    doc["plant"]["interface"] = "co_simulation"
    doc["controller"]["deployment"].pop("gain_guard_margin", None)
    doc["controller"]["deployment"]["gain_bound"] = 2.0
    doc["simulation"] = {"mode": "sampled", "period": 1e-3, "stop_time": 1.0,
                         "output_interval": 1e-2, "one_sample_delay": True}  # fmt: skip
    doc["output"] = {"figures": False}
    scenario = tmp_path / "switching.json"
    scenario.write_text(json.dumps(doc))
    fmu = tmp_path / "Loop.fmu"
    assert main(["export-container", str(scenario), "-o", str(fmu)]) == 0
    assert validate_fmu(str(fmu)) == []
    with zipfile.ZipFile(fmu) as archive:
        assert "resources/controller/binaries/linux64/SignSwitchingPID.so" in archive.namelist()
    result = simulate_fmu(str(fmu), stop_time=1.0, step_size=1e-3, output_interval=1e-2,
                          output=OUTPUTS)  # fmt: skip
    q_container = np.column_stack([result[name] for name in OUTPUTS])
    q_ours = simulated_plant_q(tmp_path, scenario)
    assert np.max(np.abs(q_container - q_ours)) <= 1e-9
