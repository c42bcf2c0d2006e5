"""The computed-torque baseline's C(q, qd) qd in closed form, against central differences of
M(q) (the earlier way, kept here as a check) and the textbook two-link Lagrangian."""

import math

import numpy as np
import pytest

from fmu_ctrl.controllers.baselines import PlanarArm
from fmu_ctrl.scenario.baseline_config import nominal_arm

FOUR_LINKS = PlanarArm(masses=(4.0, 2.5, 1.2, 0.6), lengths=(0.9, 0.7, 0.5, 0.3),
                       centres=(0.4, 0.3, 0.26, 0.1), inertias=(1.1, 0.45, 0.12, 0.02),
                       friction=(0.0,) * 4, gravity=9.81)  # fmt: skip
ARMS = {"TwoLinkArm": nominal_arm("TwoLinkArm", {}),
        "ThreeLinkArm": nominal_arm("ThreeLinkArm", {}), "four rods": FOUR_LINKS}  # fmt: skip


def central_differences(arm: PlanarArm, q: np.ndarray, qd: np.ndarray, step: float = 1e-6):
    """C(q, qd) qd with dM/dq_k = (M(q + h e_k) - M(q - h e_k)) / 2h."""
    n = len(q)
    dm = []
    for k in range(n):
        e = np.zeros(n)
        e[k] = step
        dm.append((arm.mass_matrix(q + e) - arm.mass_matrix(q - e)) / (2 * step))
    m_dot = sum(d * v for d, v in zip(dm, qd, strict=True))
    return m_dot @ qd - 0.5 * np.array([qd @ d @ qd for d in dm])


@pytest.mark.parametrize("name", ARMS)
def test_closed_form_agrees_with_central_differences(name):
    arm = ARMS[name]
    n = len(arm.masses)
    rng = np.random.default_rng(7)
    for _ in range(20):
        q, qd = rng.uniform(-math.pi, math.pi, n), rng.uniform(-3.0, 3.0, n)
        closed = arm.coriolis_torque(q, qd)
        scale = float(np.max(np.abs(closed)))
        assert scale > 1e-3  # not a trivial comparison
        np.testing.assert_allclose(closed, central_differences(arm, q, qd), rtol=0,
                                   atol=1e-8 * scale)  # fmt: skip


@pytest.mark.parametrize("name", ARMS)
def test_each_derivative_of_m_agrees_with_central_differences(name):
    arm, step = ARMS[name], 1e-6
    n = len(arm.masses)
    q = np.linspace(-1.3, 2.1, n)
    for k, derivative in enumerate(arm.mass_matrix_derivatives(q)):
        e = np.zeros(n)
        e[k] = step
        numeric = (arm.mass_matrix(q + e) - arm.mass_matrix(q - e)) / (2 * step)
        np.testing.assert_allclose(derivative, numeric, rtol=0, atol=1e-8)
        assert np.array_equal(derivative, derivative.T)


def test_two_links_equal_the_textbook_christoffel_form():
    """Spong's C(q, qd) with h = -m2 l1 lc2 sin q2: C = [[h qd2, h (qd1 + qd2)], [-h qd1, 0]]."""
    m1, m2, l1, lc1, lc2 = 3.0, 1.7, 0.8, 0.35, 0.42
    arm = PlanarArm((m1, m2), (l1, 0.9), (lc1, lc2), (0.4, 0.2), (0.0, 0.0), 9.81)
    rng = np.random.default_rng(3)
    for _ in range(20):
        q, qd = rng.uniform(-math.pi, math.pi, 2), rng.uniform(-4.0, 4.0, 2)
        h = -m2 * l1 * lc2 * math.sin(q[1])
        c = np.array([[h * qd[1], h * (qd[0] + qd[1])], [-h * qd[0], 0.0]])
        np.testing.assert_allclose(arm.coriolis_torque(q, qd), c @ qd, rtol=1e-13, atol=1e-13)
