"""``validate`` runs the run's own FMU preflight and prints the same line as ``simulate``."""

import json

import pytest
from helpers.fault_runs import fault_scenario

from fmu_ctrl.cli.main import main


def edited(path, **plant):
    doc = json.loads(path.read_text())
    doc["plant"].update(plant)
    path.write_text(json.dumps(doc))
    return path


@pytest.mark.parametrize(
    ("plant", "simulation", "line"),
    [
        pytest.param({"inputs": ["u[1]", "uu[2]"]}, {},
                     "plant.inputs[1]: no variable 'uu[2]'; close: u[2], u[1]",
                     id="misspelt-input"),
        pytest.param({"velocities": ["w[1]", "w[2]"]}, {},
                     "plant.velocities[0]: no variable 'w[1]'", id="no-velocity-output"),
        pytest.param({"kappa": [[1.0, 0.0], [0.0, 1.0]]}, {},
                     "plant.kappa: the FMU has no parameter 'kappa[1,1]'", id="no-kappa"),
        pytest.param({"inputs": ["q[1]", "q[2]"]}, {},
                     "plant.inputs[0]: 'q[1]' has causality output, needs input", id="causality"),
        pytest.param({"interface": "co_simulation"}, {"mode": "sampled", "period": 0.001},
                     "has no co_simulation interface (offers: model_exchange)", id="interface"),
    ],
)  # fmt: skip
def test_validate_refuses_what_simulate_would_with_the_same_line(
    tmp_path, fault_fmu, capsys, monkeypatch, plant, simulation, line
):
    fmu = fault_fmu("none")
    scenario = edited(fault_scenario(tmp_path, fmu, **simulation), **plant)
    # validate must not extract or load anything: make any attempt fail loudly.
    monkeypatch.setattr("fmu_ctrl.fmu.plant_base.extract", lambda *a, **k: pytest.fail("extracted"))
    assert main(["validate", str(scenario)]) == 2
    from_validate = capsys.readouterr().err
    assert from_validate.startswith(f"fmu-ctrl: error: {fmu}: {line}"), from_validate
    assert from_validate.count("\n") == 1
    monkeypatch.undo()
    assert main(["simulate", str(scenario), "--quiet", "--no-isolate"]) == 2
    assert capsys.readouterr().err == from_validate
