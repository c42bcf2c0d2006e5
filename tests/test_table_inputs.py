"""Table inputs: a spline reference read from a CSV file and a disturbance torque at the plant.

The must-shows: a table sampled from the paper's cosines reproduces the
sinusoid run within 1e-6 rad in continuous and sampled mode; the disturbance
reaches the FMU after the input scale (a test that fails if it is added before
the scale or not at all).
"""

import copy
import json
import math
from pathlib import Path

import numpy as np
import pytest
from conftest import PAPER, ROOT, SCENARIOS, run_cli
from scipy.interpolate import CubicSpline

from fmu_ctrl.controllers.disturbance import TableDisturbance
from fmu_ctrl.controllers.reference import TableReference
from fmu_ctrl.exceptions import InputError, ScenarioError
from fmu_ctrl.scenario.scenario import load_scenario, scenario_from_dict
from fmu_ctrl.sim.master import simulate

DATA = ROOT / "tests" / "data" / "table_inputs"
TABLE_SCENARIO = DATA / "paper_table.json"


def document(path: Path) -> dict:
    return json.loads(path.read_text())


def write_table(path: Path, header: str, rows: list[list[float]]) -> Path:
    lines = [header] + [",".join(repr(float(v)) for v in row) for row in rows]
    path.write_text("\n".join(lines) + "\n")
    return path


def test_the_hot_path_evaluates_scipys_spline():
    """evaluate_floats equals scipy's CubicSpline (not-a-knot) and its derivative to 1e-12."""
    rng = np.random.default_rng(23)
    times = np.cumsum(rng.uniform(0.01, 0.2, 40))
    samples = rng.normal(size=(40, 3))
    reference = TableReference(times=times, samples=samples)
    spline = CubicSpline(times, samples, axis=0, bc_type="not-a-knot")
    probes = np.concatenate([times, rng.uniform(times[0] - 0.1, times[-1] + 0.1, 500)])
    for t in probes.tolist():
        q_ref, qd_ref = reference.evaluate_floats(t)
        np.testing.assert_allclose(q_ref, spline(t), rtol=0, atol=1e-12)
        np.testing.assert_allclose(qd_ref, spline(t, 1), rtol=0, atol=1e-12)
        q, qd, qdd = reference.evaluate(t)
        np.testing.assert_allclose(qdd, spline(t, 2), rtol=0, atol=1e-12)
    assert reference.joints == 3
    np.testing.assert_array_equal(reference.samples[5], reference.evaluate_floats(times[5])[0])
    knots, c = reference.coefficients()
    assert c.shape == (4, 39, 3) and knots.shape == (40,)


def test_a_table_of_the_cosines_is_close_to_the_cosines():
    """Sampled every 10 ms, q_d within 3e-10 rad and qd_d within 2e-7 rad/s of the cosine."""
    reference = load_scenario(TABLE_SCENARIO).reference
    for t in np.linspace(0.0, 4.0, 4001).tolist():
        q_ref, qd_ref = reference.evaluate_floats(t)
        assert abs(q_ref[0] - math.cos(t)) < 3e-10 and abs(q_ref[1] + math.cos(t)) < 3e-10
        assert abs(qd_ref[0] + math.sin(t)) < 2e-7 and abs(qd_ref[1] - math.sin(t)) < 2e-7


def test_disturbance_is_linear_with_steps():
    """Straight lines between rows; a repeated time is a step, its second row from then on."""
    d = TableDisturbance(
        times=np.array([0.0, 1.0, 1.0, 3.0]), values=np.array([[0.0], [2.0], [5.0], [1.0]])
    )
    assert d.at(0.5) == [1.0]
    assert d.at(1.0 - 1e-12) == pytest.approx([2.0])
    assert d.at(1.0) == [5.0]
    assert d.at(2.0) == [3.0]
    assert d.at(-1.0) == [0.0] and d.at(10.0) == [1.0]


