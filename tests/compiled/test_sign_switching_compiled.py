"""The sign-switching PID in C (controller_fmu/src/sign_switching.c and its sampler) and as an
FMU (SignSwitchingPID.fmu) against the Python reference, sample by sample; the ctypes mirrors'
layout checked against the C headers."""

import ctypes
import json
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu
from helpers import ROOT

from fmu_ctrl.builtin.c_sources import controller_sources
from fmu_ctrl.cli.main import main
from fmu_ctrl.compiled.layout import check_layout, layout_checks
from fmu_ctrl.compiled.mirrors import HEADERS, MIRRORS, SswParameters
from fmu_ctrl.exceptions import BuildError, InputError
from fmu_ctrl.export.ssp import export_ssp
from fmu_ctrl.scenario.scenario import load_scenario
from fmu_ctrl.sim.master import simulate

H = 1e-3
KAPPAS = {
    "I": [[1.0, 0.0], [0.0, 1.0]],
    "-I": [[-1.0, 0.0], [0.0, -1.0]],
    "diag(1,-1)": [[1.0, 0.0], [0.0, -1.0]],
    "diag(-1,1)": [[-1.0, 0.0], [0.0, 1.0]],
}
#: The layer with every bound that acts on this controller: guard, limits, soft start.
LAYER = {"gain_guard_margin": 0.5, "gain_bound": 50.0, "u_max": 80.0, "rate_max": 2000.0,
         "soft_start": 0.2}  # fmt: skip


def switching_scenario(tmp_path: Path, kappa: str, deployed: bool, implementation: str,
                       stop_time: float = 2.5, **simulation) -> Path:  # fmt: skip
    """The paper's arm at 1 kHz, κ = `kappa`, with the sign-switching PID (and its layer)."""
    doc = json.loads((ROOT / "scenarios" / "deployed.json").read_text())
    doc["plant"]["kappa"] = KAPPAS[kappa]
    doc["plant"]["interface"] = simulation.pop("interface", "co_simulation")
    doc["controller"] = {"type": "sign_switching_pid", "gamma": 0.5, "gain": 60.0}
    if deployed:
        doc["controller"]["deployment"] = LAYER
    doc["simulation"] = {"mode": "sampled", "period": H, "stop_time": stop_time,
                         "output_interval": H, "controller_implementation": implementation,
                         **simulation}  # fmt: skip
    doc["output"] = {"directory": str(tmp_path / "results")}
    path = tmp_path / f"{kappa}-{deployed}-{implementation}.json"
    path.write_text(json.dumps(doc))
    return path


def switch_rows(data: np.ndarray) -> dict[str, list[int]]:
    """The rows at which each joint's switch count steps."""
    names = [n for n in data.dtype.names if n.startswith("switches[")]
    return {n: np.flatnonzero(np.diff(data[n])).tolist() for n in names}


@pytest.mark.parametrize("deployed", [False, True], ids=["law", "layer"])
@pytest.mark.parametrize("kappa", list(KAPPAS))
def test_compiled_path_equals_python_path_at_every_sample(tmp_path, kappa, deployed):
    runs = {}
    for implementation in ("python", "compiled"):
        path = switching_scenario(tmp_path, kappa, deployed, implementation)
        runs[implementation] = simulate(load_scenario(path))
        assert runs[implementation].status == "ok", runs[implementation].message
        assert runs[implementation].controller_implementation == implementation
    python, compiled = runs["python"].data, runs["compiled"].data
    assert python.dtype.names == compiled.dtype.names and len(python) == round(2.5 / H) + 1
    worst = max(float(np.max(np.abs(python[n] - compiled[n]))) for n in python.dtype.names)
    assert worst <= 1e-12
    assert switch_rows(compiled) == switch_rows(python)
    assert sum(map(len, switch_rows(python).values())) > 0  # a switch happened: not trivial
    assert runs["compiled"].bounds == runs["python"].bounds
    if deployed:  # the guard and a limit acted, so their C twins were exercised
        fractions = runs["python"].bounds["fraction_of_steps"]
        assert fractions["guard_active"] == 1.0 and max(fractions["rate_limited"]) > 0.0


@pytest.mark.parametrize(
    "options",
    [{"interface": "model_exchange"}, {"one_sample_delay": True}, {"substeps": 2}],
    ids=["through-the-plant", "delay", "substeps"],
)
def test_compiled_path_equals_python_path_on_the_other_loops(tmp_path, options):
    """The loop through the plant's methods (model exchange), the delayed command, substeps."""
    runs = [
        simulate(load_scenario(switching_scenario(tmp_path, "diag(1,-1)", True, impl, 1.0,
                                                  **dict(options))))
        for impl in ("python", "compiled")
    ]  # fmt: skip
    python, compiled = (r.data for r in runs)
    worst = max(float(np.max(np.abs(python[n] - compiled[n]))) for n in python.dtype.names)
    assert worst <= 1e-12 and switch_rows(compiled) == switch_rows(python)


def test_auto_takes_the_compiled_path_in_sampled_mode_only(tmp_path):
    sampled = load_scenario(switching_scenario(tmp_path, "-I", False, "auto", 0.05))
    assert simulate(sampled).controller_implementation == "compiled"
    doc = json.loads(switching_scenario(tmp_path, "-I", False, "compiled", 0.05).read_text())
    doc["simulation"] = {"mode": "continuous", "stop_time": 0.05, "output_interval": 0.01,
                         "controller_implementation": "compiled"}  # fmt: skip
    doc["plant"]["interface"] = "model_exchange"
    path = tmp_path / "continuous.json"
    path.write_text(json.dumps(doc))
    with pytest.raises(InputError, match="continuous mode"):
        simulate(load_scenario(path))


