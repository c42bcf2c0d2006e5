"""A disturbance table on the compiled paths: the same results.csv as the Python loop.

The sampled loop in C (``npid_loop.c``), the per-step raw loop, the per-step loop
through the plant's methods and the continuous compiled loop each hand the FMU
``scale * u + tau_d(t)`` at the times the Python loop does (tau_d at each doStep's
start, at each right-hand side's time), with the same arithmetic: every column of
results.csv equal to 1e-12 (0.0 measured).  The loop each sampled case runs is
checked, so a path that silently fell back to another would fail here.
"""

import copy

import numpy as np
import pytest
from helpers.table_inputs import disturbed

from fmu_ctrl.compiled.controller import compiler_available
from fmu_ctrl.outputs.write import results_csv
from fmu_ctrl.scenario.scenario import scenario_from_dict
from fmu_ctrl.sim.master import simulate
from fmu_ctrl.sim.sampled_compiled import PER_STEP_ENV, CompiledSampledRun

pytestmark = pytest.mark.skipif(not compiler_available(), reason="no C compiler")

UNIT, SCALED = (1.0, 1.0), (2.0, 0.5)
CASES = [  # interface, input scales, per-step env, the loop that must run
    ("co_simulation", UNIT, False, "chunk_loop"),
    ("co_simulation", UNIT, True, "raw_loop"),
    ("co_simulation", SCALED, False, "general_loop"),
    ("model_exchange", UNIT, False, "chunk_loop"),  # tau_d at every right-hand side, in C
    ("model_exchange", UNIT, True, "general_loop"),
    ("model_exchange", SCALED, False, "general_loop"),
    ("continuous", UNIT, False, None),  # CompiledClosedLoop (unscaled model exchange)
]


def loops_run(monkeypatch) -> list[str]:
    """Record which of CompiledSampledRun's loops run (spies around the three)."""
    ran: list[str] = []
    for name in ("chunk_loop", "raw_loop", "general_loop"):
        original = getattr(CompiledSampledRun, name)

        def spy(self, *args, _name=name, _original=original):
            ran.append(_name)
            return _original(self, *args)

        monkeypatch.setattr(CompiledSampledRun, name, spy)
    return ran


def scenario_doc(tmp_path, interface: str, scales: tuple[float, float]) -> dict:
    """The disturbed arm (ramp and step in tau_d) with the given input scales."""
    if interface == "continuous":
        doc = disturbed(tmp_path, "continuous")
    else:
        doc = disturbed(tmp_path, "sampled", interface)
    doc["plant"]["inputs"] = [{"name": f"u[{i + 1}]", "scale": s} for i, s in enumerate(scales)]
    return doc


def run(doc: dict, tmp_path, implementation: str):
    """Simulate `doc` with the controller implementation given."""
    doc = copy.deepcopy(doc)
    doc["simulation"]["controller_implementation"] = implementation
    return simulate(scenario_from_dict(doc, base_dir=tmp_path))


@pytest.mark.parametrize(("interface", "scales", "per_step", "loop"), CASES)
def test_compiled_paths_equal_the_python_loop_with_a_disturbance(
    tmp_path, monkeypatch, interface, scales, per_step, loop
):
    """Every column of the compiled run equals the Python run's to 1e-12."""
    doc = scenario_doc(tmp_path, interface, scales)
    python = run(doc, tmp_path, "python")
    if per_step:
        monkeypatch.setenv(PER_STEP_ENV, "1")
    ran = loops_run(monkeypatch)
    compiled = run(doc, tmp_path, "auto")  # auto takes the compiled path with a disturbance
    assert ran == ([loop] if loop else [])
    assert compiled.controller_implementation == "compiled" and compiled.status == "ok"
    assert python.status == "ok"
    names = python.data.dtype.names
    assert compiled.data.dtype.names == names
    for name in names:
        np.testing.assert_allclose(compiled.data[name], python.data[name], rtol=0, atol=1e-12)
    undisturbed = copy.deepcopy(doc)
    del undisturbed["disturbance"]
    plain = run(undisturbed, tmp_path, "python")
    assert np.max(np.abs(plain.data["q[1]"] - compiled.data["q[1]"])) > 1e-3  # tau_d matters


@pytest.mark.parametrize(("interface", "scales", "per_step", "loop"), CASES)
def test_compiled_paths_add_the_disturbance_after_the_scale(
    tmp_path, monkeypatch, interface, scales, per_step, loop
):
    """The arm's applied torque (kappa = I) is scale * u + tau_d(t) at every row.

    Fails if a compiled path drops tau_d (tau = scale * u) or adds it before the scale
    (scale * (u + tau_d): the scales 2 and 0.5 tell the two apart).
    """
    if per_step:
        monkeypatch.setenv(PER_STEP_ENV, "1")
    doc = scenario_doc(tmp_path, interface, scales)
    scenario = scenario_from_dict(doc, base_dir=tmp_path)
    ran = loops_run(monkeypatch)
    result = run(doc, tmp_path, "compiled")
    assert ran == ([loop] if loop else []) and result.controller_implementation == "compiled"
    tau_d = scenario.disturbance.values_at(result.data["time"])
    for i, scale in enumerate(scales):
        u, tau = result.data[f"u[{i + 1}]"], result.data[f"tau[{i + 1}]"]
        np.testing.assert_allclose(tau, scale * u + tau_d[:, i], rtol=0, atol=1e-9)
        assert np.max(np.abs(tau - scale * u)) > 0.9


def test_a_scaled_continuous_run_with_a_disturbance_takes_the_python_loop(tmp_path):
    """Continuous mode, scales 2 and 0.5: the Python loop (the compiled one is unscaled only)."""
    doc = disturbed(tmp_path, "continuous")
    doc["simulation"]["stop_time"] = 0.2
    result = run(doc, tmp_path, "compiled")  # not refused: the run says which loop ran
    assert result.status == "ok" and result.controller_implementation == "python"


@pytest.mark.parametrize("interface", ["co_simulation", "model_exchange"])
def test_the_loop_in_c_writes_the_per_step_loops_results_csv_with_a_disturbance(
    tmp_path, monkeypatch, interface
):
    """Byte for byte: tau_d at the same times with the same arithmetic in C and per step."""
    doc = scenario_doc(tmp_path, interface, UNIT)
    ran = loops_run(monkeypatch)
    chunks = run(doc, tmp_path, "compiled")
    monkeypatch.setenv(PER_STEP_ENV, "1")
    steps = run(doc, tmp_path, "compiled")
    assert ran[0] == "chunk_loop" and ran[1] != "chunk_loop" and chunks.status == "ok"
    assert results_csv(chunks.data) == results_csv(steps.data)
    assert chunks.solver_stats == steps.solver_stats
