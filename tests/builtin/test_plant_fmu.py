"""The built-in arm FMUs as Model Exchange: FMI conformance, model structure, the glue.

The equations themselves are tested in ``test_arm_physics.py``, co-simulation
in ``test_plant_cs.py``.  Tests over ``builtin_arm`` run for every built-in
arm; the glue is model-independent C and is exercised on the TwoLinkArm.
fmpy's ``simulate_fmu`` picks Co-Simulation when an FMU offers both
interfaces, so every Model Exchange run here passes ``fmi_type`` explicitly.
"""

from __future__ import annotations

import math
import shutil
import subprocess
import sys
import zipfile
from ctypes import byref, c_double, c_int
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Model,
    fmi2CallbackFunctions,
    fmi2Error,
    fmi2ModelExchange,
    fmi2OK,
)
from fmpy.util import read_csv, read_ref_opt_file, validate_result
from fmpy.validation import validate_fmu
from helpers import PLANT_DIR, ROOT
from helpers.arm_models import (
    default_parameters,
    random_parameters,
    random_point,
    set_point,
    state_names,
)
from helpers.fmu_instance import Instance, vr_array
from helpers.fmus import ExtractedFMU

from fmu_ctrl.builtin import build
from fmu_ctrl.builtin.arm_catalogue import arm_model

RNG_SEED = 20240611

#: What each built-in arm's model description must say, written out by hand.
CONTRACT = {
    "TwoLinkArm": {
        "guid": "{f9e71f36-4ac6-4073-813e-a0090be0a26e}",
        "sources": ["joints.c", "two_link_arm.c"],
        "headers": ["joints.h", "two_link_arm.h"],
        "m": (5.0, 2.0),
        "l": (1.0, 0.75),
        "lc": (0.5, 0.375),
        "I": (1.66, 0.37),
        "q0": (math.pi / 2, -math.pi / 2),
    },
    "ThreeLinkArm": {
        "guid": "{f93327df-82e2-4501-b106-84f031f2b8cc}",
        "sources": ["joints.c", "nlink_arm.c"],
        "headers": ["joints.h"],
        "m": (5.0, 2.0, 1.0),
        "l": (1.0, 0.75, 0.5),
        "lc": (0.5, 0.375, 0.25),
        "I": (5 / 3, 0.375, 1 / 12),  # slender rods: m l^2 / 3
        "q0": (math.pi / 2, -math.pi / 2, 0.0),
    },
}


# --------------------------------------------------------------- fixtures


@pytest.fixture
def each_arm(builtin_arm: ExtractedFMU, instances) -> Instance:
    """A Model Exchange instance of each built-in arm."""
    return instances(builtin_arm)


@pytest.fixture
def arm(two_link_arm: ExtractedFMU, instances) -> Instance:
    """A Model Exchange instance of the TwoLinkArm, for the glue tests."""
    return instances(two_link_arm)


# ------------------------------------------------------ FMU conformance


def test_model_description_matches_contract(builtin_arm: ExtractedFMU) -> None:
    path, _, md = builtin_arm
    contract, n = CONTRACT[md.modelName], builtin_arm.joints
    links = range(1, n + 1)
    states = state_names(n)
    assert validate_fmu(str(path)) == []
    assert md.modelName == md.modelExchange.modelIdentifier == md.coSimulation.modelIdentifier
    assert md.guid == contract["guid"]  # stable across rebuilds, distinct per model
    assert not md.coSimulation.canInterpolateInputs
    assert md.coSimulation.maxOutputDerivativeOrder == 0
    assert md.numberOfEventIndicators == 0
    assert [d.variable.derivative.name for d in md.derivatives] == states
    assert [v.name for v in md.modelVariables if v.causality == "input"] == [
        f"u[{i}]" for i in links
    ]
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    assert outputs == [*states, *(f"tau[{i}]" for i in links), "energy"]
    signals = [f"u[{i}]" for i in links] + states
    signals += [f"der({s})" for s in states] + [f"tau[{i}]" for i in links] + ["energy"]
    parameters = [f"{k}{i}" for k in ("m", "l", "lc", "I") for i in links] + ["g"]
    parameters += [f"kappa[{i},{j}]" for i in links for j in links]
    parameters += [f"{k}[{i}]" for k in ("b", "q0", "qd0") for i in links] + ["max_internal_step"]
    # appended after max_internal_step, so no older value reference moved
    parameters += [f"{k}[{i}]" for k in ("tau_max", "fc", "vs") for i in links]
    assert [v.name for v in md.modelVariables] == signals + parameters
    assert [v.valueReference for v in md.modelVariables] == list(range(len(signals + parameters)))
    assert md.defaultExperiment.startTime == "0" and md.defaultExperiment.stopTime == "10"
    p = default_parameters(md)
    for key in ("m", "l", "lc", "I"):
        np.testing.assert_allclose([p[f"{key}{i}"] for i in links], contract[key], rtol=1e-15)
    np.testing.assert_array_equal([[p[f"kappa[{i},{j}]"] for j in links] for i in links], np.eye(n))
    assert [p[f"q0[{i}]"] for i in links] == list(contract["q0"])
    assert p["g"] == 9.81 and all(p[f"b[{i}]"] == p[f"qd0[{i}]"] == 0.0 for i in links)
    assert all(p[f"tau_max[{i}]"] == p[f"fc[{i}]"] == 0.0 for i in links)  # off: the paper's arm
    assert all(p[f"vs[{i}]"] > 0.0 for i in links)


