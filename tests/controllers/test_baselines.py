"""Baseline controllers (known-sign PID, computed torque) and measurement noise on q."""

import json
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from fmu_ctrl.cli.main import main
from fmu_ctrl.controllers.baselines import KnownSignPID
from fmu_ctrl.controllers.nussbaum import nussbaum_function
from fmu_ctrl.controllers.nussbaum_pid import NussbaumPIDGains
from fmu_ctrl.controllers.rbf import RBFNetwork
from fmu_ctrl.scenario.baseline_config import nominal_arm
from fmu_ctrl.scenario.scenario import load_scenario
from fmu_ctrl.sim.master import build_controller, simulate

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "scenarios" / "paper.json"


def scenario_file(tmp_path: Path, controller: dict, stop_time: float = 2.0, **changes) -> Path:
    document = json.loads(PAPER.read_text())
    document["controller"] = controller
    document["simulation"]["stop_time"] = stop_time
    for key, value in changes.items():
        section, name = key.split("__")
        document[section][name] = value
    path = tmp_path / "scenario.json"
    path.write_text(json.dumps(document))
    return path


def two_link_reference(q, qd, p):
    """M, C qd and G of plant_fmu/src/two_link_arm.c, written out for two links."""
    a = p["m2"] * p["l1"] * p["lc2"] * math.cos(q[1])
    m = np.array([[p["I1"] + p["I2"] + p["m2"] * p["l1"] ** 2 + 2 * a, p["I2"] + a],
                  [p["I2"] + a, p["I2"]]])  # fmt: skip
    h = -p["m2"] * p["l1"] * p["lc2"] * math.sin(q[1])
    c = np.array([h * qd[1] * qd[0] + h * (qd[0] + qd[1]) * qd[1], -h * qd[0] ** 2])
    link2 = p["m2"] * p["lc2"] * p["g"] * math.cos(q[0] + q[1])
    link1 = (p["m1"] * p["lc1"] + p["m2"] * p["l1"]) * p["g"] * math.cos(q[0])
    g = np.array([link1 + link2, link2])
    return m, c, g


