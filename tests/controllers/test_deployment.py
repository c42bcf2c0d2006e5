"""The deployment layer (issue 10): guard, anti-windup, limits, and the layer-off identity.

Short runs only; the 60 s table is ``benchmarks/robustness_table.py``.
"""

import json
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from helpers import ROOT

from fmu_ctrl.cli.main import main
from fmu_ctrl.controllers.deployment import DeployedController, Deployment, applied_fraction
from fmu_ctrl.controllers.nussbaum_pid import NussbaumPID
from fmu_ctrl.outputs.write import summary_document
from fmu_ctrl.scenario.scenario import load_scenario
from fmu_ctrl.sim.master import build_controller, simulate

GOLDEN = Path(__file__).resolve().parents[1] / "data" / "sampled_layer_off.json"
KAPPA_NEG = ROOT / "scenarios" / "paper_kappa_neg.json"
DEPLOYED = ROOT / "scenarios" / "deployed.json"


def sampled(path: Path, period: float, stop: float, interface: str | None = None, **layer):
    """Return the scenario at `path` in sampled mode, with the layer `layer` describes, if any."""
    s = load_scenario(path)
    plant = s.plant if interface is None else replace(s.plant, interface=interface)
    deployment = Deployment(**layer) if layer else None
    return replace(
        s,
        plant=plant,
        controller=replace(s.controller, deployment=deployment),
        simulation=replace(s.simulation, mode="sampled", period=period, stop_time=stop),
    )


@pytest.mark.parametrize("case", ["me_1ms", "cs_02ms"])
def test_layer_off_reproduces_the_code_before_the_layer(case, plant_fmu_path):
    """kappa = -I sampled, no deployment block: q, u, zeta as recorded before the layer existed."""
    golden = json.loads(GOLDEN.read_text())[case]
    interface = None if golden["interface"] == "model_exchange" else golden["interface"]
    result = simulate(sampled(KAPPA_NEG, golden["period"], golden["stop_time"], interface))
    assert result.status == "ok"
    assert result.bounds is None
    assert "u_cmd[1]" not in result.data.dtype.names
    for column in ("time", "q[1]", "q[2]", "u[1]", "u[2]", "zeta"):
        np.testing.assert_allclose(result.data[column], golden[column], rtol=0, atol=1e-12)


def stepped(deployment: Deployment, bound: float, steps: int, psi_scale: float = 1.0):
    """Step the paper's controller through the layer against a fixed, growing error."""
    scenario = load_scenario(KAPPA_NEG)
    controller: NussbaumPID = build_controller(scenario)
    law = DeployedController(controller, deployment, 1e-3, bound)
    xi = controller.initial_state().tolist()
    xi[-1] = 16.0  # a lobe of N with |N| ~ 250: the law asks for a large gain
    history = []
    for k in range(steps):
        t = k * 1e-3
        q = [psi_scale * (1.0 + 0.001 * k), -psi_scale]
        u, xi_next = law.step(t, xi, q, [0.0, 0.0], [0.0, 0.0], [0.0, 0.0])
        history.append((u, law.row(), list(xi), xi_next))
        xi = xi_next
    return law, history


def test_guard_holds_the_applied_gain_at_its_bound():
    """K applied never exceeds the bound, and the guard reports when it acts."""
    bound = 20.0
    law, history = stepped(Deployment(gain_guard_margin=0.5), bound, 200)
    applied = [row[-1] for _, row, _, _ in history]
    assert max(applied) <= bound * (1 + 1e-12)
    assert law.counts.guard > 0, "the test must drive the law above the bound"
    for _, row, _, _ in history:
        if row[-2]:  # guard active: u is the law's command scaled to K = bound
            assert math.isclose(row[-1], bound, rel_tol=1e-12)
    without, free = stepped(Deployment(), math.inf, 200)
    assert max(row[-1] for _, row, _, _ in free) > 5 * bound


