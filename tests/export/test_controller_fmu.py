"""The exported controller FMU: fmpy validate, fmpy's simulate_fmu against the Python controller,
GUID and calling-sequence checks."""

import ctypes
import json
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu
from helpers import ROOT
from helpers.controller_runs import STEPS, H, input_signals, python_run, sampled

from fmu_ctrl.analysis.deployment_setup import deployed_controller
from fmu_ctrl.builtin.build import c_compiler, fmi_headers
from fmu_ctrl.cli.main import main
from fmu_ctrl.export.controller_fmu import export_controller
from fmu_ctrl.fmu.plant import open_plant
from fmu_ctrl.scenario.scenario import load_scenario
from fmu_ctrl.sim.master import build_controller


@pytest.fixture(scope="module", params=["paper.json", "three_link.json"])
def exported(request, tmp_path_factory):
    folder = tmp_path_factory.mktemp("controller_fmu")
    scenario = load_scenario(sampled(folder, request.param))
    fmu = export_controller(scenario, folder / "NussbaumPID.fmu")
    return scenario, fmu, python_run(scenario)


def test_export_command_writes_a_valid_fmu_with_its_sources(tmp_path):
    out = tmp_path / "out" / "NussbaumPID.fmu"
    assert main(["export-controller", str(sampled(tmp_path)), "-o", str(out)]) == 0
    assert validate_fmu(str(out)) == []

    names = set(zipfile.ZipFile(out).namelist())
    assert "binaries/linux64/NussbaumPID.so" in names
    assert {"sources/nussbaum_pid.c", "sources/fmi2_controller.c",
            "sources/controller_description.c"} <= names  # fmt: skip
    md = read_model_description(str(out))
    starts = {v.name: v.start for v in md.modelVariables}
    assert float(starts["gamma"]) == 0.5 and float(starts["period"]) == H
    assert float(starts["rbf_centre[1]"]) == -12.5 and float(starts["rbf_centre[20]"]) == 12.5


@pytest.mark.parametrize("external", [False, True])
def test_simulate_fmu_with_an_input_file_gives_the_python_command(exported, external):
    """fmpy samples the inputs at t_k, steps, records u at t_(k+1): u_k of the Python run."""
    scenario, fmu, run = exported
    n = scenario.joints
    names = ("q", "qd", "q_d_external", "qd_d_external") if external else ("q", "qd")
    result = simulate_fmu(
        str(fmu), start_time=0.0, stop_time=STEPS * H, output_interval=H,
        input=input_signals(run, names),
        start_values={"external_reference": True} if external else {},
        output=[f"u[{i}]" for i in range(1, n + 1)] + ["zeta"],
    )  # fmt: skip
    assert len(result) == STEPS + 1
    u = np.column_stack([result[f"u[{i}]"] for i in range(1, n + 1)])
    assert np.all(u[0] == 0.0)  # nothing sampled yet
    np.testing.assert_allclose(u[1:], run["u"], rtol=0, atol=1e-12)
    assert np.max(np.abs(run["u"])) > 1e-3 and result["zeta"][-1] != 0.0


def instance(fmu: Path, tmp_path: Path, guid: str | None = None) -> FMU2Slave:
    md = read_model_description(str(fmu))
    slave = FMU2Slave(guid=guid or md.guid, unzipDirectory=extract(str(fmu), tmp_path / "x"),
                      modelIdentifier="NussbaumPID", instanceName="c")  # fmt: skip
    return slave


def test_wrong_guid_is_refused(exported, tmp_path):
    slave = instance(exported[1], tmp_path, guid="{00000000-0000-0000-0000-000000000001}")
    with pytest.raises(Exception, match="instantiate"):
        slave.instantiate()