def paper_sinusoid(**simulation: object) -> dict:
    doc = document(TABLE_SCENARIO)
    doc["reference"] = document(PAPER)["reference"]
    doc["simulation"].update(simulation)
    return doc


def table_twin(doc: dict) -> dict:
    twin = copy.deepcopy(doc)
    twin["reference"] = {"type": "table", "file": str(DATA / "paper_cosines.csv")}
    return twin


def max_position_gap(a, b) -> float:
    assert a.status == "ok" and b.status == "ok"
    np.testing.assert_array_equal(a.data["time"], b.data["time"])
    return max(float(np.max(np.abs(a.data[n] - b.data[n]))) for n in ("q[1]", "q[2]"))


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


def disturbed(tmp_path: Path, mode: str, interface: str | None = None) -> dict:
    """The paper's arm with input scales 2 and 0.5 and a ramp-and-step disturbance, 1 s."""
    doc = paper_sinusoid(stop_time=1.0, rtol=1e-8, atol=1e-10)
    if mode == "sampled":
        doc["simulation"] = {"mode": "sampled", "period": 0.001, "stop_time": 1.0,
                             "output_interval": 0.01}  # fmt: skip
    if interface:
        doc["plant"]["interface"] = interface
    doc["plant"]["inputs"] = [{"name": "u[1]", "scale": 2.0}, {"name": "u[2]", "scale": 0.5}]
    rows = [[0.0, 0.0, 1.0], [0.5, 3.0, 1.0], [0.5, -2.0, 4.0], [1.0, -1.0, 4.0]]
    write_table(tmp_path / "tau.csv", "time,tau_d[1],tau_d[2]", rows)
    doc["disturbance"] = {"type": "table", "file": "tau.csv"}
    return doc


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


@pytest.mark.parametrize("base", ["deployed.json", "unknown_direction_deployed.json", None])
def test_the_c_controller_evaluates_the_table_as_python_does(base):
    """The C spline (npid_table.c) against TableReference, through whole runs: sampled at
    every sample (the Nussbaum PID's and the sign-switching PID's samplers, the layer on)
    and continuous (the compiled law); q_d, qd_d, q and u equal to 1e-12."""
    if base is None:
        doc = document(TABLE_SCENARIO)
        doc["reference"]["file"] = str(DATA / "paper_cosines.csv")
        doc["simulation"]["stop_time"] = 2.0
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


def test_compiled_is_refused_with_a_disturbance(tmp_path):
    """controller_implementation "compiled" with a disturbance: one line, an InputError."""
    doc = disturbed(tmp_path, "sampled")
    doc["simulation"]["controller_implementation"] = "compiled"
    with pytest.raises(InputError, match="'compiled' has no disturbance table"):
        simulate(scenario_from_dict(doc, base_dir=tmp_path))


COSINE_ROWS = [[0.01 * k, math.cos(0.01 * k), -math.cos(0.01 * k)] for k in range(401)]


def bad_table(tmp_path: Path, case: str) -> tuple[dict, str]:
    """A scenario whose table has one problem, and the message expected (its end)."""
    header, rows = "time,q_d[1],q_d[2]", [list(r) for r in COSINE_ROWS]
    doc = document(TABLE_SCENARIO)
    doc["reference"]["file"] = "ref.csv"
    expected = {
        "decreasing": "ref.csv: time 0.1 (row 12) follows 0.1: times must increase",
        "missing column": "ref.csv: column q_d[1] is missing",
        "unknown column": "ref.csv: unknown column 'qd[2]' (expected q_d[1], ...)",
        "nan": "ref.csv: line 6, q_d[2]: nan is not a finite number",
        "few rows": "ref.csv: has 3 rows, at least 4 are needed",
        "short": "ref.csv: covers 0 to 4 s, the run 0 to 5 s (simulation.stop_time)",
        "text": "ref.csv: line 3, q_d[1]: 'one' is not a number",
        "missing file": "ref.csv: no such file",
    }[case]
    if case == "decreasing":
        rows[11][0] = rows[10][0]
    elif case == "missing column":
        header = "time,q_d[2],q_d[3]"
    elif case == "unknown column":
        header = "time,q_d[1],qd[2]"
    elif case == "few rows":
        rows = rows[:3]
    elif case == "short":
        doc["simulation"]["stop_time"] = 5.0
    if case != "missing file":
        write_table(tmp_path / "ref.csv", header, rows)
    text = (tmp_path / "ref.csv").read_text() if case != "missing file" else ""
    if case == "nan":
        lines = text.splitlines()
        lines[5] = lines[5].rsplit(",", 1)[0] + ",nan"
        (tmp_path / "ref.csv").write_text("\n".join(lines) + "\n")
    if case == "text":
        lines = text.splitlines()
        lines[2] = "0.01,one,-1.0"
        (tmp_path / "ref.csv").write_text("\n".join(lines) + "\n")
    return doc, f"reference.file: {expected}"


