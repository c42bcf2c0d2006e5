"""export-controller --fmi-version 3: the FMI 3.0 controller FMU equals the FMI 2.0 one sample by
sample, driven by fmpy (FMU3Slave, FMU2Slave) with the same inputs and parameters, for both
controllers, with and without the deployment layer; fmpy validate finds nothing in either."""

import ctypes
import json
import subprocess
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Model, FMU3Slave
from fmpy.validation import validate_fmu
from helpers import ROOT

from fmu_ctrl.builtin.build import c_compiler, fmi_headers
from fmu_ctrl.cli.main import main

H = 1e-3
STEPS = 400


def scenario_file(folder: Path, base: str) -> Path:
    """`base` sampled at H; deployed.json's guard given as a bound (no K_max(h) scan)."""
    doc = json.loads((ROOT / "scenarios" / base).read_text())
    doc["plant"]["interface"] = "co_simulation"
    layer = doc["controller"].get("deployment")
    if layer is not None:
        layer.pop("gain_guard_margin", None)
        layer |= {"gain_bound": 2.0, "u_max": 20.0}
    doc["simulation"] = {"mode": "sampled", "period": H, "stop_time": STEPS * H,
                         "output_interval": H}  # fmt: skip
    path = folder / base
    path.write_text(json.dumps(doc))
    return path


def inputs(n: int) -> dict[str, np.ndarray]:
    """Smooth joint motions (not a closed loop: both FMUs only need the same inputs)."""
    t = np.arange(STEPS) * H
    q = np.column_stack([0.4 * np.sin(3.0 * t + i) for i in range(n)])
    qd = np.column_stack([1.2 * np.cos(3.0 * t + i) for i in range(n)])
    return {"q": q, "qd": qd, "q_d_external": 0.9 * q, "qd_d_external": 0.9 * qd}


def drive(fmu: Path, folder: Path, start: dict[str, object]) -> np.ndarray:
    """Every output after each of STEPS steps, the FMU set to `start` before initialization."""
    md = read_model_description(str(fmu))
    fmi3 = md.fmiVersion.startswith("3")
    variables = {v.name: v for v in md.modelVariables}
    slave = (FMU3Slave if fmi3 else FMU2Slave)(
        guid=md.guid, unzipDirectory=extract(str(fmu), folder / fmu.stem),
        modelIdentifier=md.coSimulation.modelIdentifier, instanceName="controller")  # fmt: skip
    real_set = slave.setFloat64 if fmi3 else slave.setReal
    real_get = slave.getFloat64 if fmi3 else slave.getReal
    integer_set = slave.setInt32 if fmi3 else slave.setInteger
    setters = {"Real": real_set, "Float64": real_set, "Boolean": slave.setBoolean,
               "Integer": integer_set, "Int32": integer_set}  # fmt: skip
    slave.instantiate()
    if not fmi3:
        slave.setupExperiment(startTime=0.0)
    for name, value in start.items():
        setters[variables[name].type]([variables[name].valueReference], [value])
    if fmi3:
        slave.enterInitializationMode(startTime=0.0)
    else:
        slave.enterInitializationMode()
    slave.exitInitializationMode()
    n = sum(1 for name in variables if name.startswith("q["))
    signals = inputs(n)
    outputs = [v.valueReference for v in md.modelVariables if v.causality == "output"]
    rows = []
    for k in range(STEPS):
        for name, values in signals.items():
            real_set([variables[f"{name}[{i + 1}]"].valueReference for i in range(n)],
                     list(values[k]))  # fmt: skip
        slave.doStep(k * H, H)
        rows.append(real_get(outputs))
    slave.terminate()
    slave.freeInstance()
    return np.array(rows)


CASES = {
    # scenario: start values of each FMI type (a Real, an Integer, a Boolean) and scales != 1
    "paper.json": {
        "gamma": 0.7,
        "nussbaum": 3,
        "external_reference": True,
        "q_scale[1]": 2.0,
        "u_scale[2]": 0.5,
    },  # fmt: skip
    "deployed.json": {"gamma": 0.6, "anti_windup": 2, "q_scale[2]": -1.0, "qd_scale[2]": -1.0},
    "unknown_direction.json": {
        "gain": 3.0,
        "anti_windup": 2,
        "external_reference": True,
        "u_scale[1]": 2.0,
    },  # fmt: skip
    "unknown_direction_deployed.json": {"gain": 2.5, "soft_start": 0.05, "qd_scale[1]": 1.5},
}


@pytest.fixture(scope="module", params=sorted(CASES))
def exported(request, tmp_path_factory) -> tuple[str, Path, Path, Path]:
    folder = tmp_path_factory.mktemp("fmi3")
    path = scenario_file(folder, request.param)
    fmus = []
    for version in (2, 3):
        fmu = folder / f"controller-fmi{version}.fmu"
        assert main(["export-controller", str(path), "-o", str(fmu),
                     "--fmi-version", str(version)]) == 0  # fmt: skip
        fmus.append(fmu)
    return request.param, folder, *fmus