def test_fmu_layout_ships_binary_and_declared_sources(builtin_arm: ExtractedFMU) -> None:
    path, _, md = builtin_arm
    names = set(zipfile.ZipFile(path).namelist())
    assert {"modelDescription.xml", f"binaries/linux64/{md.modelName}.so"} <= names
    contract = CONTRACT[md.modelName]
    glue = ["fmi2_co_simulation.c", "fmi2_common.c", "fmi2_model_exchange.c"]
    sources = sorted([*glue, *contract["sources"], "model_description.c"])
    headers = ["fmi2_instance.h", *contract["headers"], "model_api.h", "model_description.h"]
    shipped = {n.removeprefix("sources/") for n in names if n.startswith("sources/")}
    assert shipped == {*sources, *headers}
    for config in md.buildConfigurations:  # one for ModelExchange and CoSimulation
        declared = [f for fs in config.sourceFileSets for f in fs.sourceFiles]
        assert sorted(declared) == sources


def test_guid_in_shipped_header_matches_model_description(builtin_arm: ExtractedFMU) -> None:
    path, _, md = builtin_arm
    header = zipfile.ZipFile(path).read("sources/model_description.h").decode()
    assert f'#define MODEL_GUID "{md.guid}"' in header


@pytest.mark.parametrize("model", build.BUILTIN_MODELS)
def test_sources_compile_warning_free(tmp_path: Path, model: str) -> None:
    if shutil.which("cc") is None:
        pytest.skip("no C compiler")
    arm = arm_model(model)
    generated = build._write_generated(arm, tmp_path / "generated")
    command = build._compile_command(arm, generated, tmp_path / "arm.so")
    assert {"-Wall", "-Wextra"} <= set(command)
    result = subprocess.run(
        [*command, "-Wpedantic", "-Wshadow", "-Wconversion", "-Wno-sign-conversion"],
        capture_output=True,
        text=True,
    )
    assert result.returncode == 0
    assert result.stderr == ""


def test_library_exports_only_fmi_and_never_calls_malloc(builtin_arm: ExtractedFMU) -> None:
    nm = shutil.which("nm")
    if nm is None:
        pytest.skip("nm (binutils) not available")
    so = builtin_arm.folder / "binaries" / "linux64" / f"{builtin_arm.md.modelName}.so"

    def symbols(*flags: str) -> set[str]:
        out = subprocess.run([nm, "-D", *flags, str(so)], capture_output=True, text=True).stdout
        return {line.split()[-1].split("@")[0] for line in out.splitlines() if line.strip()}

    exported = {s for s in symbols("--defined-only") if not s.startswith("_")}
    assert exported and all(s.startswith("fmi2") for s in exported)
    assert not symbols("--undefined-only") & {"malloc", "calloc", "realloc", "free"}


# ------------------------------------------------------------ simulation


def test_reproduces_cross_check_reference(plant_fmu_path: Path) -> None:
    opts = read_ref_opt_file(PLANT_DIR / "TwoLinkArm_ref.opt")
    reference = read_csv(PLANT_DIR / "TwoLinkArm_ref.csv")
    names = list(reference.dtype.names[1:])
    result = fmpy.simulate_fmu(
        str(plant_fmu_path),
        fmi_type="ModelExchange",
        start_time=opts["StartTime"],
        stop_time=opts["StopTime"],
        solver="CVode",
        relative_tolerance=opts["RelTol"],
        output_interval=opts["StepSize"],
        input=read_csv(PLANT_DIR / "TwoLinkArm_in.csv"),
        output=names,
    )
    assert set(names) <= set(result.dtype.names) and len(result) == len(reference)
    assert validate_result(result, reference) == 0
    # The arm is chaotic, so the loose cross-check band is the right test over
    # 10 s; before chaos amplifies solver error the match must be close.
    early = reference["time"] <= 2.0
    for name in state_names(2):
        np.testing.assert_allclose(result[name][early], reference[name][early], atol=1e-6)


