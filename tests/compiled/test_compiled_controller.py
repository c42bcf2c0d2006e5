"""The compiled Nussbaum PID (controller_fmu/src) against the Python reference, step by step."""

import json
from pathlib import Path

import numpy as np
import pytest
from helpers import ROOT
from helpers.controller_runs import c_terms_differences

from fmu_ctrl.compiled.controller import CompiledController
from fmu_ctrl.scenario.scenario import load_scenario
from fmu_ctrl.sim.master import build_controller

TOLERANCE = 1e-12


def sampled_scenario(tmp_path: Path, base: str, nodes: int, nussbaum: str, stop_time: float):
    doc = json.loads((ROOT / "scenarios" / base).read_text())
    doc["controller"]["nussbaum"] = nussbaum
    doc["plant"]["interface"] = "co_simulation"
    doc["controller"]["rbf"]["nodes"] = nodes
    doc["simulation"] = {"mode": "sampled", "period": 2e-4, "stop_time": stop_time,
                         "output_interval": 0.01}  # fmt: skip
    path = tmp_path / f"{base}-{nodes}-{nussbaum}.json"
    path.write_text(json.dumps(doc))
    return load_scenario(path)


@pytest.mark.parametrize(
    ("base", "nodes", "nussbaum", "stop_time"),
    [
        ("paper.json", 20, "zeta2_cos", 0.6),
        ("paper.json", 7, "zeta_cos_sqrt", 0.3),
        ("paper.json", 33, "exp_cos", 0.3),
        ("three_link.json", 20, "zeta2_cos", 0.4),
        ("three_link.json", 5, "zeta_cos_sqrt", 0.3),
    ],
)
def test_compiled_controller_equals_python_at_every_sample(tmp_path, base, nodes, nussbaum,
                                                           stop_time):  # fmt: skip
    """Both controllers see the same measurements; each keeps its own state over the run."""
    scenario = sampled_scenario(tmp_path, base, nodes, nussbaum, stop_time)
    python = build_controller(scenario)
    h = scenario.simulation.period
    compiled = CompiledController(python, scenario.reference, h, np.inf, np.inf)
    steps = round(scenario.simulation.stop_time / h)
    worst_terms, worst_xi, xi = c_terms_differences(scenario, python, compiled, steps)
    assert worst_terms <= TOLERANCE and worst_xi <= TOLERANCE
    assert abs(xi[-1]) > 0.0  # the run moved the Nussbaum argument: the comparison is not trivial
