"""The compiled fast path of sampled mode: equal to the Python path, and fmpy's private ctypes
functions where the fast path expects them."""

import json
from pathlib import Path

import numpy as np
import pytest
from fmpy.fmi2 import FMU2Slave
from helpers import ROOT

from fmu_ctrl.fmu.plant import open_plant
from fmu_ctrl.fmu.raw_fmi import FUNCTIONS, raw_calls
from fmu_ctrl.scenario.scenario import load_scenario
from fmu_ctrl.sim.master import simulate

H = 2e-4


def scenario(tmp_path: Path, implementation: str, base: str = "paper.json", **simulation):
    doc = json.loads((ROOT / "scenarios" / base).read_text())
    plant = simulation.pop("plant", {})
    doc["plant"].update(plant)
    doc["simulation"] = {"mode": "sampled", "period": H, "stop_time": 0.3, "output_interval": H,
                         "controller_implementation": implementation, **simulation}  # fmt: skip
    path = tmp_path / f"{implementation}.json"
    path.write_text(json.dumps(doc))
    return load_scenario(path)


def q_and_u(result) -> np.ndarray:
    names = [n for n in result.data.dtype.names if n.startswith(("q[", "u["))]
    return np.column_stack([result.data[n] for n in names])


@pytest.mark.parametrize(
    ("base", "options"),
    [
        ("paper.json", {"plant": {"interface": "co_simulation"}}),  # raw FMI calls
        ("paper.json", {"plant": {"interface": "co_simulation"}, "one_sample_delay": True}),
        ("paper.json", {"plant": {"interface": "co_simulation"}, "substeps": 2}),
        ("three_link.json", {"plant": {"interface": "co_simulation"}}),
        ("paper.json", {"plant": {"interface": "model_exchange"}}),  # through the plant
    ],
)
def test_compiled_path_equals_python_path_at_every_sample(tmp_path, base, options):
    runs = {}
    for implementation in ("python", "compiled"):
        copied = json.loads(json.dumps(options))  # scenario() pops from it
        result = simulate(scenario(tmp_path, implementation, base, **copied))
        assert result.status == "ok", result.message
        assert result.controller_implementation == implementation
        runs[implementation] = result
    python, compiled = (q_and_u(runs[k]) for k in ("python", "compiled"))
    assert python.shape == compiled.shape and len(python) == round(0.3 / H) + 1
    np.testing.assert_allclose(compiled, python, rtol=0, atol=1e-12)
    assert runs["python"].solver_stats == runs["compiled"].solver_stats


def test_delay_holds_the_command_one_period(tmp_path):
    """With the delay, the plant's torque at sample k is kappa u_(k-1) (kappa = I): tau lags u."""
    base = {"plant": {"interface": "co_simulation"}, "one_sample_delay": True}
    for implementation in ("python", "compiled"):
        result = simulate(scenario(tmp_path, implementation, **json.loads(json.dumps(base))))
        d = result.data
        assert np.all(d["tau[1]"][0] == 0.0)
        np.testing.assert_array_equal(d["tau[1]"][1:], d["u[1]"][:-1])
        np.testing.assert_array_equal(d["tau[2]"][1:], d["u[2]"][:-1])


@pytest.mark.parametrize("limits", [{"max_abs_u": 0.2}, {"max_zeta": 0.5}])
def test_a_broken_limit_stops_both_paths_at_the_same_sample(tmp_path, limits):
    """Between recorded rows (output_interval 10 ms) the limit is caught by the per-step check."""
    ends = {}
    for implementation in ("python", "compiled"):
        s = scenario(tmp_path, implementation, plant={"interface": "co_simulation"},
                     limits=limits, output_interval=0.01)  # fmt: skip
        result = simulate(s)
        ends[implementation] = (result.status, result.message, result.data.tolist())
    assert ends["python"] == ends["compiled"] and ends["python"][0] == "diverged"