@pytest.mark.parametrize(
    "case",
    ["decreasing", "missing column", "unknown column", "nan", "few rows", "short", "text",
     "missing file"],
)  # fmt: skip
def test_bad_reference_tables_are_one_line_errors(tmp_path, case):
    doc, expected = bad_table(tmp_path, case)
    with pytest.raises(ScenarioError) as caught:
        scenario_from_dict(doc, base_dir=tmp_path)
    assert str(caught.value) == f"<dict>: {expected}"


def test_a_disturbance_of_another_joint_count_is_refused(tmp_path):
    doc = disturbed(tmp_path, "continuous")
    write_table(tmp_path / "tau.csv", "time,tau_d[1]", [[0.0, 1.0], [1.0, 1.0]])
    with pytest.raises(ScenarioError, match=r"disturbance.file: tau.csv: has 1 tau_d columns, "
                                            r"the reference has 2 joints"):  # fmt: skip
        scenario_from_dict(doc, base_dir=tmp_path)


def test_a_disturbance_time_three_times_is_refused(tmp_path):
    doc = disturbed(tmp_path, "continuous")
    rows = [[0.0, 0.0, 0.0], [0.5, 1.0, 1.0], [0.5, 2.0, 2.0], [0.5, 3.0, 3.0], [1.0, 0.0, 0.0]]
    write_table(tmp_path / "tau.csv", "time,tau_d[1],tau_d[2]", rows)
    with pytest.raises(ScenarioError, match="time 0.5 appears more than twice"):
        scenario_from_dict(doc, base_dir=tmp_path)


@pytest.mark.parametrize(
    ("change", "field", "reason"),
    [
        ({"joints": [{"amplitude": 1.0, "angular_frequency": 1.0}]}, "reference.joints",
         "is for a sinusoid"),
        ({"type": "sinusoid"}, "reference.joints", "required key is missing"),
        ({"file": None}, "reference.file", "required key is missing"),
    ],
)  # fmt: skip
def test_table_and_sinusoid_keys_do_not_mix(change, field, reason):
    doc = document(TABLE_SCENARIO)
    doc["reference"].update(change)
    doc["reference"] = {k: v for k, v in doc["reference"].items() if v is not None}
    with pytest.raises(ScenarioError, match=f"{field}: {reason}"):
        scenario_from_dict(doc, base_dir=DATA)


def test_computed_torque_is_refused_with_a_table():
    doc = document(TABLE_SCENARIO)
    doc["controller"] = {"type": "computed_torque", "kp": 25.0, "kd": 10.0}
    with pytest.raises(ScenarioError, match="controller.type: computed_torque takes qdd_d"):
        scenario_from_dict(doc, base_dir=DATA)


def test_validate_names_the_file_and_field_exit_2(tmp_path):
    """The command line: one line, exit status 2, no traceback."""
    doc, expected = bad_table(tmp_path, "nan")
    path = tmp_path / "mine.json"
    path.write_text(json.dumps(doc))
    done = run_cli("validate", path)
    assert done.returncode == 2
    assert done.stderr.strip().splitlines() == [f"fmu-ctrl: error: {path}: {expected}"]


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
