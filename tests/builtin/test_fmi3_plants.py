"""FMI 3.0 plants: the built-in arms built as FMI 3.0 and the master driving them.

The FMI 3.0 build (``plant_fmu/src/fmi3_*.c`` over the FMI 2.0 glue, the same
equations) must pass ``fmpy validate``, export fmi3* alone, and give the FMI 2.0
build's numbers: the paper scenario on both, on the same controller path,
agrees to 1e-12 (it is equal to the bit).
"""

import json
import shutil
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi3 import FMU3Model, FMU3Slave
from fmpy.validation import validate_fmu
from helpers import PAPER, run_cli

from fmu_ctrl.builtin.build import build_plant, builtin_plant_fmu
from fmu_ctrl.exceptions import FmuError, InputError, ScenarioError, SimulationError
from fmu_ctrl.files import file_sha256
from fmu_ctrl.fmu.archive import binary_platform, check_fmu_archive
from fmu_ctrl.fmu.plant import open_plant
from fmu_ctrl.scenario.scenario import load_scenario
from fmu_ctrl.sim.master import simulate

MODELS = ("TwoLinkArm", "ThreeLinkArm")


@pytest.fixture(scope="module", params=MODELS)
def fmi3_fmu(request: pytest.FixtureRequest) -> Path:
    return builtin_plant_fmu(request.param, 3)


def test_fmi3_build_passes_fmpy_validate_and_declares_both_interfaces(fmi3_fmu):
    assert validate_fmu(str(fmi3_fmu)) == []
    md = read_model_description(str(fmi3_fmu))
    assert md.fmiVersion == "3.0"
    assert md.modelExchange is not None and md.coSimulation is not None
    assert "-fmi3-" in fmi3_fmu.name
    with zipfile.ZipFile(fmi3_fmu) as archive:
        names = set(archive.namelist())
    folder, suffix = binary_platform("3.0")
    assert f"binaries/{folder}/{md.modelName}{suffix}" in names
    assert "sources/buildDescription.xml" in names


def test_fmi3_variables_are_the_fmi2_variables_plus_time(fmi3_fmu):
    fmi2 = builtin_plant_fmu(read_model_description(str(fmi3_fmu)).modelName)
    md2, md3 = read_model_description(str(fmi2)), read_model_description(str(fmi3_fmu))
    assert md3.guid == md2.guid
    by_name = {v.name: v for v in md3.modelVariables}
    time = by_name.pop("time")
    assert (time.causality, time.type) == ("independent", "Float64")
    # after the model's reals: the FMI 3.0 glue reads it at model_info.n_reals
    assert time.valueReference == len(md2.modelVariables)
    assert len(by_name) == len(md2.modelVariables)
    for v2 in md2.modelVariables:
        v3 = by_name[v2.name]
        assert (v3.valueReference, v3.causality, v3.variability, v3.start) == (
            v2.valueReference, v2.causality, v2.variability, v2.start,
        )  # fmt: skip
        assert v3.type == "Float64"
    assert [u.variable.name for u in md3.derivatives] == [u.variable.name for u in md2.derivatives]
    assert [u.variable.name for u in md3.outputs] == [u.variable.name for u in md2.outputs]


def test_fmi3_binary_exports_fmi3_functions_only(fmi3_fmu, tmp_path):
    nm = shutil.which("nm")
    if nm is None:
        pytest.skip("nm (binutils) not available")
    extract(str(fmi3_fmu), unzipdir=str(tmp_path))
    folder, suffix = binary_platform("3.0")
    name = read_model_description(str(fmi3_fmu)).modelName
    library = tmp_path / "binaries" / folder / f"{name}{suffix}"
    out = subprocess.run([nm, "-D", "--defined-only", str(library)], capture_output=True, text=True)
    exported = {line.split()[-1] for line in out.stdout.splitlines() if line.strip()}
    assert "fmi3DoStep" in exported and "fmi3GetContinuousStateDerivatives" in exported
    assert all(s.startswith("fmi3") for s in exported if not s.startswith("_")), exported


def test_unknown_fmi_version_is_refused(tmp_path):
    with pytest.raises(InputError, match="no FMI version 4"):
        build_plant(tmp_path / "x.fmu", "TwoLinkArm", 4)