def test_the_controller_fmu_offers_no_fmu_state(exported, tmp_path, capsys):
    """It shares the plant's glue, whose FMU state it must not claim (its data holds pointers)."""
    md = read_model_description(str(exported[1]))
    assert not md.coSimulation.canGetAndSetFMUstate and not md.coSimulation.canSerializeFMUstate
    slave = instance(exported[1], tmp_path)
    slave.instantiate()
    with pytest.raises(Exception, match="fmi2GetFMUstate"):
        slave.getFMUstate()
    assert 'not supported (canGetAndSetFMUstate="false"' in capsys.readouterr().out
    slave.freeInstance()


def test_calling_sequence_and_step_size_are_checked(exported, tmp_path):
    scenario, fmu, _ = exported
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    slave = instance(fmu, tmp_path)
    slave.instantiate()
    with pytest.raises(Exception, match="fmi2DoStep"):
        slave.doStep(0.0, H)  # before initialization
    slave.reset()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    with pytest.raises(Exception, match="fmi2SetReal"):
        slave.setReal([vr["gamma"]], [1.0])  # a fixed parameter after initialization
    slave.reset()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    with pytest.raises(Exception, match="fmi2DoStep"):
        slave.doStep(0.0, 2 * H)  # not the period
    slave.reset()
    slave.setInteger([vr["nussbaum"]], [9])
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    with pytest.raises(Exception, match="fmi2ExitInitializationMode"):
        slave.exitInitializationMode()
    slave.freeInstance()


def test_the_sources_in_the_fmu_build_a_working_binary_on_their_own(exported, tmp_path):
    """sources/ is complete: compiled alone, it exports the FMI functions with the same GUID."""
    _, fmu, _ = exported
    with zipfile.ZipFile(fmu) as archive:
        sources = [n for n in archive.namelist() if n.startswith("sources/")]
        archive.extractall(tmp_path, sources)
    library = tmp_path / "rebuilt.so"
    c_files = sorted(str(p) for p in (tmp_path / "sources").glob("*.c"))
    command = [*c_compiler(), "-std=c99", "-shared", "-fPIC", "-I", str(fmi_headers()),
               "-I", str(tmp_path / "sources"), *c_files, "-o", str(library), "-lm"]  # fmt: skip
    subprocess.run(command, check=True, capture_output=True)
    rebuilt = ctypes.CDLL(str(library))
    rebuilt.fmi2GetVersion.restype = ctypes.c_char_p
    assert rebuilt.fmi2GetVersion() == b"2.0"
    guid = read_model_description(str(fmu)).guid
    assert guid.encode() in library.read_bytes()


