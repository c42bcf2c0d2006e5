"""Table inputs: a spline reference read from a CSV file and a disturbance torque at the plant.

The must-shows: a table sampled from the paper's cosines reproduces the
sinusoid run within 1e-6 rad in continuous and sampled mode; the disturbance
reaches the FMU after the input scale (a test that fails if it is added before
the scale or not at all).
"""

import copy
import json
from pathlib import Path

import numpy as np
import pytest
from helpers import SCENARIOS, run_cli
from helpers.table_inputs import (
    TABLE_SCENARIO,
    TABLES,
    disturbed,
    document,
    max_position_gap,
    paper_sinusoid,
    table_twin,
)

from fmu_ctrl.exceptions import InputError
from fmu_ctrl.scenario.scenario import load_scenario, scenario_from_dict
from fmu_ctrl.sim.master import simulate

DATA = TABLES


def test_table_reproduces_the_sinusoid_run_continuous():
    """Continuous mode, 4 s, rtol 1e-10: the table run is the cosine run within 1e-6 rad."""
    sinusoid = simulate(scenario_from_dict(paper_sinusoid(controller_implementation="python")))
    table = simulate(load_scenario(TABLE_SCENARIO))  # auto: the C law when it builds
    assert max_position_gap(sinusoid, table) < 1e-6


def test_table_reproduces_the_sinusoid_run_sampled():
    """Sampled at 1 kHz with the deployment layer, 4 s: within 1e-6 rad (C controller or not)."""
    doc = document(SCENARIOS / "deployed.json")
    doc["simulation"]["stop_time"] = 4.0
    doc["output"] = {"directory": "unused", "figures": False}
    sinusoid = simulate(scenario_from_dict(doc))
    table = simulate(scenario_from_dict(table_twin(doc)))
    assert max_position_gap(sinusoid, table) < 1e-6


@pytest.mark.parametrize(
    ("mode", "interface"),
    [("continuous", None), ("sampled", "model_exchange"), ("sampled", "co_simulation")],
)
def test_disturbance_enters_after_the_input_scale(tmp_path, mode, interface):
    """The arm's applied torque is kappa (scale * u + tau_d(t)) at every row, kappa = I.

    Added before the scale it would be scale * (u + tau_d); left out, scale * u:
    either breaks the equality (tau_d reaches 3 N.m, the scales are 2 and 0.5).
    """
    doc = disturbed(tmp_path, mode, interface)
    scenario = scenario_from_dict(doc, base_dir=tmp_path)
    result = simulate(scenario)
    assert result.status == "ok"
    t = result.data["time"]
    tau_d = scenario.disturbance.values_at(t)
    # The row at the step itself is sampled just after it in continuous mode, at it in sampled.
    for i, scale in enumerate((2.0, 0.5)):
        u, tau = result.data[f"u[{i + 1}]"], result.data[f"tau[{i + 1}]"]
        np.testing.assert_allclose(tau, scale * u + tau_d[:, i], rtol=0, atol=1e-9)
        assert np.max(np.abs(tau - scale * u)) > 0.9  # the disturbance is there at all
    plain = copy.deepcopy(doc)
    del plain["disturbance"]
    undisturbed = simulate(scenario_from_dict(plain, base_dir=tmp_path))
    assert np.max(np.abs(undisturbed.data["q[1]"] - result.data["q[1]"])) > 1e-3


@pytest.mark.parametrize(
    "base", ["deployed.json", "unknown_direction_deployed.json", "known_sign", None]
)
def test_the_c_controller_evaluates_the_table_as_python_does(base):
    """The C spline (npid_table.c) against TableReference, through whole runs: sampled at
    every sample (the Nussbaum PID's, the sign-switching and known-sign PIDs' samplers)
    and continuous (the compiled law); q_d, qd_d, q and u equal to 1e-12."""
    if base is None:
        doc = document(TABLE_SCENARIO)
        doc["reference"]["file"] = str(DATA / "paper_cosines.csv")
        doc["simulation"]["stop_time"] = 2.0
    elif base == "known_sign":  # the known-sign PID's C sampler reads it too
        doc = table_twin(document(SCENARIOS / "paper.json"))
        doc["controller"] = {"type": "known_sign_pid", "gamma": 0.8, "gain": 40.0}
        doc["simulation"] = {"mode": "sampled", "period": 1e-3, "stop_time": 1.0,
                             "output_interval": 1e-3}  # fmt: skip
        doc["output"] = {"directory": "unused", "figures": False}
    else:
        doc = table_twin(document(SCENARIOS / base))
        doc["simulation"].update(stop_time=1.0, output_interval=doc["simulation"]["period"])
        doc["output"] = {"directory": "unused", "figures": False}
    runs = {}
    for implementation in ("python", "compiled"):
        doc["simulation"]["controller_implementation"] = implementation
        runs[implementation] = simulate(scenario_from_dict(doc))
    python, compiled = runs["python"], runs["compiled"]
    assert compiled.controller_implementation == "compiled" and compiled.status == "ok"
    for name in ("q_d[1]", "q_d[2]", "qd_d[1]", "qd_d[2]", "q[1]", "q[2]", "u[1]", "u[2]"):
        np.testing.assert_allclose(compiled.data[name], python.data[name], rtol=0, atol=1e-12)
    assert np.ptp(python.data["qd_d[1]"]) > 0.5  # the reference moved