# ------------------------------------------------------- model structure


def test_start_values_and_settability_follow_model_description(each_arm: Instance) -> None:
    md = each_arm.md
    assert each_arm.instantiate() is not None
    assert each_arm.status("fmi2EnterInitializationMode") == fmi2OK
    for v in md.modelVariables:
        if v.causality == "parameter":
            assert each_arm.get([v.name])[0] == float(v.start), v.name
    for v in md.modelVariables:
        assert each_arm.status("fmi2Reset") == fmi2OK  # back to instantiated, also after an error
        allowed = v.causality in ("parameter", "input")
        status = each_arm.status("fmi2SetReal", vr_array(v.valueReference), 1, (c_double * 1)(0.5))
        assert status == (fmi2OK if allowed else fmi2Error), v.name


def test_c_variable_table_names_match_model_description(each_arm: Instance) -> None:
    """Every variable that may not be set in continuous-time mode is named in the error."""
    md = each_arm.md
    checked = 0
    for v in md.modelVariables:
        if v.causality == "input":
            continue
        each_arm.close()
        each_arm.start()
        status = each_arm.status("fmi2SetReal", vr_array(v.valueReference), 1, (c_double * 1)(0.0))
        assert status == fmi2Error
        assert f'variable "{v.name}" (vr {v.valueReference}) cannot be set' in each_arm.errors()[-1]
        checked += 1
    assert checked == len(md.modelVariables) - len(md.derivatives) // 2


def _changed(each_arm: Instance, unknowns: list[str], perturb) -> set[str]:
    """Names of the unknowns whose value changes when `perturb` is applied and undone."""
    before = each_arm.get(unknowns)
    undo = perturb()
    after = each_arm.get(unknowns)
    undo()
    return {n for n, a, b in zip(unknowns, before, after, strict=True) if abs(a - b) > 1e-12}


def _declared(entries) -> dict[str, set[str]]:
    return {e.variable.name: {d.name for d in e.dependencies} for e in entries}


def test_continuous_time_dependencies_are_exact(each_arm: Instance) -> None:
    md, n = each_arm.md, each_arm.n_states // 2
    rng = np.random.default_rng(RNG_SEED + 3)
    each_arm.start(random_parameters(rng, n))
    x, u = random_point(rng, n)
    set_point(each_arm, x, u)
    declared = _declared([*md.outputs, *md.derivatives])
    observed = {name: set() for name in declared}

    def perturb_input(name: str):
        value = each_arm.get([name])[0]
        each_arm.set({name: value + 1e-3})
        return lambda: each_arm.set({name: value})

    def perturb_state(i: int):
        each_arm.set_states(x + 1e-3 * np.eye(2 * n)[i])
        return lambda: each_arm.set_states(x)

    knowns = {f"u[{i}]": (lambda i=i: perturb_input(f"u[{i}]")) for i in range(1, n + 1)}
    knowns |= {s: (lambda i=i: perturb_state(i)) for i, s in enumerate(state_names(n))}
    for known, perturb in knowns.items():
        for name in _changed(each_arm, list(declared), perturb):
            if name != known:  # a state output trivially "depends" on itself
                observed[name].add(known)
    assert observed == declared


def test_initial_unknown_dependencies_are_exact(each_arm: Instance) -> None:
    md, n = each_arm.md, each_arm.n_states // 2
    links = range(1, n + 1)
    rng = np.random.default_rng(RNG_SEED + 4)
    # the default q0 = (pi/2, -pi/2, ...) zeroes several partial derivatives: move away
    initial = {f"q0[{i}]": rng.uniform(-2, 2) for i in links}
    initial |= {f"qd0[{i}]": rng.uniform(-1, 1) for i in links}
    inputs = {f"u[{i}]": rng.uniform(-5, 5) for i in links}
    assert each_arm.instantiate() is not None
    each_arm.set(random_parameters(rng, n) | initial | inputs)
    each_arm.fmu.enterInitializationMode()
    declared = _declared(md.initialUnknowns)
    observed = {name: set() for name in declared}
    knowns = [v.name for v in md.modelVariables if v.causality in ("parameter", "input")]

    def perturb(name: str):
        value = each_arm.get([name])[0]
        each_arm.set({name: value * 1.001 + 1e-3})
        return lambda: each_arm.set({name: value})

    for known in knowns:
        for name in _changed(each_arm, list(declared), lambda known=known: perturb(known)):
            observed[name].add(known)
    assert observed == declared
    assert each_arm.status("fmi2ExitInitializationMode") == fmi2OK