@pytest.mark.parametrize("scheme", ["conditional", "freeze"])
def test_anti_windup_keeps_zeta_and_the_integral_bounded_while_saturated(scheme):
    """At a 1 N m limit the plain clip winds zeta and the integral up; the layer does not."""
    limited = {"u_max": (1.0, 1.0)}
    plain, plain_history = stepped(Deployment(anti_windup="none", **limited), math.inf, 300, 3.0)
    law, history = stepped(Deployment(anti_windup=scheme, **limited), math.inf, 300, 3.0)
    assert all(abs(v) <= 1.0 for u, *_ in history for v in u)
    zeta_plain = plain_history[-1][3][-1] - 16.0
    zeta_layer = history[-1][3][-1] - 16.0
    assert zeta_layer < 0.05 * zeta_plain
    integral_plain = max(abs(v) for v in plain_history[-1][3][:2])
    integral_layer = max(abs(v) for v in history[-1][3][:2])
    assert integral_layer < 0.5 * integral_plain


def test_applied_fraction():
    assert applied_fraction([2.0, 0.0], [1.0, 0.0]) == 0.5
    assert applied_fraction([0.0, 0.0], [0.0, 0.0]) == 1.0
    assert applied_fraction([1.0, 1.0], [1.0, 1.0]) == 1.0


def test_rate_limit_bounds_the_change_per_step():
    law, history = stepped(Deployment(rate_max=(100.0, 100.0)), math.inf, 50, 3.0)
    last = [0.0, 0.0]
    for u, *_ in history:
        assert all(abs(a - b) <= 100.0 * 1e-3 * (1 + 1e-12) for a, b in zip(u, last, strict=True))
        last = u
    assert sum(law.counts.rate_limited) > 0


def deployed_document(**changes) -> dict:
    """Return scenarios/deployed.json as a document, its deployment block updated by `changes`."""
    doc = json.loads(DEPLOYED.read_text())
    doc["controller"]["deployment"].update(changes)
    return doc


def continuous_document() -> dict:
    doc = deployed_document()
    doc["simulation"] = {"mode": "continuous", "stop_time": 1.0}
    doc["plant"].pop("interface")
    return doc


def vendor_without_inertia(tmp_path: Path) -> dict:
    doc = deployed_document()
    fmu = tmp_path / "vendor.fmu"
    fmu.write_bytes(b"")
    doc["plant"]["fmu"] = str(fmu)
    return doc


