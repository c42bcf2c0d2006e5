"""FMPy's simulate_ssp runs loop.ssp to the q(t) of ``fmu-ctrl simulate`` with the one-sample
delay, given the SSP's parameter sets as its parameter_set and the period as its step size.

Facts of FMPy 0.3.32's simulate_ssp this relies on (fmpy/ssp/simulation.py): it ignores the
SSD's parameter bindings (only ``parameter_set``, names ``component.variable``, is applied) and
any transformation on a connection (the export writes none: the scales are the controller
FMU's parameters); it steps every FMU and then copies the connections, and labels each row
with its step's start time (row k holds the values at t_(k+1)); every connector starts at 0,
so the controller's first sample reads q = 0 (this loop starts at rest at q = 0, where that is
the plant's output too); a Boolean is set as ``value != 0.0`` (the text "false" would read as
true: the parameter set below carries numbers).
"""

import zipfile

import numpy as np
import pytest
from fmpy.ssp.simulation import simulate_ssp
from fmpy.ssp.ssd import Parameter, ParameterSet, read_ssv
from helpers.scaled_loop import (
    EVERY,
    PERIOD,
    STOP,
    loop_scenario,
    simulated_plant_q,
    with_default_controller,
)

from fmu_ctrl.cli.main import main

AT_REST = (0.0, 0.0)


def parameter_set(ssp) -> ParameterSet:
    """The SSP's two parameter sets as one of simulate_ssp: ``<component>.<name>``, numbers."""
    parameters = []
    for component in ("plant", "controller"):
        for p in read_ssv(str(ssp), f"resources/{component}.ssv").parameters:
            value = float(p.value == "true") if p.type == "Boolean" else p.value
            parameters.append(Parameter(name=f"{component}.{p.name}", type=p.type, value=value))
    return ParameterSet(name="loop", parameters=parameters)


def fmpy_q(ssp, parameters: ParameterSet | None) -> np.ndarray:
    """plant.q of simulate_ssp at t = m EVERY h, m >= 1 (rows shifted by one period)."""
    result = simulate_ssp(str(ssp), stop_time=STOP, step_size=PERIOD, parameter_set=parameters)
    rows = np.column_stack([result["plant.q[1]"], result["plant.q[2]"]])
    return rows[EVERY - 1 :: EVERY][: round(STOP / (EVERY * PERIOD))]


@pytest.fixture(scope="module")
def loop(tmp_path_factory):
    folder = tmp_path_factory.mktemp("ssp-fmpy")
    scenario = loop_scenario(folder, "scaled-at-rest", q0=AT_REST)
    ssp = folder / "loop.ssp"
    assert main(["export-ssp", str(scenario), "-o", str(ssp)]) == 0
    return folder, ssp, simulated_plant_q(folder, scenario)


def test_simulate_ssp_with_the_parameter_sets_gives_our_delayed_sampled_run(loop):
    """The SSP's controller FMU is one whose defaults differ (scales 1, gamma 0.5)."""
    folder, ssp, q_ours = loop
    swapped = with_default_controller(ssp, folder)
    q_fmpy = fmpy_q(swapped, parameter_set(ssp))
    assert len(q_fmpy) == len(q_ours) - 1
    assert np.max(np.abs(q_fmpy - q_ours[1:])) <= 1e-9
    assert np.max(np.abs(q_ours)) > 0.1  # the arm moved
    # Without the parameter set simulate_ssp runs the FMU's defaults: another loop.
    assert np.max(np.abs(fmpy_q(swapped, None) - q_ours[1:])) > 1e-3


def test_the_parameter_sets_name_their_components(loop):
    _, ssp, _ = loop
    with zipfile.ZipFile(ssp) as archive:
        assert "resources/controller.ssv" in archive.namelist()
    names = [read_ssv(str(ssp), f"resources/{c}.ssv").name for c in ("plant", "controller")]
    assert names == ["plant", "controller"]