def test_fmpy_validate_finds_no_problem_in_either_version(exported):
    _, _, fmi2, fmi3 = exported
    assert validate_fmu(str(fmi2)) == []
    assert validate_fmu(str(fmi3)) == []
    md2, md3 = read_model_description(str(fmi2)), read_model_description(str(fmi3))
    assert md3.fmiVersion == "3.0" and md3.coSimulation is not None and md3.modelExchange is None
    names2 = [v.name for v in md2.modelVariables]
    assert [v.name for v in md3.modelVariables] == ["time", *names2]
    starts2 = {v.name: v.start for v in md2.modelVariables}
    assert all(v.start == starts2[v.name] for v in md3.modelVariables if v.name != "time")
    assert "binaries/x86_64-linux/" + md3.coSimulation.modelIdentifier + ".so" in set(
        zipfile.ZipFile(fmi3).namelist())  # fmt: skip


def test_fmi3_export_equals_the_fmi2_export_sample_by_sample(exported, tmp_path):
    name, _, fmi2, fmi3 = exported
    start = CASES[name]
    rows2 = drive(fmi2, tmp_path, start)
    rows3 = drive(fmi3, tmp_path, start)
    assert rows2.shape == rows3.shape == (STEPS, rows2.shape[1])
    assert np.all(np.isfinite(rows2))
    assert np.max(np.abs(rows3 - rows2)) <= 1e-12
    # The comparison sees the parameters: without them the FMI 2.0 FMU gives other outputs.
    assert np.max(np.abs(drive(fmi2, tmp_path / "defaults", {}) - rows2)) > 1e-6
    md = read_model_description(str(fmi2))
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    u = rows2[:, [outputs.index(f"u_plant[{i}]") for i in (1, 2)]]
    assert np.max(np.abs(u)) > 1e-3


def test_the_fmi3_sources_build_alone_from_their_build_description(exported, tmp_path):
    """sources/buildDescription.xml names every C file and the define: compiled from it
    alone, the library exports fmi3GetVersion and holds the instantiation token."""
    _, _, _, fmi3 = exported
    with zipfile.ZipFile(fmi3) as archive:
        archive.extractall(tmp_path, [n for n in archive.namelist() if n.startswith("sources/")])
    sources = tmp_path / "sources"
    build = ET.parse(sources / "buildDescription.xml").getroot()
    files = [str(sources / f.get("name")) for f in build.iter("SourceFile")]
    defines = [f"-D{d.get('name')}" for d in build.iter("PreprocessorDefinition")]
    library = tmp_path / "rebuilt.so"
    command = [*c_compiler(), "-std=c99", "-shared", "-fPIC", *defines, "-I", str(fmi_headers()),
               "-I", str(sources), *files, "-o", str(library), "-lm"]  # fmt: skip
    subprocess.run(command, check=True, capture_output=True)
    rebuilt = ctypes.CDLL(str(library))
    rebuilt.fmi3GetVersion.restype = ctypes.c_char_p
    assert rebuilt.fmi3GetVersion() == b"3.0"
    assert read_model_description(str(fmi3)).guid.encode() in library.read_bytes()


def test_fmi3_controller_refuses_model_exchange_and_bad_parameters(exported, tmp_path):
    _, _, _, fmi3 = exported
    md = read_model_description(str(fmi3))
    unzipped = extract(str(fmi3), tmp_path / "x")
    identity = {"guid": md.guid, "unzipDirectory": unzipped,
                "modelIdentifier": md.coSimulation.modelIdentifier}  # fmt: skip
    model = FMU3Model(**identity, instanceName="me")
    with pytest.raises(Exception, match="instantiate"):
        model.instantiate()
    slave = FMU3Slave(**identity, instanceName="cs")
    slave.instantiate()
    vr = {v.name: v.valueReference for v in md.modelVariables}
    slave.setFloat64([vr["u_scale[1]"]], [0.0])  # a zero scale cannot run the loop
    slave.enterInitializationMode(startTime=0.0)
    with pytest.raises(Exception, match="fmi3ExitInitializationMode"):
        slave.exitInitializationMode()
    slave.freeInstance()


def test_fmi_version_4_is_refused_in_one_line(tmp_path, capsys):
    path = scenario_file(tmp_path, "paper.json")
    with pytest.raises(SystemExit) as exit_info:
        main(["export-controller", str(path), "-o", str(tmp_path / "x.fmu"), "--fmi-version", "4"])
    assert exit_info.value.code == 2
    assert "--fmi-version" in capsys.readouterr().err
    assert not (tmp_path / "x.fmu").exists()
