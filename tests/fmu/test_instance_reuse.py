"""Plant FMU instances kept between runs and reset (fmu_ctrl/fmu/warm.py): the cold run's results.

In one process, as a sweep worker runs them: each scenario simulated inside
``reusing_instances`` must give the same rows, bit for bit, as the same scenario
simulated cold, whichever way the kept instance was renewed; a reset that does
not reset is detected and replaced by a fresh instance.
"""

import json

import numpy as np
import pytest
from helpers import PAPER, SCENARIOS

from fmu_ctrl.fmu.warm import REINSTANTIATE, RESET, InstancePool, reusing_instances
from fmu_ctrl.scenario.scenario import scenario_from_dict
from fmu_ctrl.sim.master import simulate

#: The built-in arm's variants: the last one diverges.
KAPPAS = ([[-1.0, 0.0], [0.0, -1.0]], [[1.5, 0.2], [0.0, 0.7]], [[-40.0, 0.0], [0.0, -40.0]])
GAMMAS = (0.5, 1.0, 3.0)  # a plant without kappa: the controller varies


def variants(document: dict, stop_time: float, kappa: bool = True) -> list:
    """The scenario under each of KAPPAS (or GAMMAS), `stop_time` long."""
    scenarios = []
    for value in KAPPAS if kappa else GAMMAS:
        changed = json.loads(json.dumps(document))
        if kappa:
            changed["plant"]["kappa"] = value
        else:
            changed["controller"]["gamma"] = value
        changed["simulation"]["stop_time"] = stop_time
        changed["output"] = {"csv": False, "summary": False, "figures": False}
        scenarios.append(scenario_from_dict(changed))
    return scenarios


def same_results(warm, cold) -> None:
    """Rows bit-identical (NaN where NaN), same status, message and end time."""
    assert (warm.status, warm.message, warm.end_time) == (cold.status, cold.message, cold.end_time)
    assert warm.data.dtype == cold.data.dtype
    for name in cold.data.dtype.names:
        assert np.array_equal(warm.data[name], cold.data[name], equal_nan=True), name


def warm_and_cold(scenarios: list, pool: InstancePool) -> None:
    """Simulate each scenario twice in the pool (so every run but the first reuses), and cold."""
    for scenario in scenarios * 2:
        with reusing_instances(pool):
            warm = simulate(scenario)
        same_results(warm, simulate(scenario))


@pytest.mark.parametrize("scenario", ["deployed.json", "paper.json"], ids=["cs", "me"])
def test_the_builtin_arm_is_reset_and_gives_the_cold_rows(scenario):
    document = json.loads((SCENARIOS / scenario).read_text())
    pool = InstancePool()
    try:
        warm_and_cold(variants(document, 0.4), pool)
    finally:
        pool.close()
    # Every run ended with a reset that checked out (the diverging ones too).
    assert pool.renewals == {RESET: 6, REINSTANTIATE: 0, "cold": 0}


@pytest.mark.parametrize("interface", ["me", "cs"])
def test_a_reset_that_resets_nothing_is_replaced_by_a_fresh_instance(fault_fmu, interface):
    # The fault plant's fmi2Reset returns fmi2OK and does nothing: its inputs keep the
    # last command, so the start after "reset" differs from a fresh instance's.
    document = json.loads(PAPER.read_text())
    document["plant"] = {"fmu": str(fault_fmu("none", interface))}
    if interface == "cs":
        document["simulation"].update(mode="sampled", period=0.001)
    pool = InstancePool()
    try:
        warm_and_cold(variants(document, 0.3, kappa=False), pool)
    finally:
        pool.close()
    assert pool.renewals == {RESET: 0, REINSTANTIATE: 6, "cold": 0}


def test_a_failed_run_keeps_nothing(fault_fmu):
    document = json.loads(PAPER.read_text())
    document["plant"] = {"fmu": str(fault_fmu("derivative_error"))}
    document["simulation"]["stop_time"] = 2.0
    scenario = scenario_from_dict(document)
    pool = InstancePool()
    with reusing_instances(pool):
        first = simulate(scenario)
        second = simulate(scenario)
    assert first.status == "failed" and "fmi2GetDerivatives" in first.message
    same_results(second, first)
    assert pool.renewals == {RESET: 0, REINSTANTIATE: 0, "cold": 0}
    assert len(pool) == 0  # its instance, library and folder released as in a cold run
