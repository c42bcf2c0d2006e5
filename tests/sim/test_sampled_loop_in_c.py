"""The compiled sampled loop run in C in chunks of steps: the same results.csv, byte for byte, as
the per-step compiled loop, and the same ending when a limit or the plant stops a run.

Both interfaces: a co-simulation plant stepped by fmi2DoStep, a model-exchange plant whose
periods C integrates (held_dopri5.c) where the per-step loop has scipy's dopri5 do it."""

import json
from pathlib import Path

import pytest
from helpers import ROOT
from helpers.fault_runs import fault_scenario

from fmu_ctrl.compiled import loop as chunk_module
from fmu_ctrl.compiled.loop import CHUNK_SECONDS, MAX_CHUNK, next_chunk
from fmu_ctrl.isolation.heartbeat import heartbeat
from fmu_ctrl.outputs.write import results_csv
from fmu_ctrl.scenario.scenario import load_scenario
from fmu_ctrl.sim import sampled_compiled
from fmu_ctrl.sim.master import simulate
from fmu_ctrl.sim.sampled_compiled import PER_STEP_ENV

H = 2e-4


INTERFACES = ("co_simulation", "model_exchange")


def sampled(tmp_path: Path, base: str, plant: dict | None = None, **simulation) -> Path:
    """`base` sampled on the arm (co-simulation unless `plant` says), compiled controller."""
    doc = json.loads((ROOT / "scenarios" / base).read_text())
    doc["plant"].update({"interface": "co_simulation", **(plant or {})})
    doc["simulation"] = {"mode": "sampled", "period": H, "stop_time": 0.4,
                         "output_interval": 0.002, "controller_implementation": "compiled",
                         **simulation}  # fmt: skip
    path = tmp_path / f"{base}-{len(list(tmp_path.iterdir()))}.json"
    path.write_text(json.dumps(doc))
    return path


def both_loops(path: Path, monkeypatch: pytest.MonkeyPatch) -> dict:
    """Run the scenario with the loop in C and with the per-step loop; return both results."""
    runs = {}
    for loop in ("chunks", "per step"):
        if loop == "per step":
            monkeypatch.setenv(PER_STEP_ENV, "1")
        else:
            monkeypatch.delenv(PER_STEP_ENV, raising=False)
        runs[loop] = simulate(load_scenario(path))
    monkeypatch.delenv(PER_STEP_ENV, raising=False)
    return runs


def assert_same(runs: dict) -> None:
    """Assert both runs alike: rows, ending, bounds, work counters."""
    chunks, steps = runs["chunks"], runs["per step"]
    assert chunks.controller_implementation == steps.controller_implementation == "compiled"
    assert results_csv(chunks.data) == results_csv(steps.data)
    assert (chunks.status, chunks.message) == (steps.status, steps.message)
    assert chunks.end_time == steps.end_time and chunks.bounds == steps.bounds
    assert chunks.solver_stats == steps.solver_stats


@pytest.mark.parametrize(
    ("base", "plant", "simulation"),
    [
        ("paper.json", {}, {}),
        ("paper.json", {}, {"one_sample_delay": True}),
        ("paper.json", {}, {"substeps": 3}),
        ("paper.json", {}, {"output_interval": H}),  # a row every step: the buffer fills
        ("three_link.json", {}, {}),
        ("paper.json", {"velocity_estimator": {"type": "backward_difference"}}, {}),
        (
            "paper.json",
            {"velocity_estimator": {"type": "filtered_derivative", "cutoff_hz": 40}},
            {},
        ),
        ("deployed.json", {}, {"period": 0.001}),
        ("unknown_direction_deployed.json", {}, {"period": 0.001}),
        ("unknown_direction.json", {}, {"period": 0.001}),  # sign switching, no layer
    ],
)
@pytest.mark.parametrize("interface", INTERFACES)
def test_loop_in_c_writes_the_per_step_loops_results_csv(tmp_path, monkeypatch, base, plant,
                                                         simulation, interface):  # fmt: skip
    plant = {**plant, "interface": interface}
    runs = both_loops(sampled(tmp_path, base, plant, **simulation), monkeypatch)
    assert runs["chunks"].status == "ok", runs["chunks"].message
    assert len(runs["chunks"].data) > 10
    assert_same(runs)


@pytest.mark.parametrize(
    "simulation",
    [
        {"period": 0.005, "rtol": 1e-11, "atol": 1e-12},
        {"period": 0.01, "rtol": 1e-9},
        {"rtol": 1e-3},
    ],
    ids=["tight", "long-period", "loose"],
)
def test_model_exchange_periods_integrated_in_c_are_scipys_states(tmp_path, monkeypatch,
                                                                  simulation):  # fmt: skip
    """Tolerances that make dopri5 take several steps a period, and reject some: same doubles."""
    path = sampled(tmp_path, "paper.json", {"interface": "model_exchange"}, stop_time=1.0,
                   output_interval=0.01, **simulation)  # fmt: skip
    runs = both_loops(path, monkeypatch)
    stats = runs["chunks"].solver_stats
    assert runs["chunks"].status == "ok", runs["chunks"].message
    if simulation["rtol"] < 1e-10:  # a first step of h rejected, then several steps, a period
        assert stats["plant_rhs_evaluations"] > 1.5 * 7 * stats["control_steps"]
    assert_same(runs)