@pytest.mark.parametrize(
    ("make", "field"),
    [
        (lambda _: deployed_document(u_max=[150.0]), "controller.deployment.u_max: has 1 values"),
        (lambda _: deployed_document(rate_max=-1), "controller.deployment.rate_max"),
        (lambda _: deployed_document(gain_guard_margin=2), "deployment.gain_guard_margin"),
        (lambda _: deployed_document(anti_windup="clamp"), "controller.deployment.anti_windup"),
        (lambda _: deployed_document(soft_start="1s"), "controller.deployment.soft_start"),
        (lambda _: continuous_document(), 'controller.deployment: needs simulation.mode "sampled"'),
        (vendor_without_inertia, "controller.deployment.gain_guard_margin: needs design.inertia"),
    ],
)
def test_bad_deployment_block_exits_2_with_one_line(tmp_path, capsys, make, field):
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(make(tmp_path)))
    assert main(["validate", str(path)]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and str(path) in lines[0] and field in lines[0], lines


def test_deployed_scenario_tracks_at_1khz_within_the_limit(plant_fmu_path):
    """scenarios/deployed.json (kappa = -I, 1 kHz, 150 N m), 20 s: bounded, limited, converging.

    The full 60 s run ends with max |e| over the last 10 s of [0.065, 0.0045] rad
    (docs/deployment.md); here the error over 15-20 s must already be below
    0.3 rad, and the summary must say how long each bound acted.
    """
    scenario = load_scenario(DEPLOYED)
    scenario = replace(scenario, simulation=replace(scenario.simulation, stop_time=20.0))
    result = simulate(scenario)
    assert result.status == "ok", result.message
    data = result.data
    tail = data["time"] >= 15.0
    for i in (1, 2):
        assert np.max(np.abs(data[f"u[{i}]"])) <= 150.0
        assert np.max(np.abs(data[f"e[{i}]"][tail])) < 0.3
    assert np.max(data["K_applied"]) <= result.bounds["K_bound"] * (1 + 1e-12)
    summary = summary_document(result, scenario)["deployment"]
    assert 0.0 < summary["fraction_of_steps"]["guard_active"] < 1.0
    assert summary["K_bound"] == pytest.approx(0.5 * 274.771, rel=1e-5)


def test_zeta_torque_scale_slows_zeta_as_a_limit_would_without_limiting_u():
    """U = 1 N m: u is not limited, zeta moves U / max|u| times as fast as without it."""
    law, history = stepped(Deployment(zeta_torque_scale=1.0), math.inf, 50, 3.0)
    free, free_history = stepped(Deployment(), math.inf, 50, 3.0)
    u, _, xi, xi_next = history[0]
    u_free, _, xi_free, xi_free_next = free_history[0]
    assert u == u_free and max(map(abs, u)) > 10.0
    step, free_step = xi_next[-1] - xi[-1], xi_free_next[-1] - xi_free[-1]
    assert step == pytest.approx(free_step / max(map(abs, u)), rel=1e-12)


def test_zeta_torque_scale_does_not_compound_with_a_limit_at_the_same_torque():
    """With a limit at U already slowing zeta by the applied fraction, U adds nothing."""
    limit = {"u_max": (1.0, 1.0), "anti_windup": "conditional"}
    _, scaled = stepped(Deployment(zeta_torque_scale=1.0, **limit), math.inf, 1, 3.0)
    _, clipped = stepped(Deployment(**limit), math.inf, 1, 3.0)
    (u, _, xi, xi_next), (_, _, xi_c, xi_c_next) = scaled[0], clipped[0]
    assert max(map(abs, u)) == 1.0
    assert xi_next[-1] - xi[-1] == pytest.approx(xi_c_next[-1] - xi_c[-1], rel=1e-12)


@pytest.mark.parametrize("psi_scale", [0.01, 3.0])
def test_zeta_dead_zone_rests_zeta_below_it_and_scales_its_drive_above(psi_scale):
    """zeta's drive |Psi|^2 becomes max(0, |Psi|^2 - delta^2); psi_hat and u are unchanged."""
    delta = 0.1
    _, zoned = stepped(Deployment(zeta_dead_zone=delta), math.inf, 1, psi_scale)
    _, free = stepped(Deployment(), math.inf, 1, psi_scale)
    (u, _, xi, xi_next), (u_free, _, xi_free, xi_free_next) = zoned[0], free[0]
    assert u == u_free and xi_next[:-1] == xi_free_next[:-1]
    gamma = load_scenario(KAPPA_NEG).controller.gains.gamma
    psi_sq = 2 * (2 * gamma * psi_scale) ** 2  # Psi = 2 gamma e at the first step, e = (-s, s)
    free_step = xi_free_next[-1] - xi_free[-1]
    assert free_step > 0.0
    expected = max(0.0, 1.0 - delta**2 / psi_sq) * free_step
    assert xi_next[-1] - xi[-1] == pytest.approx(expected, rel=1e-9, abs=1e-15)


@pytest.mark.parametrize("release", [None, 4.0])
def test_freeze_release_lets_zeta_go_when_psi_grows_at_the_guard(release):
    """At the guard zeta is frozen; with freeze_release it moves once |Psi|^2 has grown r-fold."""
    controller: NussbaumPID = build_controller(load_scenario(KAPPA_NEG))
    law = DeployedController(controller, Deployment(freeze_release=release), 1e-3, 1.0)
    xi = controller.initial_state().tolist()
    xi[-1] = 16.0
    zetas = []
    for k in range(20):
        size = 1.0 if k < 10 else 3.0  # |Psi|^2 grows 9-fold at step 10
        _, xi = law.step(k * 1e-3, xi, [size, -size], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0])
        assert law.row()[-2] == 1.0, "the guard must act at every step"
        zetas.append(xi[-1])
    assert zetas[:10] == [16.0] * 10
    if release is None:
        assert zetas[10:] == [16.0] * 10
    else:
        assert all(b > a for a, b in zip(zetas[9:], zetas[10:], strict=False))