@pytest.fixture(scope="module", params=[False, True], ids=["law", "layer"])
def exported(request, tmp_path_factory):
    """A scenario, its controller FMU written by ``export-controller`` and its Python run."""
    folder = tmp_path_factory.mktemp("switching_fmu")
    path = switching_scenario(folder, "diag(1,-1)", request.param, "python", 1.0)
    fmu = folder / "out" / "SignSwitchingPID.fmu"
    assert main(["export-controller", str(path), "-o", str(fmu)]) == 0
    scenario = load_scenario(path)
    return scenario, fmu, simulate(scenario).data


def test_exported_fmu_is_valid_and_has_this_controllers_variables(exported):
    scenario, fmu, _ = exported
    assert validate_fmu(str(fmu)) == []
    names = set(zipfile.ZipFile(fmu).namelist())
    assert "binaries/linux64/SignSwitchingPID.so" in names
    assert {"sources/sign_switching.c", "sources/switching_deployment.c",
            "sources/fmi2_switching.c", "sources/fmi2_sampled.c"} <= names  # fmt: skip
    md = read_model_description(str(fmu))
    causality = {v.name: v.causality for v in md.modelVariables}
    starts = {v.name: v.start for v in md.modelVariables}
    for name in (
        "gamma",
        "gain",
        "ratio",
        "time_constant",
        "threshold",
        "threshold_growth",
        "initial_direction[2]",
        "u_max[1]",
        "rate_max[2]",
        "soft_start",
        "k_max",
    ):
        assert causality[name] == "parameter", name  # fmt: skip
    for name in ("u[1]", "direction[2]", "switches[1]", "u_cmd[1]", "K_applied"):
        assert causality[name] == "output", name
    assert "alpha" not in causality and "zeta_dead_zone" not in causality
    assert float(starts["gain"]) == 60.0 and float(starts["initial_direction[2]"]) == 1.0
    deployed = scenario.controller.deployment is not None
    assert starts["deployment"] == ("true" if deployed else "false")


def test_fmu_driven_by_fmpy_gives_the_python_command_and_switches(exported):
    """Inputs q, qd of the Python run at t_k; the FMU's row at t_(k+1) holds u_k."""
    scenario, fmu, data = exported
    steps = len(data) - 1
    n = scenario.joints
    joints = range(1, n + 1)
    columns = [("time", np.float64)] + [(f"{s}[{i}]", np.float64) for s in ("q", "qd")
                                         for i in joints]  # fmt: skip
    signals = np.zeros(steps, dtype=columns)
    for name, _ in columns:
        signals[name] = data[name][:steps]
    outputs = [f"{s}[{i}]" for s in ("u", "direction", "switches", "Psi") for i in joints]
    result = simulate_fmu(str(fmu), start_time=0.0, stop_time=steps * H, output_interval=H,
                          input=signals, output=outputs)  # fmt: skip
    assert len(result) == steps + 1
    for name in outputs:
        np.testing.assert_allclose(result[name][1:], data[name][:steps], rtol=0, atol=1e-12)
    fmu_rows = {f"switches[{i}]": np.flatnonzero(np.diff(result[f"switches[{i}]"][1:])).tolist()
                for i in joints}  # fmt: skip
    assert fmu_rows == switch_rows(data[:steps])
    assert sum(map(len, fmu_rows.values())) > 0


def test_export_ssp_carries_the_switching_controller(exported, tmp_path):
    scenario, _, _ = exported
    ssp = export_ssp(scenario, tmp_path / "loop.ssp")
    archive = zipfile.ZipFile(ssp)
    assert "resources/SignSwitchingPID.fmu" in archive.namelist()
    ssd = archive.read("SystemStructure.ssd").decode()
    assert "resources/SignSwitchingPID.fmu" in ssd
    ssv = archive.read("resources/controller.ssv").decode()
    assert 'name="gain"' in ssv and 'name="threshold_growth"' in ssv


def test_mirrors_match_the_c_headers(tmp_path):
    check_layout(MIRRORS, HEADERS, controller_sources().src, tmp_path)
    assert len(list(tmp_path.glob("layout-*.ok"))) == 1  # checked now, not a stale marker


def test_a_reordered_field_fails_the_layout_check(tmp_path):
    fields = list(SswParameters._fields_)
    fields[1], fields[2] = fields[2], fields[1]  # gamma and gain swapped: same size, same types

    class Reordered(ctypes.Structure):
        _fields_ = fields

    assert ctypes.sizeof(Reordered) == ctypes.sizeof(SswParameters)  # a size check alone passes
    assert "offsetof(SswParameters, gain) == 8" in layout_checks([(Reordered, "SswParameters")],
                                                                 "ssw_sampler.h")  # fmt: skip
    with pytest.raises(BuildError, match=r"SswParameters\.gain: offset 8"):
        check_layout([(Reordered, "SswParameters")], "ssw_sampler.h", controller_sources().src,
                     tmp_path)  # fmt: skip
    assert not list(tmp_path.glob("layout-*.ok"))
