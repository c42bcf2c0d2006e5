"""The known-sign PID baseline in C (kps_sampler.c) against the Python KnownSignPID: every term to
1e-12 at every sample, taken by ``auto`` in sampled mode, and run by the loop in C."""

import json
from pathlib import Path

import numpy as np
import pytest
from helpers import ROOT
from helpers.controller_runs import (
    c_terms_differences,
    loop_in_c_and_per_step_csv,
    python_and_auto_rows,
    run_ends,
)

from fmu_ctrl.compiled.known_sign import CompiledKnownSignPID
from fmu_ctrl.controllers.baselines import KnownSignPID
from fmu_ctrl.exceptions import InputError
from fmu_ctrl.scenario.scenario import load_scenario
from fmu_ctrl.sim.master import build_controller, simulate

TOLERANCE = 1e-12


def known_sign(tmp_path: Path, direction, kappa, implementation="auto", mode="sampled",
               interface="co_simulation", **simulation) -> Path:  # fmt: skip
    doc = json.loads((ROOT / "scenarios" / "paper.json").read_text())
    doc["controller"] = {"type": "known_sign_pid", "gamma": 0.8, "gain": 40.0}
    if direction is not None:
        doc["controller"]["direction"] = direction
    doc["plant"].update(interface=interface, kappa=kappa)
    doc["simulation"] = {"mode": mode, "period": 1e-3, "stop_time": 1.0, "output_interval": 0.01,
                         "controller_implementation": implementation, **simulation}  # fmt: skip
    path = tmp_path / f"known-sign-{len(list(tmp_path.iterdir()))}.json"
    path.write_text(json.dumps(doc))
    return path


SIGNS = [
    pytest.param(None, [[1.0, 0.0], [0.0, 1.0]], id="told-by-kappa"),
    pytest.param([1, -1], [[1.0, 0.0], [0.0, -1.0]], id="per-joint"),
    pytest.param(-1, [[-1.5, 0.2], [0.0, -0.8]], id="negative"),
]


@pytest.mark.parametrize(("direction", "kappa"), SIGNS)
def test_every_term_equals_python_at_every_sample(tmp_path, direction, kappa):
    """Both controllers see the same measurements; each keeps its own state over the run."""
    scenario = load_scenario(known_sign(tmp_path, direction, kappa))
    python = build_controller(scenario)
    assert isinstance(python, KnownSignPID)
    compiled = CompiledKnownSignPID(python, scenario.reference, scenario.simulation.period,
                                    np.inf, np.inf)  # fmt: skip
    worst_terms, worst_xi, _ = c_terms_differences(scenario, python, compiled, 400)
    assert worst_terms <= TOLERANCE and worst_xi <= TOLERANCE


@pytest.mark.parametrize(("direction", "kappa"), SIGNS)
def test_auto_runs_it_compiled_and_the_rows_equal_python(tmp_path, direction, kappa):
    paths = {key: known_sign(tmp_path, direction, kappa, key) for key in ("python", "auto")}
    assert len(python_and_auto_rows(paths, TOLERANCE)) == 101


def test_the_loop_in_c_and_the_per_step_loop_write_the_same_csv(tmp_path, monkeypatch):
    path = known_sign(tmp_path, [1, -1], [[1.0, 0.0], [0.0, -1.0]], "compiled", substeps=2,
                      one_sample_delay=True)  # fmt: skip
    chunks, steps = loop_in_c_and_per_step_csv(path, monkeypatch)
    assert chunks == steps


def test_a_wrong_sign_diverges_at_the_same_step_as_python(tmp_path):
    paths = {key: known_sign(tmp_path, [1, 1], [[1.0, 0.0], [0.0, -1.0]], key, stop_time=20.0,
                             limits={"max_abs_u": 200.0})
             for key in ("python", "compiled")}  # fmt: skip
    ends = run_ends(paths)
    assert ends["python"] == ends["compiled"] and ends["python"][0] == "diverged"


def test_compiled_in_continuous_mode_says_it_has_no_c_twin_there(tmp_path):
    path = known_sign(tmp_path, None, [[1.0, 0.0], [0.0, 1.0]], "compiled", mode="continuous",
                      interface="model_exchange")  # fmt: skip
    doc = json.loads(path.read_text())
    del doc["simulation"]["period"]
    path.write_text(json.dumps(doc))
    with pytest.raises(InputError, match="known_sign_pid in continuous mode"):
        simulate(load_scenario(path))