def test_the_user_example_runs(tmp_path):
    """scenarios/table_reference.json, shortened: it validates and runs ok from the CLI."""
    out = tmp_path / "out"
    done = run_cli(
        "simulate", SCENARIOS / "table_reference.json", "--out", out, "--quiet",
        "--set", "simulation.stop_time=2.0", "--set", "output.figures=false",
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "ok"


def test_the_controller_fmu_takes_a_table_reference_through_its_external_inputs(tmp_path):
    """export-controller of a table scenario: external_reference on, the cosines 0; fed the
    spline's q_d, qd_d at each sample, the FMU's u is the Python controller's to 1e-12."""
    from fmpy import read_model_description, simulate_fmu

    from fmu_ctrl.export.controller_fmu import export_controller
    from fmu_ctrl.fmu.plant import open_plant
    from fmu_ctrl.sim.master import build_controller

    h, steps = 2e-4, 300
    doc = document(TABLE_SCENARIO)
    doc["reference"]["file"] = str(DATA / "paper_cosines.csv")
    doc["plant"]["interface"] = "co_simulation"
    doc["simulation"] = {"mode": "sampled", "period": h, "stop_time": steps * h,
                         "output_interval": h}  # fmt: skip
    scenario = scenario_from_dict(doc)
    fmu = export_controller(scenario, tmp_path / "NussbaumPID.fmu")
    starts = {v.name: v.start for v in read_model_description(str(fmu)).modelVariables}
    assert starts["external_reference"] == "true" and float(starts["amplitude[1]"]) == 0.0
    controller, n = build_controller(scenario), scenario.joints
    xi = controller.initial_state().tolist()
    columns = [("time", float)] + [(f"{s}[{i}]", float) for s in
                                   ("q", "qd", "q_d_external", "qd_d_external")
                                   for i in range(1, n + 1)]  # fmt: skip
    signals, commands = np.zeros(steps, dtype=columns), []
    with open_plant(scenario.plant, n, "sampled") as plant:
        for k in range(steps):
            t = k * h
            measured = plant.read_outputs()
            q_ref, qd_ref = scenario.reference.evaluate_floats(t)
            values = measured[:n] + measured[n : 2 * n] + q_ref + qd_ref
            signals[k] = (t, *values)
            u, dxi = controller.evaluate(xi, measured[:n], measured[n : 2 * n], q_ref, qd_ref)
            commands.append(u)
            xi = [a + h * b for a, b in zip(xi, dxi, strict=True)]
            plant.set_inputs(u)
            plant.do_step(t, h)
    result = simulate_fmu(str(fmu), start_time=0.0, stop_time=steps * h, output_interval=h,
                          input=signals, output=[f"u[{i}]" for i in range(1, n + 1)])  # fmt: skip
    u = np.column_stack([result[f"u[{i}]"] for i in range(1, n + 1)])
    np.testing.assert_allclose(u[1:], np.array(commands), rtol=0, atol=1e-12)
    assert np.max(np.abs(commands)) > 1e-3


def test_export_ssp_refuses_a_table_input():
    """The SSP would leave q_d_external at 0: one line instead of a wrong loop."""
    from fmu_ctrl.export.ssp import export_ssp

    with pytest.raises(InputError, match="reference.file: export-ssp has no source"):
        export_ssp(load_scenario(SCENARIOS / "table_reference.json"), Path("unused.ssp"))


def test_a_sweep_resolves_the_table_beside_its_base_scenario(tmp_path):
    """The base's relative table file is found from the sweep's runs (which have no folder)."""
    sweep = {
        "name": "table_sweep",
        "base": str(TABLE_SCENARIO),
        "set": {"simulation": {"stop_time": 0.2, "rtol": 1e-6, "atol": 1e-8}},
        "axes": [{"path": "controller.gamma", "values": [0.5, 1.0]}],
    }
    path = tmp_path / "sweep.json"
    path.write_text(json.dumps(sweep))
    done = run_cli("sweep", path, "--out", tmp_path / "out", "--workers", 1, "--quiet")
    assert done.returncode == 0, done.stderr
    rows = (tmp_path / "out" / "runs.csv").read_text().splitlines()
    assert len(rows) == 3 and all(",ok," in row for row in rows[1:])
