"""export-ssp: the .ssd and .ssv against the SSP 1.0 XSDs (pyssp-standard's), and OSP libcosim
running loop.ssp to the same q(t) as our sampled master with the one-sample delay."""

import json
import zipfile
from pathlib import Path

import numpy as np
import pytest
from helpers import ROOT
from helpers.scaled_loop import PERIOD, loop_scenario, simulated_plant_q, with_default_controller
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimObserver import CosimObserver
from pyssp_standard import SSD, SSV

from fmu_ctrl.cli.main import main

# 10 kHz: the paper's gains with a one-sample delay diverge at 5 kHz (|u| > 1e5 near 11 s).
H_NS = 100_000  # 0.1 ms in libcosim's integer nanoseconds
STOP = 20.0
EVERY = 100  # output_interval 10 ms = 100 periods


def scenario(tmp_path: Path, delay: bool, stop_time: float = STOP, **plant) -> Path:
    doc = json.loads((ROOT / "scenarios" / "paper.json").read_text())
    doc["plant"].update({"interface": "co_simulation", **plant})
    doc["simulation"] = {"mode": "sampled", "period": H_NS * 1e-9, "stop_time": stop_time,
                         "output_interval": EVERY * H_NS * 1e-9,
                         "one_sample_delay": delay}  # fmt: skip
    doc["output"] = {"figures": False}
    path = tmp_path / f"loop-{delay}-{stop_time:g}.json"
    path.write_text(json.dumps(doc))
    return path


def ours(tmp_path: Path, path: Path) -> tuple[np.ndarray, dict]:
    out = tmp_path / f"out-{path.stem}"
    assert main(["simulate", str(path), "--out", str(out), "--quiet"]) == 0
    lines = (out / "results.csv").read_text().splitlines()
    names = [n.strip('"') for n in lines[0].split(",")]
    table = np.array([line.split(",") for line in lines[1:]], dtype=float)
    q = table[:, [names.index("q[1]"), names.index("q[2]")]]
    return q, json.loads((out / "summary.json").read_text())


def libcosim_q(ssp: Path, samples: int, step_size_ns: int | None) -> np.ndarray:
    """q of the plant after every EVERY steps of libcosim's fixed-step algorithm (t = 0 left out).

    Without `step_size_ns`, libcosim takes the step from the SSD's OSP annotation.
    """
    log_output_level(CosimLogLevel.ERROR)
    if step_size_ns is None:
        execution = CosimExecution.from_ssp_file(str(ssp))
    else:
        execution = CosimExecution.from_ssp_file(str(ssp), step_size_ns)
    plant = execution.slave_index_from_instance_name("plant")
    refs = {v.name.decode(): v.reference for v in execution.slave_variables(plant)}
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    wanted = [refs["q[1]"], refs["q[2]"]]
    rows = []
    for _ in range(samples - 1):
        assert execution.step(EVERY)
        rows.append(observer.last_real_values(plant, wanted))
    return np.array(rows)


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    folder = tmp_path_factory.mktemp("ssp")
    path = scenario(folder, True)
    ssp = folder / "loop.ssp"
    assert main(["export-ssp", str(path), "-o", str(ssp)]) == 0
    q_ours, summary = ours(folder, path)
    return folder, ssp, q_ours, summary


def test_ssd_and_ssv_validate_against_the_ssp_schemas(exported, tmp_path):
    ssp = exported[1]
    with zipfile.ZipFile(ssp) as archive:
        archive.extractall(tmp_path)
        names = set(archive.namelist())
    assert {"SystemStructure.ssd", "resources/TwoLinkArm.fmu", "resources/NussbaumPID.fmu",
            "resources/plant.ssv", "resources/controller.ssv"} == names  # fmt: skip
    ssd = SSD(tmp_path / "SystemStructure.ssd")
    ssd.__check_compliance__()  # raises xmlschema.XMLSchemaValidationError on a violation
    assert len(ssd.connections()) == 6
    for name in ("plant", "controller"):
        SSV(tmp_path / "resources" / f"{name}.ssv").__check_compliance__()
    text = (tmp_path / "SystemStructure.ssd").read_text()
    assert 'baseStepSize="0.0001"' in text and "LinearTransformation" not in text
    assert '<oms:FixedStepMaster description="oms-ma" stepSize="0.0001"/>' in text
    # Each connector has its plant end's unit, defined in ssd:Units; both ends alike.
    unit = {(e.name, c.name): c.type_.unit for e in ssd.system.elements for c in e.connectors}
    assert unit[("plant", "q[1]")] == unit[("controller", "q[1]")] == "rad"
    assert unit[("plant", "qd[2]")] == unit[("controller", "qd[2]")] == "rad/s"
    assert unit[("plant", "u[2]")] == unit[("controller", "u_plant[2]")] == "N.m"
    assert set(ssd.units.units) == {"rad", "rad/s", "N.m"}
    assert [SSV(tmp_path / "resources" / f"{n}.ssv").name for n in ("plant", "controller")] == [
        "plant", "controller"]  # fmt: skip


