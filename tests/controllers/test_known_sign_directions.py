"""The known-sign PID told one sign per joint: u_i = d_i K Psi_i, and its signs from kappa."""

import json
from pathlib import Path

import numpy as np
import pytest
from helpers import PAPER

from fmu_ctrl.cli.main import main
from fmu_ctrl.controllers.baselines import KnownSignPID
from fmu_ctrl.exceptions import InputError
from fmu_ctrl.scenario.scenario import load_scenario
from fmu_ctrl.sim.master import build_controller, simulate

ARGS = ([0.1, -0.2], [0.5, 0.2], [1.0, -1.0], [0.0, 0.1])  # q, qd, q_ref, qd_ref
XI = [0.3, -0.4, 0.0]  # int e (two joints), zeta


def scenario_path(tmp_path: Path, kappa: list, stop_time: float = 2.0, **controller) -> Path:
    document = json.loads(PAPER.read_text())
    document["controller"] = {"type": "known_sign_pid", "gamma": 0.5, "gain": 200.0} | controller
    document["plant"]["kappa"] = kappa
    document["simulation"]["stop_time"] = stop_time
    document["output"] = {"directory": str(tmp_path / "out"), "figures": False}
    path = tmp_path / "known_sign.json"
    path.write_text(json.dumps(document))
    return path


def test_each_joint_gets_its_own_sign():
    mixed = KnownSignPID(2, gamma=0.7, gain=3.0, direction=[1, -1])
    plus = KnownSignPID(2, gamma=0.7, gain=3.0, direction=1)
    minus = KnownSignPID(2, gamma=0.7, gain=3.0, direction=-1)
    u, dxi = mixed.evaluate(XI, *ARGS)
    assert u == [plus.evaluate(XI, *ARGS)[0][0], minus.evaluate(XI, *ARGS)[0][1]]
    assert dxi == plus.evaluate(XI, *ARGS)[1]  # the integral of e does not depend on the signs
    terms = mixed.terms(XI, *ARGS)
    np.testing.assert_allclose(terms.u_p + terms.u_i + terms.u_d, terms.u, rtol=1e-12)
    np.testing.assert_array_equal(terms.u, u)
    assert terms.nussbaum == -1.0  # the recorded N is -d_1 when the signs are mixed
    assert mixed.direction == (1, -1) and mixed.directions == (1, -1)


def test_one_sign_as_a_list_is_the_uniform_direction():
    listed = KnownSignPID(2, gamma=0.7, gain=3.0, direction=[-1, -1])
    assert listed.direction == -1
    assert listed.evaluate(XI, *ARGS) == KnownSignPID(2, 0.7, 3.0, -1).evaluate(XI, *ARGS)
    assert listed.terms(XI, *ARGS).nussbaum == 1.0


@pytest.mark.parametrize("direction", [[1], [1, -1, 1], [1, 0], [True, -1], 2])
def test_signs_that_do_not_fit_are_refused(direction):
    with pytest.raises(InputError, match="direction"):
        KnownSignPID(2, gamma=0.5, gain=1.0, direction=direction)


@pytest.mark.parametrize(
    ("kappa", "told"),
    [
        ([[1.0, 0.0], [0.0, -1.0]], (1, -1)),
        ([[-2.0, 0.0], [0.0, 0.5]], (-1, 1)),
        ([[0.7, 0.0], [0.0, 1.9]], 1),
        ([[-0.7, 0.0], [0.0, -1.9]], -1),
        ([[2.0, 0.3], [0.2, 1.5]], 1),  # definite, not diagonal: one sign as before
        ([[-1.5, -0.2], [-0.1, -0.8]], -1),
    ],
)
def test_the_signs_are_taken_from_kappa(tmp_path, kappa, told):
    controller = build_controller(load_scenario(scenario_path(tmp_path, kappa)))
    assert controller.direction == told


def test_a_given_direction_wins_over_kappa(tmp_path):
    path = scenario_path(tmp_path, [[1.0, 0.0], [0.0, -1.0]], direction=[-1, 1])
    assert build_controller(load_scenario(path)).direction == (-1, 1)


@pytest.mark.parametrize(
    ("kappa", "controller", "message"),
    [
        ([[1.0, 0.2], [0.0, -1.0]], {}, "plant.kappa: has a symmetric part of mixed signs"),
        ([[0.0, 1.0], [1.0, 0.0]], {}, "plant.kappa: has a symmetric part of mixed signs"),
        ([[1.0, 0.0], [0.0, -1.0]], {"direction": [1, -1, 1]},
         "controller.direction: has 3 signs for 2 joints"),
        ([[1.0, 0.0], [0.0, -1.0]], {"direction": [1]}, "controller.direction: has 1 signs"),
        ([[1.0, 0.0], [0.0, -1.0]], {"direction": [1, 0]}, "controller.direction[1]: 0 is not"),
        ([[1.0, 0.0], [0.0, -1.0]], {"direction": []}, "controller.direction: [] should be"),
        ([[1.0, 0.0], [0.0, -1.0]], {"direction": 0}, "controller.direction: 0 is not one of"),
        ([[1.0, 0.0], [0.0, -1.0]], {"direction": "x"}, "controller.direction: expected"),
    ],
)  # fmt: skip
def test_bad_directions_are_one_line_and_status_2(tmp_path, capsys, kappa, controller, message):
    assert main(["validate", str(scenario_path(tmp_path, kappa, **controller))]) == 2
    out, err = capsys.readouterr()
    assert out == "" and len(err.splitlines()) == 1 and message in err, err


def test_a_mixed_kappa_that_is_not_diagonal_runs_when_told(tmp_path, capsys):
    path = scenario_path(tmp_path, [[1.0, 0.2], [0.0, -1.0]], direction=[1, -1])
    assert main(["validate", str(path)]) == 0
    assert build_controller(load_scenario(path)).direction == (1, -1)


def test_told_its_signs_it_tracks_mixed_signs_and_one_sign_diverges(tmp_path):
    path = scenario_path(tmp_path, [[1.0, 0.0], [0.0, -1.0]], stop_time=10.0)
    result = simulate(load_scenario(path))
    assert result.status == "ok"
    last = result.data["time"] >= 9.0
    assert max(np.abs(result.data[f"e[{i}]"][last]).max() for i in (1, 2)) < 0.1
    assert np.all(result.data["N"] == -1.0)  # -d_1
    wrong = scenario_path(tmp_path, [[1.0, 0.0], [0.0, -1.0]], stop_time=10.0, direction=1)
    assert simulate(load_scenario(wrong)).status == "diverged"


def test_simulate_writes_the_summary_of_a_known_sign_run(tmp_path, capsys):
    # The summary's gain window reads the linked gains: the known-sign PID's K is k_Delta.
    path = scenario_path(tmp_path, [[1.0, 0.0], [0.0, -2.0]], stop_time=0.5)
    assert main(["simulate", str(path), "--quiet"]) == 0
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["gain_window"]["K_min"] == pytest.approx(5.76261 * 0.5 / 2, rel=1e-5)
