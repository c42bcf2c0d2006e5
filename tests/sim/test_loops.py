"""The one registry of loops (``fmu_ctrl.sim.loops``): every mode and implementation, one choice."""

import dataclasses

import pytest
from helpers import PAPER

from fmu_ctrl.exceptions import InputError
from fmu_ctrl.scenario.scenario import load_scenario
from fmu_ctrl.sim import loops


def with_simulation(scenario, **changes):
    return dataclasses.replace(
        scenario, simulation=dataclasses.replace(scenario.simulation, **changes)
    )


def test_every_mode_has_a_python_and_a_compiled_loop():
    modes = {"continuous", "sampled"}
    assert set(loops.LOOPS) == {(m, i) for m in modes for i in (loops.PYTHON, loops.COMPILED)}


@pytest.mark.parametrize("mode", ["continuous", "sampled"])
def test_the_loop_is_the_registry_entry_of_mode_and_implementation(mode, monkeypatch):
    scenario = with_simulation(load_scenario(PAPER), mode=mode, period=0.01)
    monkeypatch.setattr(loops, "compiler_available", lambda: True)
    assert loops.loop_for(scenario) is loops.LOOPS[(mode, loops.COMPILED)]
    python = with_simulation(scenario, controller_implementation="python")
    assert loops.loop_for(python) is loops.LOOPS[(mode, loops.PYTHON)]


def test_a_python_only_feature_is_python_under_auto_and_an_error_under_compiled(monkeypatch):
    monkeypatch.setattr(loops, "compiler_available", lambda: True)
    noisy = load_scenario(PAPER, overrides={
        "simulation.mode": "sampled", "simulation.period": 0.01,
        "plant.measurement_noise": {"std": 0.001, "seed": 1},
    })  # fmt: skip
    assert loops.implementation(noisy) == loops.PYTHON
    with pytest.raises(InputError, match="'compiled' has no measurement noise"):
        loops.implementation(with_simulation(noisy, controller_implementation="compiled"))


def test_each_modes_loop_modules_are_real_modules() -> None:
    """The names an isolation child imports before its stall clock starts resolve."""
    import importlib.util

    assert set(loops.LOOP_MODULES) == {mode for mode, _ in loops.LOOPS}
    for names in loops.LOOP_MODULES.values():
        assert all(importlib.util.find_spec(name) is not None for name in names)