def test_a_missing_scenario_is_one_line_and_exit_2(tmp_path, capsys):
    missing = tmp_path / "nope.json"
    assert main(["export-controller", str(missing), "-o", str(tmp_path / "x.fmu")]) == 2
    assert main(["export-ssp", str(missing), "-o", str(tmp_path / "x.ssp")]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 2 and all(str(missing) in line for line in err)
    assert not (tmp_path / "x.fmu").exists() and not (tmp_path / "x.ssp").exists()


def deployed_run(scenario, steps: int) -> dict[str, np.ndarray]:
    """q, qd and the applied u, u_cmd, guard flag and K applied of the Python layer per sample."""
    law = deployed_controller(scenario, build_controller(scenario))
    h, n = scenario.simulation.period, scenario.joints
    xi = law.controller.initial_state().tolist()
    rows: dict[str, list] = {"q": [], "qd": [], "u": [], "layer": []}
    with open_plant(scenario.plant, n, "sampled") as plant:
        for k in range(steps):
            t = k * h
            measured = plant.read_outputs()
            q, qd = measured[:n], measured[n : 2 * n]
            u, xi = law.step(t, xi, q, qd, *scenario.reference.evaluate_floats(t))
            for key, value in zip(rows, (q, qd, u, law.row()), strict=True):
                rows[key].append(value)
            plant.set_inputs(u)
            plant.do_step(t, h)
    return {key: np.array(value) for key, value in rows.items()}


def test_controller_fmu_with_the_deployment_layer_gives_the_python_layer_command(tmp_path):
    """deployed.json's layer with a bound of 2 and a 20 N m limit, so both act within 1 s.

    The Python layer has ``gain_bound`` 2; the FMU is set to margin 0.5 x k_max 4 instead
    (settable parameters; K_max(h) itself would take a scan of seconds).
    """
    doc = json.loads((ROOT / "scenarios" / "deployed.json").read_text())
    del doc["controller"]["deployment"]["gain_guard_margin"]
    doc["controller"]["deployment"] |= {"gain_bound": 2.0, "u_max": 20.0}
    doc["simulation"] |= {"stop_time": 1.0, "output_interval": 1e-3}
    path = tmp_path / "deployed.json"
    path.write_text(json.dumps(doc))
    scenario = load_scenario(path)
    h, steps, n = 1e-3, 1000, scenario.joints
    fmu = export_controller(scenario, tmp_path / "NussbaumPID.fmu")
    assert validate_fmu(str(fmu)) == []
    starts = {v.name: v.start for v in read_model_description(str(fmu)).modelVariables}
    assert starts["deployment"] == "true" and float(starts["gain_bound"]) == 2.0
    assert float(starts["k_max"]) == 0.0 and float(starts["u_max[2]"]) == 20.0
    assert int(starts["anti_windup"]) == 3 and float(starts["freeze_release"]) == 4.0
    run = deployed_run(scenario, steps)
    signals = np.zeros(steps, dtype=[("time", np.float64)] + [
        (f"{s}[{i}]", np.float64) for s in ("q", "qd") for i in range(1, n + 1)])  # fmt: skip
    signals["time"] = np.arange(steps) * h
    for s in ("q", "qd"):
        for i in range(n):
            signals[f"{s}[{i + 1}]"] = run[s][:, i]
    layer = [f"u_cmd[{i}]" for i in range(1, n + 1)] + [f"u_at_limit[{i}]" for i in range(1, n + 1)]
    result = simulate_fmu(str(fmu), start_time=0.0, stop_time=steps * h, output_interval=h,
                          input=signals, start_values={"gain_guard_margin": 0.5, "k_max": 4.0,
                                                       "gain_bound": 0.0},
                          output=[f"u[{i}]" for i in range(1, n + 1)] + layer
                          + ["guard_active", "K_applied"])  # fmt: skip
    u = np.column_stack([result[f"u[{i}]"] for i in range(1, n + 1)])
    np.testing.assert_allclose(u[1:], run["u"], rtol=0, atol=1e-12)
    columns = np.column_stack([result[c] for c in [*layer, "guard_active", "K_applied"]])
    np.testing.assert_allclose(columns[1:], run["layer"], rtol=0, atol=1e-12)
    assert run["layer"][:, 2 * n].any() and np.max(np.abs(run["u"])) == 20.0  # guard, limit


def test_the_layer_is_off_and_its_parameters_there_without_a_deployment_block(exported):
    starts = {v.name: v.start for v in read_model_description(str(exported[1])).modelVariables}
    assert starts["deployment"] == "false" and float(starts["k_max"]) == 0.0
    assert float(starts["u_max[1]"]) == 0.0 and int(starts["anti_windup"]) == 3


@pytest.mark.parametrize("extreme", [1e300, -1e300, 1e154])
def test_finite_extreme_inputs_are_an_error_not_a_nan_command(exported, tmp_path, capsys, extreme):
    """q, qd finite but so large that the law overflows: fmi2Error and a log line, never u = NaN."""
    scenario, fmu, _ = exported
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    n = scenario.joints
    slave = instance(fmu, tmp_path)
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    inputs = [vr[f"{name}[{i}]"] for name in ("q", "qd") for i in range(1, n + 1)]
    slave.setReal(inputs, [extreme] * (2 * n))
    with pytest.raises(Exception, match="fmi2DoStep"):
        slave.doStep(0.0, H)
    assert "not finite" in capsys.readouterr().out  # an output or the next state
    slave.freeInstance()
