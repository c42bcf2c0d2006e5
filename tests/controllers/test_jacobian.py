"""The analytic Jacobian of continuous mode against finite differences of the right-hand side."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from helpers.jacobians import central_jacobian, point

from fmu_ctrl.controllers.jacobian import controller_jacobian, nussbaum_slope
from fmu_ctrl.controllers.nussbaum import NUSSBAUM_FUNCTIONS
from fmu_ctrl.controllers.nussbaum_pid import NussbaumPID
from fmu_ctrl.controllers.rbf import RBFNetwork
from fmu_ctrl.fmu.plant import open_plant
from fmu_ctrl.scenario.scenario import load_scenario
from fmu_ctrl.sim.continuous import ClosedLoop
from fmu_ctrl.sim.master import build_controller, simulate

ROOT = Path(__file__).resolve().parents[2]
PAPER = load_scenario(ROOT / "scenarios" / "paper.json")


@pytest.mark.parametrize("name", [*NUSSBAUM_FUNCTIONS, "unregistered"])
@pytest.mark.parametrize("joints", [2, 3])
def test_controller_jacobian_matches_differences(name, joints):
    function = NUSSBAUM_FUNCTIONS.get(name) or (lambda z: np.sinh(z) * np.cos(z))
    rbf = RBFNetwork.evenly_spaced(7, (-2.0, 2.0), 1.5)  # nodes near the point: phi not ~0
    c = NussbaumPID(joints, PAPER.controller.gains, function, rbf)
    n = joints
    for seed in range(3):
        xi, q, qd, q_ref, qd_ref = point(c, seed)

        def stacked(q=q, qd=qd, xi=xi, q_ref=q_ref, qd_ref=qd_ref):
            u, dxi = c.command_and_derivative(xi, q, qd, q_ref, qd_ref)
            return np.concatenate((u, dxi))

        jac = controller_jacobian(c, xi, q, qd, q_ref, qd_ref)
        for analytic, wrt, x in (
            (np.vstack((jac.du_dq, jac.dxi_dq)), lambda v: stacked(q=v), q),
            (np.vstack((jac.du_dqd, jac.dxi_dqd)), lambda v: stacked(qd=v), qd),
            (np.vstack((jac.du_dxi, jac.dxi_dxi)), lambda v: stacked(xi=v), xi),
        ):
            numeric = central_jacobian(wrt, x)
            scale = np.abs(numeric).max()
            np.testing.assert_allclose(analytic, numeric, rtol=1e-5, atol=1e-6 * scale)
        assert jac.du_dq.shape == (n, n) and jac.dxi_dxi.shape == (c.state_size,) * 2


@pytest.mark.parametrize("name", NUSSBAUM_FUNCTIONS)
def test_nussbaum_slopes(name):
    function = NUSSBAUM_FUNCTIONS[name]
    slope = nussbaum_slope(function)
    for z in (-4.3, -0.7, 0.0, 0.2, 1.0, 3.9):
        h = 1e-6 * max(1.0, abs(z))
        expected = (float(function(z + h)) - float(function(z - h))) / (2 * h)
        assert slope(z) == pytest.approx(expected, rel=1e-6, abs=1e-8)


def test_closed_loop_jacobian_matches_differences_of_the_rhs(plant_fmu_path):
    """FMU columns by forward differences, controller blocks in closed form, chained."""
    c = build_controller(PAPER)
    with open_plant(PAPER.plant, 2, "continuous") as plant:
        loop = ClosedLoop(plant, c, PAPER.reference)
        assert loop.has_jacobian
        y0 = loop.initial_state()
        rng = np.random.default_rng(7)
        for t in (0.0, 0.37, 2.5):
            y = y0 + rng.normal(size=y0.size) * 0.2
            analytic = loop.jacobian(t, y)
            numeric = central_jacobian(lambda v, t=t: loop.derivative(t, v), y)
            scale = np.abs(numeric).max()
            # forward differences of the FMU columns: agreement to ~sqrt(eps) of the largest entry
            np.testing.assert_allclose(analytic, numeric, rtol=1e-4, atol=1e-6 * scale)


def test_jacobian_leaves_a_short_run_within_tolerance(plant_fmu_path, monkeypatch):
    """With the analytic Jacobian and with scipy's differences: one trajectory, to tolerance.

    BDF uses its Jacobian from the first step (LSODA only once it finds the loop stiff).
    """
    simulation = dataclasses.replace(
        PAPER.simulation, stop_time=1.0, solver="BDF", rtol=1e-8, atol=1e-10
    )
    scenario = dataclasses.replace(PAPER, simulation=simulation)
    ours = simulate(scenario)
    monkeypatch.setattr(ClosedLoop, "has_jacobian", property(lambda self: False))
    theirs = simulate(scenario)
    assert ours.status == theirs.status == "ok" and ours.solver_stats["njev"] > 0
    for name in ("q[1]", "q[2]"):
        np.testing.assert_allclose(ours.data[name], theirs.data[name], rtol=0, atol=1e-5)
    # scipy differences every state (27 RHS per Jacobian); ours costs no RHS evaluation
    assert ours.solver_stats["nfev"] < theirs.solver_stats["nfev"]