@pytest.mark.parametrize("q", [(0.3, -1.1), (2.0, 0.7), (-0.4, 3.0)])
def test_nominal_arm_matches_the_c_model(q):
    parameters = json.loads(PAPER.read_text())["plant"]["parameters"] | {"m2": 2.7, "l1": 0.9}
    arm = nominal_arm("TwoLinkArm", parameters)
    q, qd = np.array(q), np.array([0.8, -1.3])
    m, c, g = two_link_reference(q, qd, parameters)
    np.testing.assert_allclose(arm.mass_matrix(q), m, rtol=1e-12)
    np.testing.assert_allclose(arm.coriolis_torque(q, qd), c, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(arm.gravity_torque(q), g, rtol=1e-12)


def test_known_sign_pid_is_the_nussbaum_pid_with_n_frozen():
    # With alpha = 0 (no network) and N(zeta) < 0 held, the Nussbaum PID's u is d K Psi, d = +1,
    # K = -k_delta N(zeta).
    gains = NussbaumPIDGains(gamma=0.7, k_delta=3.0, alpha=0.0, adaptation_gain=1.0, sigma=0.0)
    rbf = RBFNetwork.evenly_spaced(4, (-1.0, 1.0), 1.0)
    from fmu_ctrl.controllers.nussbaum_pid import NussbaumPID

    nussbaum = NussbaumPID(2, gains, nussbaum_function("zeta2_cos"), rbf)
    zeta = math.sqrt(math.pi)  # N = pi cos(sqrt(pi)) < 0
    n_value = float(nussbaum_function("zeta2_cos")(zeta))
    known = KnownSignPID(2, gamma=0.7, gain=-3.0 * n_value, direction=1)
    xi_n = [0.1, -0.2, 0.0, 0.0, 0.0, 0.0, zeta]
    args = ([0.3, -0.1], [0.5, 0.2], [1.0, -1.0], [0.0, 0.1])
    u_n, _ = nussbaum.evaluate(xi_n, *args)
    u_k, dxi = known.evaluate([0.1, -0.2, 0.0], *args)
    np.testing.assert_allclose(u_k, u_n, rtol=1e-12)
    assert dxi[-1] == 0.0  # zeta stays 0
    terms = known.terms([0.1, -0.2, 0.0], *args)
    np.testing.assert_allclose(terms.u_p + terms.u_i + terms.u_d, terms.u, rtol=1e-12)


def test_known_sign_pid_takes_the_sign_of_kappa(tmp_path):
    controller = {"type": "known_sign_pid", "gamma": 0.5, "gain": 50.0}
    path = scenario_file(tmp_path, controller, plant__kappa=[[-1.0, 0.2], [0.0, -2.0]])
    scenario = load_scenario(path)
    assert build_controller(scenario).direction == -1
    result = simulate(scenario)
    assert result.status == "ok"
    # Told the wrong sign, it diverges: the direction is what the baseline assumes known.
    wrong = replace(scenario.controller.baseline, direction=1)
    scenario = replace(scenario, controller=replace(scenario.controller, baseline=wrong))
    assert simulate(scenario).status == "diverged"


def test_computed_torque_tracks_with_the_exact_model(tmp_path):
    controller = {"type": "computed_torque", "kp": 25.0, "kd": 10.0}
    path = scenario_file(tmp_path, controller, stop_time=4.0)
    result = simulate(load_scenario(path))
    assert result.status == "ok"
    e = np.abs([result.data["e[1]"][-1], result.data["e[2]"][-1]])
    assert np.all(e < 1e-3), e  # e(0) = 0.57 rad decays as exp(-5 t) (double pole)


@pytest.mark.parametrize(
    ("controller", "plant", "message"),
    [
        ({"type": "known_sign_pid", "gamma": 0.5, "gain": 5.0},
         {"kappa": [[1.0, 2.0], [3.0, -1.0]]}, "plant.kappa: has a symmetric part of mixed signs"),
        ({"type": "computed_torque", "kp": 1.0, "kd": 1.0},
         {"fmu": "vendor.fmu"}, "controller.type: computed_torque needs the nominal model"),
        ({"type": "known_sign_pid", "gamma": 0.5, "gain": 5.0, "alpha": 1.0},
         {}, "controller.alpha: not a key of controller.type known_sign_pid"),
        ({"type": "known_sign_pid", "gamma": 0.5}, {}, "controller.gain: required key is missing"),
    ],
)  # fmt: skip
def test_baselines_refuse_what_they_cannot_do(tmp_path, capsys, controller, plant, message):
    (tmp_path / "vendor.fmu").write_bytes(b"x")
    path = scenario_file(tmp_path, controller)
    document = json.loads(path.read_text())
    document["plant"].update(plant)
    path.write_text(json.dumps(document))
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and message in err, err


def test_measurement_noise_is_seeded_and_sampled_mode_only(tmp_path, capsys):
    controller = json.loads(PAPER.read_text())["controller"]
    sampled = {"mode": "sampled", "period": 0.01, "stop_time": 0.5, "output_interval": 0.01}
    path = scenario_file(tmp_path, controller, stop_time=0.5)
    document = json.loads(path.read_text())
    document["simulation"] = sampled
    runs = {}
    cases = [("none", None), ("a", {"std": 0.01, "seed": 1}), ("b", {"std": 0.01, "seed": 1}),
             ("c", {"std": 0.01, "seed": 2})]  # fmt: skip
    for label, noise in cases:
        if noise is not None:
            document["plant"]["measurement_noise"] = noise
        path.write_text(json.dumps(document))
        runs[label] = simulate(load_scenario(path)).data["q[1]"]
    assert np.array_equal(runs["a"], runs["b"])
    assert not np.array_equal(runs["a"], runs["c"])
    assert not np.array_equal(runs["a"], runs["none"])
    document["simulation"] = {"mode": "continuous", "stop_time": 0.5}
    path.write_text(json.dumps(document))
    assert main(["validate", str(path)]) == 2
    assert "plant.measurement_noise: needs simulation.mode" in capsys.readouterr().err