def test_fmpy_keeps_its_ctypes_functions_where_the_fast_path_takes_them(tmp_path):
    """Fails loudly when an fmpy release moves FMU._functions: re-pin fmpy or adapt raw_fmi."""
    s = scenario(tmp_path, "compiled", plant={"interface": "co_simulation"})
    with open_plant(s.plant, s.joints, "sampled") as plant:
        assert isinstance(plant._fmu, FMU2Slave)
        functions = plant._fmu._functions
        assert all(functions[name].argtypes for name in FUNCTIONS)
        calls = raw_calls(plant)
        assert calls.get_real(calls.component, calls.vr_y, calls.n_y, calls.y) == 0
        assert list(calls.y[:2]) == pytest.approx([np.pi / 2, -np.pi / 2])


#: Variants of scenarios/deployed.json (kappa = -I, 1 kHz, 150 N m limit, guard at 0.5 K_max(h)).
DEPLOYED_VARIANTS = [
    ("deployed.json", {}, {}),  # as shipped: guard from K_max(h), u_max, freeze + release
    ("deployed.json", {"kappa": [[1.0, 0.0], [0.0, 1.0]]},  # guard acts: gain_bound, no limit
     {"gain_guard_margin": None, "u_max": None, "gain_bound": 3.0}),
    ("deployed.json", {}, {"gain_guard_margin": None, "gain_bound": 2.0, "u_max": [40.0, 20.0],
                           "discretization": "exact", "anti_windup": "conditional",
                           "rate_max": [2000.0, 3000.0], "soft_start": 0.5, "zeta_leak": 0.01,
                           "zeta_rate_max": 50.0}),
    ("deployed.json", {"delay": True}, {"gain_guard_margin": None, "gain_bound": 2.5,
                                        "anti_windup": "none", "u_max": 10.0}),
    ("three_link.json", {}, {"gain_bound": 2.0, "u_max": 100.0, "zeta_dead_zone": 0.1,
                             "zeta_torque_scale": 50.0, "freeze_release": 4.0}),
]  # fmt: skip


def deployed_scenario(tmp_path: Path, implementation: str, base: str, plant: dict, layer: dict):
    doc = json.loads((ROOT / "scenarios" / base).read_text())
    plant = dict(plant)
    delay = plant.pop("delay", False)
    doc["plant"] |= {"interface": "co_simulation", **plant}
    block = doc["controller"].get("deployment", {}) | layer
    doc["controller"]["deployment"] = {k: v for k, v in block.items() if v is not None}
    doc["simulation"] = {"mode": "sampled", "period": 1e-3, "stop_time": 2.0,
                         "output_interval": 1e-3, "one_sample_delay": delay,
                         "controller_implementation": implementation}  # fmt: skip
    path = tmp_path / f"{implementation}.json"
    path.write_text(json.dumps(doc))
    return load_scenario(path)


@pytest.mark.parametrize(("base", "plant", "layer"), DEPLOYED_VARIANTS)
def test_compiled_deployment_layer_equals_python_at_every_sample(tmp_path, base, plant, layer):
    """Every recorded column (q, u, u_cmd, the flags, K applied) and the summary's fractions."""
    runs = {}
    for implementation in ("python", "compiled"):
        result = simulate(deployed_scenario(tmp_path, implementation, base, plant, layer))
        assert result.status == "ok", result.message
        assert result.controller_implementation == implementation
        runs[implementation] = result
    python, compiled = runs["python"], runs["compiled"]
    names = python.data.dtype.names
    assert names == compiled.data.dtype.names and "K_applied" in names
    assert len(python.data) == round(2.0 / 1e-3) + 1
    np.testing.assert_allclose(q_and_u(compiled), q_and_u(python), rtol=0, atol=1e-12)
    for name in names:
        np.testing.assert_allclose(compiled.data[name], python.data[name], rtol=0, atol=1e-12)
    assert compiled.bounds == python.bounds
    fractions = python.bounds["fraction_of_steps"]
    assert fractions["guard_active"] > 0 or "gain_bound" not in layer  # the guard acted
    assert max(fractions["u_saturated"]) > 0 or layer.get("u_max", 0) is None  # a limit acted