def test_archive_check_looks_for_the_fmi3_platform_tuple(tmp_path):
    source = builtin_plant_fmu("TwoLinkArm", 3)
    folder, suffix = binary_platform("3.0")
    assert folder.endswith(("-linux", "-darwin", "-windows"))
    assert check_fmu_archive(source).binaries == ("ModelExchange", "CoSimulation")
    moved = tmp_path / "fmi2_folder.fmu"
    with zipfile.ZipFile(source) as old, zipfile.ZipFile(moved, "w") as new:
        for info in old.infolist():
            data = old.read(info)
            # the FMI 2.0 folder name in an FMI 3.0 FMU: not where FMI 3.0 looks
            name = info.filename.replace(f"binaries/{folder}/", f"binaries/{binary_platform()[0]}/")
            new.writestr(name, data)
    with pytest.raises(FmuError, match=f"no binary for {folder} "):
        check_fmu_archive(moved)


def test_inspect_reads_an_fmi3_fmu_and_proposes_the_fmi2_block(tmp_path):
    for version in (2, 3):
        target = tmp_path / f"arm{version}.fmu"
        assert run_cli("build-plant", "--fmi-version", version, "-o", target).returncode == 0
    two, three = (run_cli("inspect", tmp_path / f"arm{v}.fmu") for v in (2, 3))
    assert two.returncode == three.returncode == 0
    assert "(FMI 3.0," in three.stdout and "model exchange, co-simulation" in three.stdout

    def block(text: str) -> dict:
        plant = json.loads(text[text.index('{\n  "plant"') :])["plant"]
        plant.pop("fmu")
        return plant

    assert block(three.stdout) == block(two.stdout)
    assert block(three.stdout)["positions"] == ["q[1]", "q[2]"]


def fmi3_log(fmu: Path, tmp_path: Path, kind: type) -> tuple[object, list[str]]:
    """An instantiated FMU3Model/FMU3Slave of `fmu` and the list its messages go to."""
    md = read_model_description(str(fmu))
    unzipped = extract(str(fmu), unzipdir=str(tmp_path / kind.__name__))
    instance = kind(
        guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.modelName, instanceName="a"
    )
    messages: list[str] = []

    def log(_env, _status, _category, message) -> None:  # noqa: ANN001
        messages.append(message.decode())

    instance.instantiate(logMessage=log)
    return instance, messages


def test_fmi3_time_variable_and_messages_name_fmi3_functions(tmp_path):
    fmu = builtin_plant_fmu("TwoLinkArm", 3)
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    slave, messages = fmi3_log(fmu, tmp_path, FMU3Slave)
    slave.enterInitializationMode(startTime=0.5)
    slave.exitInitializationMode()
    for k in range(3):
        slave.doStep(0.5 + k * 1e-3, 1e-3)
    time, q1 = slave.getFloat64([vr["time"], vr["q[1]"]])
    assert time == pytest.approx(0.503, abs=1e-15) and np.isfinite(q1)
    with pytest.raises(FMICallException):
        slave.setFloat64([vr["time"]], [1.0])
    assert messages[-1].startswith("fmi3SetFloat64: ") and "independent variable" in messages[-1]
    slave.reset()
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    slave.setFloat64([vr["u[1]"]], [float("nan")])
    with pytest.raises(FMICallException) as failed:
        slave.doStep(0.0, 1e-3)
    assert failed.value.status == 2  # fmi3Discard
    assert messages[-1].startswith("fmi3DoStep: step from t = 0 discarded"), messages[-1]
    slave.terminate()
    slave.freeInstance()
    model, messages = fmi3_log(fmu, tmp_path, FMU3Model)
    assert model.getNumberOfContinuousStates() == 4
    with pytest.raises(FMICallException):
        model.fmi3EnterStepMode(model.component)
    assert messages[-1].startswith("fmi3EnterStepMode: not supported")
    model.freeInstance()


def paper_document(version: int, mode: str, implementation: str, stop_time: float) -> dict:
    document = json.loads(PAPER.read_text())
    document["plant"]["fmi_version"] = version
    document["simulation"].update(stop_time=stop_time, controller_implementation=implementation)
    if mode == "sampled":
        document["plant"]["interface"] = "co_simulation"
        document["simulation"].update(mode="sampled", period=2e-4)
    else:
        document["simulation"].update(rtol=1e-10, atol=1e-12)
    document["output"] = {"directory": "out", "figures": False, "plant_variables": ["energy"]}
    return document


def run_paper(tmp_path: Path, version: int, mode: str, implementation: str, stop: float = 0.5):
    path = tmp_path / f"paper_fmi{version}_{mode}_{implementation}.json"
    path.write_text(json.dumps(paper_document(version, mode, implementation, stop)))
    result = simulate(load_scenario(path))
    assert result.status == "ok", result.message
    return result


