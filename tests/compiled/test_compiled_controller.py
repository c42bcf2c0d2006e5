"""The compiled Nussbaum PID (controller_fmu/src) against the Python reference, step by step."""

import json
from pathlib import Path

import numpy as np
import pytest
from helpers import ROOT

from fmu_ctrl.compiled.controller import OK, CompiledController
from fmu_ctrl.fmu.plant import open_plant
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
    n = scenario.joints
    xi = python.initial_state().tolist()
    worst_u = worst_xi = 0.0
    steps = round(scenario.simulation.stop_time / h)
    with open_plant(scenario.plant, n, "sampled") as plant:
        for k in range(steps):
            t = k * h
            measured = plant.read_outputs()
            q, qd = measured[:n], measured[n : 2 * n]
            q_ref, qd_ref = scenario.reference.evaluate_floats(t)
            terms = python.terms(xi, q, qd, q_ref, qd_ref)
            compiled.q[:], compiled.qd[:] = q, qd
            assert compiled.sample(t) == OK
            c = compiled.terms[:]
            expected = [*q_ref, *qd_ref, *terms.e, *terms.e_dot, *terms.psi, *terms.u,
                        *terms.u_p, *terms.u_i, *terms.u_d, terms.zeta, terms.nussbaum,
                        terms.kappa_delta, terms.effective_gain, terms.psi_hat_norm]  # fmt: skip
            np.testing.assert_allclose(c, expected, rtol=0, atol=TOLERANCE)
            assert compiled.u[:] == c[5 * n : 6 * n]  # no delay: the command applied is u
            xi = [a + h * b for a, b in zip(xi, terms.state_derivative.tolist(), strict=True)]
            worst_u = max(worst_u, float(np.max(np.abs(np.array(c[5 * n : 6 * n]) - terms.u))))
            worst_xi = max(worst_xi, float(np.max(np.abs(np.array(compiled.xi[:]) - xi))))
            plant.set_inputs(terms.u.tolist())
            plant.do_step(t, h)
    assert worst_u <= TOLERANCE and worst_xi <= TOLERANCE
    assert abs(xi[-1]) > 0.0  # the run moved the Nussbaum argument: the comparison is not trivial