# ------------------------------------------------------------- the glue


def test_wrong_guid_fails_instantiation_and_logs(arm: Instance) -> None:
    assert arm.instantiate(guid=b"{00000000-0000-0000-0000-000000000000}") is None
    assert any("GUID" in m for m in arm.errors())
    assert arm.live_blocks == set()


def test_fmpy_instantiate_with_wrong_guid_raises(two_link_arm: ExtractedFMU) -> None:
    fmu = FMU2Model(
        guid="{not-the-guid}",
        unzipDirectory=str(two_link_arm.folder),
        modelIdentifier="TwoLinkArm",
    )
    with pytest.raises(Exception, match="Failed to instantiate"):
        fmu.instantiate()
    fmu.freeLibrary()


def test_unknown_type_and_bad_arguments_are_rejected_at_instantiation(arm: Instance) -> None:
    assert arm.instantiate(kind=2) is None  # neither fmi2ModelExchange nor fmi2CoSimulation
    assert any("does not implement fmuType 2" in m for m in arm.errors())
    assert arm.instantiate(name=None) is None
    assert any("instanceName" in m for m in arm.errors())
    assert arm.instantiate(name=b"") is None
    guid = arm.md.guid.encode()
    assert arm.fmu.fmi2Instantiate(b"arm", fmi2ModelExchange, guid, arm.uri, None, 0, 0) is None
    no_memory = fmi2CallbackFunctions()
    no_memory.logger = arm.callbacks.logger
    n_errors = len(arm.errors())
    component = arm.fmu.fmi2Instantiate(
        b"arm", fmi2ModelExchange, guid, arm.uri, byref(no_memory), 0, 0
    )
    assert component is None and len(arm.errors()) == n_errors + 1
    assert arm.n_allocations == 0


def test_memory_goes_through_callbacks_and_is_returned(arm: Instance) -> None:
    arm.start()
    assert arm.n_allocations >= 1 and arm.live_blocks
    arm.close()
    assert arm.live_blocks == set()


def test_get_derivatives_before_initialization_is_an_error(arm: Instance) -> None:
    assert arm.instantiate() is not None
    dx = (c_double * 4)()
    assert arm.status("fmi2GetDerivatives", dx, 4) == fmi2Error
    assert any("fmi2GetDerivatives" in m and "instantiated" in m for m in arm.errors())


def test_parameter_cannot_be_set_in_continuous_time_mode(arm: Instance) -> None:
    arm.start()
    vr = arm.vr["m1"]
    assert arm.status("fmi2SetReal", vr_array(vr), 1, (c_double * 1)(99.0)) == fmi2Error
    assert any('"m1"' in m and "continuous-time mode" in m for m in arm.errors())
    # the instance is now in the error state: getters still work, solving does not
    assert arm.get(["m1"])[0] == 5.0
    assert arm.status("fmi2EnterContinuousTimeMode") == fmi2Error
    assert any("error state" in m for m in arm.errors())
    # fmi2Reset recovers a usable instance
    assert arm.status("fmi2Reset") == fmi2OK
    arm.set({"m1": 6.0})
    arm.fmu.enterInitializationMode()
    arm.fmu.exitInitializationMode()
    assert arm.get(["m1"])[0] == 6.0


def test_input_can_be_set_in_continuous_time_mode(arm: Instance) -> None:
    arm.start()
    arm.set({"u[1]": 2.0})
    assert arm.get(["tau[1]"])[0] == 2.0


@pytest.mark.parametrize(
    ("name", "sequence"),
    [
        ("fmi2ExitInitializationMode", []),
        ("fmi2EnterContinuousTimeMode", []),
        ("fmi2Terminate", []),
        ("fmi2SetupExperiment", ["fmi2EnterInitializationMode"]),
        ("fmi2EnterInitializationMode", ["fmi2EnterInitializationMode"]),
        ("fmi2EnterContinuousTimeMode", ["fmi2EnterInitializationMode"]),
    ],
)
def test_illegal_mode_transitions_are_errors(arm: Instance, name: str, sequence: list[str]) -> None:
    assert arm.instantiate() is not None
    for call in sequence:
        assert arm.status(call) == fmi2OK
    args = (0, 0.0, 0.0, 0, 0.0) if name == "fmi2SetupExperiment" else ()
    assert arm.status(name, *args) == fmi2Error
    assert any(name in m and "illegal call" in m for m in arm.errors())