def test_libcosim_applies_the_bindings_over_the_controller_fmus_defaults(tmp_path):
    """Scales != 1 and gamma 0.7 in controller.ssv, an FMU whose defaults are 1 and 0.5.

    The connections carry no transformation (the scales are the FMU's parameters), so the
    agreement shows libcosim applying the parameter set, as OMSimulator or FMPy must too.
    """
    path = loop_scenario(tmp_path, "scaled-loop")
    ssp = tmp_path / "scaled.ssp"
    assert main(["export-ssp", str(path), "-o", str(ssp)]) == 0
    with zipfile.ZipFile(ssp) as archive:
        text = archive.read("SystemStructure.ssd").decode()
        ssv = archive.read("resources/controller.ssv").decode()
    assert "LinearTransformation" not in text
    assert '<ssv:Parameter name="q_scale[1]">\n      <ssv:Real value="2.0"/>' in ssv
    assert '<ssv:Parameter name="gamma">\n      <ssv:Real value="0.7"/>' in ssv
    q_ours = simulated_plant_q(tmp_path, path)
    q_lc = libcosim_q(with_default_controller(ssp, tmp_path), len(q_ours), round(PERIOD * 1e9))
    assert np.max(np.abs(q_lc - q_ours[1:])) <= 1e-9
    unscaled = simulated_plant_q(tmp_path, loop_scenario(tmp_path, "unscaled", scaled=False))
    assert np.max(np.abs(q_lc - unscaled[1:])) > 1e-3  # the FMU's defaults: another loop


def test_libcosim_runs_the_ssp_to_our_delayed_sampled_run(exported):
    """20 s at 5 kHz: libcosim (steps all, then transfers) vs fmu-ctrl simulate with the delay."""
    folder, ssp, q_ours, summary = exported
    assert summary["simulation"]["one_sample_delay"] is True
    q_lc = libcosim_q(ssp, len(q_ours), H_NS)
    assert len(q_ours) == round(STOP / (EVERY * H_NS * 1e-9)) + 1
    assert np.max(np.abs(q_lc - q_ours[1:])) <= 1e-9
    # Without the delay our run is another loop: the comparison can tell them apart.
    q_undelayed, _ = ours(folder, scenario(folder, False, 2.0))
    assert np.max(np.abs(q_lc[: len(q_undelayed) - 1] - q_undelayed[1:])) > 1e-4


def test_libcosim_takes_the_step_size_from_the_osp_annotation(exported):
    _, ssp, q_ours, _ = exported
    q_lc = libcosim_q(ssp, 21, None)  # 0.2 s
    assert np.max(np.abs(q_lc - q_ours[1:21])) <= 1e-9
    assert len(q_lc) == 20


def test_libcosim_runs_the_deployment_layer_at_5_khz_with_the_delay(tmp_path):
    """deployed.json's layer in the controller FMU: 2 s at 5 kHz, libcosim vs our delayed run.

    The bound is given (gain_bound 343.4 = 0.5 K_max(h) of the delayed loop at 0.2 ms, what
    the guard would compute) so neither side scans for K_max(h).
    """
    doc = json.loads((ROOT / "scenarios" / "deployed.json").read_text())
    doc["plant"]["kappa"] = [[1.0, 0.0], [0.0, 1.0]]
    layer = doc["controller"]["deployment"]
    del layer["gain_guard_margin"]
    layer["gain_bound"] = 343.4
    doc["simulation"] = {"mode": "sampled", "period": 2e-4, "stop_time": 2.0,
                         "output_interval": EVERY * 2e-4, "one_sample_delay": True}  # fmt: skip
    doc["output"] = {"figures": False}
    path = tmp_path / "deployed-5khz.json"
    path.write_text(json.dumps(doc))
    ssp = tmp_path / "deployed.ssp"
    assert main(["export-ssp", str(path), "-o", str(ssp)]) == 0
    with zipfile.ZipFile(ssp) as archive:
        ssv = archive.read("resources/controller.ssv").decode()
    assert 'name="deployment"' in ssv and 'name="gain_bound"' in ssv and 'name="u_max[1]"' in ssv
    q_ours, summary = ours(tmp_path, path)
    assert summary["deployment"]["K_bound"] == 343.4
    q_lc = libcosim_q(ssp, len(q_ours), 200_000)
    assert len(q_ours) == round(2.0 / (EVERY * 2e-4)) + 1
    assert np.max(np.abs(q_lc - q_ours[1:])) <= 1e-9
