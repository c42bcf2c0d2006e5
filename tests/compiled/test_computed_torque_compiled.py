"""The computed-torque baseline in C (ct_sampler.c) against the Python ComputedTorque: every term
to 1e-12 at every sample on the two- and three-link arms with a non-diagonal kappa, taken by
``auto`` in sampled mode, and run by the loop in C."""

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

from fmu_ctrl.compiled.computed_torque import CompiledComputedTorque
from fmu_ctrl.controllers.baselines import ComputedTorque
from fmu_ctrl.exceptions import InputError
from fmu_ctrl.scenario.scenario import load_scenario
from fmu_ctrl.sim.master import build_controller, simulate

TOLERANCE = 1e-12
KAPPAS = {"paper.json": [[1.2, 0.3], [-0.2, 0.9]],
          "three_link.json": [[1.1, 0.2, 0.0], [-0.3, 0.8, 0.1], [0.1, 0.0, 1.3]]}  # fmt: skip


def computed_torque(tmp_path: Path, base: str, implementation="auto", mode="sampled",
                    **simulation) -> Path:  # fmt: skip
    doc = json.loads((ROOT / "scenarios" / base).read_text())
    doc["controller"] = {"type": "computed_torque", "kp": 25.0, "kd": 10.0,
                         "nominal_parameters": {"m2": 2.3}}  # fmt: skip
    sampled = mode == "sampled"
    doc["plant"].update(interface="co_simulation" if sampled else "model_exchange",
                        kappa=KAPPAS[base])  # fmt: skip
    doc["simulation"] = {"mode": mode, "stop_time": 1.0, "output_interval": 0.01,
                         "controller_implementation": implementation, **simulation}  # fmt: skip
    if sampled:
        doc["simulation"]["period"] = 1e-3
    path = tmp_path / f"computed-torque-{len(list(tmp_path.iterdir()))}.json"
    path.write_text(json.dumps(doc))
    return path


@pytest.mark.parametrize("base", KAPPAS)
def test_every_term_equals_python_at_every_sample(tmp_path, base):
    """Both controllers see the same measurements (the arm moving fast at first)."""
    scenario = load_scenario(computed_torque(tmp_path, base))
    python = build_controller(scenario)
    assert isinstance(python, ComputedTorque)
    compiled = CompiledComputedTorque(python, scenario.reference, scenario.simulation.period,
                                      np.inf, np.inf)  # fmt: skip
    worst_terms, worst_xi, _ = c_terms_differences(scenario, python, compiled, 600)
    print(f"{base}: largest difference of a term {worst_terms:.3g}")
    assert worst_terms <= TOLERANCE and worst_xi == 0.0


@pytest.mark.parametrize("base", KAPPAS)
def test_auto_runs_it_compiled_and_the_rows_equal_python(tmp_path, base):
    paths = {key: computed_torque(tmp_path, base, key) for key in ("python", "auto")}
    python = python_and_auto_rows(paths, TOLERANCE)
    assert len(python) == 101 and np.max(np.abs(python["u[1]"])) > 1.0  # a command that acts


def test_the_loop_in_c_and_the_per_step_loop_write_the_same_csv(tmp_path, monkeypatch):
    path = computed_torque(tmp_path, "three_link.json", "compiled", substeps=2,
                           one_sample_delay=True)  # fmt: skip
    chunks, steps = loop_in_c_and_per_step_csv(path, monkeypatch)
    assert chunks == steps


def test_a_command_limit_stops_it_at_the_same_step_as_python(tmp_path):
    paths = {key: computed_torque(tmp_path, "paper.json", key, limits={"max_abs_u": 20.0})
             for key in ("python", "compiled")}  # fmt: skip
    ends = run_ends(paths)
    assert ends["python"] == ends["compiled"] and ends["python"][0] == "diverged"


def test_compiled_in_continuous_mode_says_it_has_no_c_twin_there(tmp_path):
    path = computed_torque(tmp_path, "paper.json", "compiled", mode="continuous")
    with pytest.raises(InputError, match="computed_torque in continuous mode"):
        simulate(load_scenario(path))


def test_it_takes_no_deployment_layer(tmp_path):
    scenario = load_scenario(computed_torque(tmp_path, "paper.json"))
    with pytest.raises(ValueError, match="ComputedTorque has no deployment layer"):
        CompiledComputedTorque(build_controller(scenario), scenario.reference, 1e-3, 1.0, 1.0,
                               deployment=object())  # fmt: skip
