"""The compiled sampled loop run in C in chunks of steps: the same results.csv, byte for byte, as
the per-step compiled loop, and the same ending when a limit or the plant stops a run."""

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


def sampled(tmp_path: Path, base: str, plant: dict | None = None, **simulation) -> Path:
    """`base` in sampled mode on the co-simulation arm, compiled controller."""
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
    chunks, steps = runs["chunks"], runs["per step"]
    assert chunks.controller_implementation == steps.controller_implementation == "compiled"
    assert results_csv(chunks.data) == results_csv(steps.data)
    assert (chunks.status, chunks.message) == (steps.status, steps.message)
    assert chunks.end_time == steps.end_time and chunks.solver_stats == steps.solver_stats
    assert chunks.bounds == steps.bounds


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
def test_loop_in_c_writes_the_per_step_loops_results_csv(tmp_path, monkeypatch, base, plant,
                                                         simulation):  # fmt: skip
    runs = both_loops(sampled(tmp_path, base, plant, **simulation), monkeypatch)
    assert runs["chunks"].status == "ok", runs["chunks"].message
    assert len(runs["chunks"].data) > 10
    assert_same(runs)


def test_the_loop_in_c_is_the_one_that_runs(tmp_path, monkeypatch):
    """With the per-step loops broken, a run on the co-simulation arm still completes."""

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
    result = simulate(load_scenario(sampled(tmp_path, "paper.json")))
    assert result.status == "ok" and len(calls) < round(0.4 / H) / 10  # whole chunks per call


@pytest.mark.parametrize(
    "limits",
    [{"max_abs_u": 0.2}, {"max_zeta": 0.5}, {"max_abs_q": 1.0}],
    ids=["command", "zeta", "row"],
)
def test_a_broken_limit_ends_both_loops_at_the_same_step_with_the_same_rows(
    tmp_path, monkeypatch, limits
):
    path = sampled(tmp_path, "paper.json", stop_time=3.0, output_interval=0.01, limits=limits)
    runs = both_loops(path, monkeypatch)
    assert runs["chunks"].status == "diverged", runs["chunks"].message
    assert_same(runs)


@pytest.mark.parametrize(
    ("fault", "line"), [("nan_output", "q[2]"), ("discard", "fmi2DoStep"), ("fatal", "fmi2DoStep")]
)
def test_a_failing_plant_ends_both_loops_with_the_same_line(tmp_path, monkeypatch, fault_fmu,
                                                            fault, line):  # fmt: skip
    path = fault_scenario(tmp_path, fault_fmu(fault, "cs"), stop_time=2.0, mode="sampled",
                          period=0.001, controller_implementation="compiled")  # fmt: skip
    runs = both_loops(path, monkeypatch)
    assert runs["chunks"].status == "failed"
    assert line in runs["chunks"].message
    assert_same(runs)


def test_the_watchdog_counts_every_do_step_made_in_c(tmp_path, monkeypatch):
    path = sampled(tmp_path, "paper.json", substeps=2)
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