@pytest.mark.parametrize("interface", INTERFACES)
def test_the_loop_in_c_is_the_one_that_runs(tmp_path, monkeypatch, interface):
    """With the per-step loops broken, a run on the arm still completes."""

    def broken(self):
        raise AssertionError("the per-step loop ran")

    monkeypatch.setattr(sampled_compiled.CompiledSampledRun, "raw_loop", broken)
    monkeypatch.setattr(sampled_compiled.CompiledSampledRun, "general_loop", broken)
    calls = []
    original = chunk_module.ChunkLoop.run

    def counted(self, k_end):
        calls.append(k_end)
        return original(self, k_end)

    monkeypatch.setattr(chunk_module.ChunkLoop, "run", counted)
    path = sampled(tmp_path, "paper.json", {"interface": interface})
    result = simulate(load_scenario(path))
    assert result.status == "ok" and len(calls) < round(0.4 / H) / 10  # whole chunks per call


@pytest.mark.parametrize("interface", INTERFACES)
@pytest.mark.parametrize(
    "limits",
    [{"max_abs_u": 0.2}, {"max_zeta": 0.5}, {"max_abs_q": 1.0}],
    ids=["command", "zeta", "row"],
)
def test_a_broken_limit_ends_both_loops_at_the_same_step_with_the_same_rows(
    tmp_path, monkeypatch, limits, interface
):
    path = sampled(tmp_path, "paper.json", {"interface": interface}, stop_time=3.0,
                   output_interval=0.01, limits=limits)  # fmt: skip
    runs = both_loops(path, monkeypatch)
    assert runs["chunks"].status == "diverged", runs["chunks"].message
    assert_same(runs)


@pytest.mark.parametrize(
    ("fault", "interface", "line"),
    [
        ("nan_output", "cs", "q[2]"),
        ("discard", "cs", "fmi2DoStep"),
        ("fatal", "cs", "fmi2DoStep"),
        ("nan_output", "me", "q[2]"),
        ("derivative_error", "me", "evaluating derivatives failed: fmi2GetDerivatives failed"),
        ("fatal", "me", "fmi2GetDerivatives failed with status 4 (fatal)"),
        ("nan_derivative", "me", "(dopri5) failed between t = 0.999 and 1 s (code -3)"),
    ],
)
@pytest.mark.filterwarnings("ignore:dopri5:UserWarning")  # scipy's, on the per-step loop's NaN
def test_a_failing_plant_ends_both_loops_with_the_same_line(tmp_path, monkeypatch, fault_fmu,
                                                            fault, interface, line):  # fmt: skip
    path = fault_scenario(tmp_path, fault_fmu(fault, interface), stop_time=2.0, mode="sampled",
                          period=0.001, controller_implementation="compiled")  # fmt: skip
    runs = both_loops(path, monkeypatch)
    assert runs["chunks"].status == "failed"
    assert line in runs["chunks"].message
    assert_same(runs)


@pytest.mark.parametrize("interface", INTERFACES)
def test_the_watchdog_counts_every_call_made_in_c(tmp_path, monkeypatch, interface):
    """Every fmi2DoStep, or every derivative and completed step, beats as in the per-step loop."""
    path = sampled(tmp_path, "paper.json", {"interface": interface}, substeps=2)
    counts = {}
    for loop in ("chunks", "per step"):
        if loop == "per step":
            monkeypatch.setenv(PER_STEP_ENV, "1")
        with heartbeat(1e9) as beating:
            simulate(load_scenario(path))
        counts[loop] = beating.count
    assert counts["chunks"] == counts["per step"] >= 2 * round(0.4 / H)


def test_chunks_grow_and_shrink_toward_their_wall_time_and_stay_in_bounds():
    assert next_chunk(64, 0.0) == 128
    assert next_chunk(64, 1.0) == 32
    assert next_chunk(1, 1.0) == 1
    assert next_chunk(MAX_CHUNK, 0.0) == MAX_CHUNK
    assert next_chunk(64, CHUNK_SECONDS) == 64


@pytest.mark.parametrize(
    ("call", "completing", "what", "function"),
    [
        (1, 0, "setting states", "fmi2SetTime"),
        (2, 0, "setting states", "fmi2SetContinuousStates"),
        (3, 0, "evaluating derivatives", "fmi2GetDerivatives"),
        (1, 1, "evaluating outputs", "fmi2SetTime"),
        (4, 1, "evaluating outputs", "fmi2GetReal"),
        (5, 1, "fmi2CompletedIntegratorStep", "fmi2CompletedIntegratorStep"),
    ],
)
def test_a_model_exchange_call_failing_in_c_is_worded_as_the_plants_methods_word_it(
    call, completing, what, function
):
    """The words of FmiFailure around the same call in ModelExchangePlant's methods."""

    class Plant:
        def raw_call_failure(self, what: str, function: str, status: int) -> tuple:
            return what, function, status

    failure = sampled_compiled.model_call_failure(Plant(), call, completing, 3)
    assert failure == (what, function, 3)