@pytest.mark.parametrize(
    ("mode", "implementation", "fmi3_path"),
    [
        ("sampled", "python", "python"),
        ("continuous", "python", "python"),
        # the compiled controller over the plant's methods (the raw calls are fmi2's)
        ("sampled", "auto", "compiled"),
        # the compiled continuous loop calls fmi2 raw: auto takes the Python loop, no error
        ("continuous", "auto", "python"),
    ],
)
def test_paper_on_fmi3_equals_fmi2(tmp_path, mode, implementation, fmi3_path):
    three = run_paper(tmp_path, 3, mode, implementation)
    assert three.controller_implementation == fmi3_path
    if implementation == "auto" and mode == "continuous":
        # FMI 2.0 takes the compiled loop there: another path, compared by the python case
        return
    two = run_paper(tmp_path, 2, mode, implementation)
    assert two.data.dtype.names == three.data.dtype.names and len(two.data) == len(three.data)
    assert "energy" in two.data.dtype.names  # output.plant_variables, read through the plant
    for name in two.data.dtype.names:
        np.testing.assert_allclose(
            three.data[name], two.data[name], rtol=0, atol=1e-12, err_msg=name
        )


def test_fmi3_run_isolated_through_the_cli(tmp_path):
    path = tmp_path / "paper3.json"
    document = paper_document(3, "sampled", "python", 0.1)
    document["output"]["directory"] = str(tmp_path / "out")
    path.write_text(json.dumps(document))
    done = run_cli("simulate", path, "--isolate", "--quiet")
    assert done.returncode == 0, done.stderr
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["fmu"]["guid"] == read_model_description(str(builtin_plant_fmu())).guid
    assert summary["fmu"]["sha256"] == file_sha256(builtin_plant_fmu("TwoLinkArm", 3))


def test_fmi3_failures_read_as_fmi2_failures_with_fmi3_names(tmp_path):
    document = paper_document(3, "sampled", "python", 0.1)
    document["plant"]["parameters"]["I1"] = -5.0  # M(q) not positive definite
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(document))
    with pytest.raises(SimulationError, match=r"fmi3ExitInitializationMode failed: .*FMU says: "
                       r"\[logStatusError\] fmi3ExitInitializationMode: mass matrix"):  # fmt: skip
        simulate(load_scenario(path))
    path.write_text(json.dumps(paper_document(3, "sampled", "python", 0.1)))
    scenario = load_scenario(path)
    with open_plant(scenario.plant, 2, "sampled") as plant:
        plant.do_step(0.0, 1e-3)
        plant.set_inputs([float("nan"), 0.0])
        expected = (
            r"fmi3DoStep at t = 0.001 failed: .*status 2.*last successful time 0.001 "
            r"\(FMU says: .*fmi3DoStep: step from"
        )
        with pytest.raises(SimulationError, match=expected):
            plant.do_step(1e-3, 1e-3)


def test_fmi_version_is_for_the_builtin_plant_only(tmp_path):
    fmu = tmp_path / "vendor.fmu"
    shutil.copy(builtin_plant_fmu(), fmu)
    document = paper_document(3, "sampled", "python", 0.1)
    document["plant"]["fmu"] = "vendor.fmu"
    path = tmp_path / "vendor.json"
    path.write_text(json.dumps(document))
    with pytest.raises(ScenarioError, match=r"plant\.fmi_version: is for the built-in plant"):
        load_scenario(path)


def test_fmi3_fmu_state_is_the_fmi2_glue_s(tmp_path):
    fmu = builtin_plant_fmu("TwoLinkArm", 3)
    md = read_model_description(str(fmu))
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
    vr = {v.name: v.valueReference for v in md.modelVariables}
    slave, _ = fmi3_log(fmu, tmp_path, FMU3Slave)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    slave.setFloat64([vr["u[1]"]], [3.0])
    slave.doStep(0.0, 0.01)
    saved = slave.serializeFMUState(slave.getFMUState())

    def run() -> list[float]:
        for k in range(1, 6):
            slave.setFloat64([vr["u[2]"]], [float(k)])
            slave.doStep(0.01 * k, 0.01)
        return slave.getFloat64([vr["time"], vr["q[1]"], vr["qd[2]"]])

    first = run()
    slave.setFMUState(slave.deserializeFMUState(saved))
    assert slave.getFloat64([vr["time"]]) == [0.01]
    assert run() == first
    slave.terminate()
    slave.freeInstance()
