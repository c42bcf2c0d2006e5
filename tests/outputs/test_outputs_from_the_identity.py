"""The outputs are written from the result and the scenario alone: the FMU is not opened again.

What the figures and summary.json need of the plant (the interface it drove,
the declared unit of its inputs) travels in the result's
:class:`~fmu_ctrl.fmu.identity.FmuIdentity`, resolved once before the run.
"""

import dataclasses
import json
from pathlib import Path

import pytest
from helpers import PAPER

import fmu_ctrl
from fmu_ctrl.exceptions import FmuError
from fmu_ctrl.fmu import archive, preflight
from fmu_ctrl.fmu.identity import FmuIdentity
from fmu_ctrl.outputs.summary import summary_document
from fmu_ctrl.outputs.write import run_labels
from fmu_ctrl.scenario.scenario import Signal

SHORT = {"simulation.stop_time": 0.05, "output.figures": False}


@pytest.fixture(scope="module")
def short_run() -> tuple[fmu_ctrl.SimulationResult, fmu_ctrl.Scenario]:
    scenario = fmu_ctrl.load_scenario(PAPER, overrides=SHORT)
    return fmu_ctrl.simulate(scenario), scenario


def no_fmu_reading(monkeypatch: pytest.MonkeyPatch) -> None:
    """Make every way of reading an FMU file fail, as for an FMU gone after the run."""

    def refuse(*args: object, **kwargs: object) -> None:
        raise FmuError("the FMU was opened again after the run")

    monkeypatch.setattr(preflight, "read_model_description", refuse)
    monkeypatch.setattr(preflight, "check_fmu_archive", refuse)
    monkeypatch.setattr(archive, "check_fmu_archive", refuse)


def test_the_figures_unit_and_the_interface_need_no_fmu(short_run, monkeypatch):
    result, scenario = short_run
    no_fmu_reading(monkeypatch)
    assert run_labels(result, scenario)["command_unit"] == "N.m"  # the arm declares u in N.m
    assert summary_document(result, scenario)["simulation"]["interface"] == "model_exchange"


def test_a_run_whose_child_died_still_names_its_interface(short_run, monkeypatch):
    """No interface recorded (the child died before it said): the identity's offer decides."""
    result, scenario = short_run
    sampled = dataclasses.replace(
        scenario, simulation=dataclasses.replace(scenario.simulation, mode="sampled", period=0.01)
    )
    unrecorded = dataclasses.replace(result, fmu=result.fmu.with_interface(""))
    no_fmu_reading(monkeypatch)
    assert summary_document(unrecorded, sampled)["simulation"]["interface"] == "model_exchange"
    only_cs = dataclasses.replace(unrecorded.fmu, offered=("co_simulation",))
    cs = dataclasses.replace(unrecorded, fmu=only_cs)
    assert summary_document(cs, sampled)["simulation"]["interface"] == "co_simulation"


def test_the_identity_crosses_the_isolation_pipe_as_json(short_run):
    identity = short_run[0].fmu
    assert identity.offered == ("model_exchange", "co_simulation")
    assert FmuIdentity.from_plain(json.loads(json.dumps(identity.plain()))) == identity
    broken = identity.plain() | {"input_units": [["u[1]"]]}
    with pytest.raises(ValueError, match="input units"):
        FmuIdentity.from_plain(broken)


def test_the_identity_carries_the_fmi_version_and_the_torque_inputs(short_run):
    identity = short_run[0].fmu
    assert identity.fmi_version == "2.0"
    assert identity.torque_inputs == ("u[1]", "u[2]")  # N.m with a BaseUnit: torques


def test_a_torque_input_is_labelled_a_joint_torque_whatever_its_scale():
    """u is the joint torque in N.m a torque input's mapping makes it (kN.m, a gear, a sign)."""
    torque = FmuIdentity("a.fmu", "A", "{g}", "ab", input_units=(("tau", "kN.m"), ("v", "V")),
                         torque_inputs=("tau",))  # fmt: skip
    assert torque.command_unit([Signal("tau", 1e-3)]) == "N.m"
    assert torque.command_unit([Signal("tau", -0.01)]) == "N.m"
    assert torque.command_unit([Signal("v", 0.5)]) == "0.5 V"  # not a torque: unit and scale
    assert torque.command_unit([Signal("tau", 1e-3), Signal("v", 1.0)]) == "N.m, V"


def test_write_outputs_takes_a_plain_folder(short_run, tmp_path: Path):
    """The documented example: ``write_outputs(result, scenario, "some/folder")``."""
    result, scenario = short_run
    written = fmu_ctrl.write_outputs(result, scenario, str(tmp_path / "out"))
    assert {p.name for p in written} == {"results.csv", "summary.json"}
    assert json.loads((tmp_path / "out" / "summary.json").read_text())["status"] == "ok"
    again = fmu_ctrl.write_outputs(result, scenario, tmp_path / "out")  # a Path, lock released
    assert sorted(p.name for p in again) == sorted(p.name for p in written)


def test_simulate_takes_a_path_or_a_scenario():
    by_path = fmu_ctrl.simulate(str(PAPER), overrides=SHORT)
    by_scenario = fmu_ctrl.simulate(fmu_ctrl.load_scenario(PAPER, overrides=SHORT))
    assert by_path.status is by_scenario.status is fmu_ctrl.RunStatus.OK
    assert (by_path.data == by_scenario.data).all()