def test_calls_after_terminate_are_restricted(arm: Instance) -> None:
    arm.start()
    assert arm.status("fmi2Terminate") == fmi2OK
    assert arm.get(["q[1]"])[0] == pytest.approx(np.pi / 2)
    assert arm.status("fmi2SetReal", vr_array(0), 1, (c_double * 1)(1.0)) == fmi2Error


def test_out_of_range_value_reference_is_rejected(arm: Instance) -> None:
    arm.start()
    value = (c_double * 1)()
    last = len(arm.md.modelVariables) - 1
    assert arm.status("fmi2GetReal", vr_array(last), 1, value) == fmi2OK
    assert arm.status("fmi2GetReal", vr_array(last + 1), 1, value) == fmi2Error
    assert any("out of range" in m for m in arm.errors())


def test_null_arguments_are_rejected(arm: Instance) -> None:
    arm.start()
    value = (c_double * 2)()
    assert arm.status("fmi2GetReal", None, 2, value) == fmi2Error
    assert arm.status("fmi2Reset") == fmi2OK  # leave the error state
    arm.fmu.enterInitializationMode()
    assert arm.status("fmi2GetReal", vr_array(0, 1), 2, None) == fmi2Error
    assert arm.status("fmi2Reset") == fmi2OK
    arm.fmu.enterInitializationMode()
    arm.fmu.exitInitializationMode()
    assert arm.status("fmi2NewDiscreteStates", None) == fmi2Error
    assert len(arm.errors()) == 3 and all("NULL" in m for m in arm.errors())
    # a NULL component cannot be logged against, but must not crash either
    with pytest.raises(FMICallException) as info:
        arm.fmu.fmi2GetReal(None, vr_array(0), 1, value)
    assert info.value.status == fmi2Error


def test_wrong_state_vector_length_is_rejected(arm: Instance) -> None:
    arm.start()
    assert arm.status("fmi2GetContinuousStates", (c_double * 3)(), 3) == fmi2Error
    assert any("expected 4 states, got 3" in m for m in arm.errors())


def test_empty_requests_succeed_and_other_types_do_not_exist(arm: Instance) -> None:
    arm.start()
    assert arm.status("fmi2GetReal", None, 0, None) == fmi2OK
    assert arm.status("fmi2GetInteger", None, 0, None) == fmi2OK
    assert arm.status("fmi2GetEventIndicators", None, 0) == fmi2OK
    assert arm.status("fmi2GetInteger", vr_array(0), 1, (c_int * 1)()) == fmi2Error
    assert any("no Integer variables" in m for m in arm.errors())


def test_directional_derivatives_are_not_offered(arm: Instance) -> None:
    md = arm.md
    assert not md.modelExchange.providesDirectionalDerivative
    assert not md.coSimulation.providesDirectionalDerivative
    arm.start()
    with pytest.raises(FMICallException):
        arm.fmu.getDirectionalDerivative([arm.vr["der(qd[1])"]], [arm.vr["u[1]"]], [1.0])
    assert any("providesDirectionalDerivative" in m for m in arm.errors())


def test_debug_logging_traces_calls_only_when_enabled(arm: Instance) -> None:
    arm.start()
    assert not [m for _, c, m in arm.log if c == "logCalls"]
    arm.fmu.setDebugLogging(True, ["logCalls"])
    arm.derivatives()
    assert ("logCalls", "fmi2GetDerivatives") in [(c, m) for _, c, m in arm.log]
    with pytest.raises(FMICallException):
        arm.fmu.setDebugLogging(True, ["noSuchCategory"])
    assert any("noSuchCategory" in m for m in arm.errors())


def test_singular_mass_matrix_is_reported(arm: Instance) -> None:
    assert arm.instantiate() is not None
    arm.set({"I2": 0.0})  # link 2 without inertia: M(q) is singular
    arm.fmu.enterInitializationMode()
    assert arm.status("fmi2ExitInitializationMode") == fmi2Error
    assert any("not positive definite" in m for m in arm.errors())


def test_build_module_does_not_import_fmpy() -> None:
    code = "import sys, fmu_ctrl.builtin.build; sys.exit('fmpy' in sys.modules)"
    assert subprocess.run([sys.executable, "-c", code], cwd=ROOT).returncode == 0


def test_debug_logging_changes_only_the_listed_categories(arm: Instance) -> None:
    arm.start()
    arm.fmu.setDebugLogging(True, ["logCalls"])
    arm.fmu.setDebugLogging(True, ["logStatusError"])  # must not switch logCalls off
    arm.states()
    assert ("logCalls", "fmi2GetContinuousStates") in [(c, m) for _, c, m in arm.log]
    arm.fmu.setDebugLogging(False, [])
    n_traced = len(arm.log)
    arm.states()
    assert len(arm.log) == n_traced
