import math

import numpy as np
import pytest

from fmu_ctrl.controllers.nussbaum import zeta2_cos
from fmu_ctrl.controllers.nussbaum_pid import NussbaumPID, NussbaumPIDGains
from fmu_ctrl.controllers.rbf import RBFNetwork

# One joint, two RBF nodes at 0 and 1, width 1: small enough to work out by hand.
GAINS = NussbaumPIDGains(gamma=0.5, k_delta=0.1, alpha=2.0, adaptation_gain=3.0, sigma=0.1)
RBF = RBFNetwork.evenly_spaced(2, (0.0, 1.0), 1.0)
Q, QD, Q_REF, QD_REF = 0.2, -0.1, 0.5, 0.3
XI = np.array([0.4, 0.1, -0.2, 1.0])  # integral of e, psi_hat (2), zeta

# e = 0.3, e_dot = 0.4, Psi = 2*0.5*0.3 + 0.25*0.4 + 0.4 = 0.8, x = [0.3, 0.4, 0.2, 0.8]
# ||x - 0||^2 = 0.93, ||x - 1||^2 = 1.53
PHI = np.array([math.exp(-0.465), math.exp(-0.765)])
KAPPA = -2.0 * (0.1 * PHI[0] - 0.2 * PHI[1])
N1 = math.cos(1.0)


def controller() -> NussbaumPID:
    return NussbaumPID(1, GAINS, zeta2_cos, RBF)


def evaluate():
    return controller().command_and_derivative(
        XI, np.array([Q]), np.array([QD]), np.array([Q_REF]), np.array([QD_REF])
    )


def test_state_layout_and_initial_state():
    c = NussbaumPID(2, GAINS, zeta2_cos, RBFNetwork.evenly_spaced(20, (-12.5, 12.5), 1.0), 0.7)
    assert c.state_size == 2 + 20 + 1
    xi0 = c.initial_state()
    assert xi0[:-1].tolist() == [0.0] * 22 and xi0[-1] == 0.7


def test_command_matches_hand_computation():
    u, _ = evaluate()
    assert u == pytest.approx([-(0.1 + KAPPA) * N1 * 0.8], rel=1e-14)


def test_integral_law_is_the_error():
    _, dxi = evaluate()
    assert dxi[0] == pytest.approx(0.3, rel=1e-14)


def test_weight_law_with_sigma_modification():
    _, dxi = evaluate()
    expected = -3.0 * (2.0 * 0.64 * PHI + 0.1 * np.array([0.1, -0.2]))
    assert dxi[1:3] == pytest.approx(expected, rel=1e-14)


def test_zeta_law():
    _, dxi = evaluate()
    assert dxi[3] == pytest.approx((0.1 + KAPPA) * 0.64, rel=1e-14)


def test_terms_expose_every_part():
    t = controller().terms(XI, np.array([Q]), np.array([QD]), np.array([Q_REF]), np.array([QD_REF]))
    factor = -(0.1 + KAPPA) * N1
    assert t.psi == pytest.approx([0.8])
    assert t.kappa_delta == pytest.approx(KAPPA, rel=1e-14)
    assert t.nussbaum == pytest.approx(N1)
    assert t.u_p == pytest.approx([factor * 2 * 0.5 * 0.3])
    assert t.u_i == pytest.approx([factor * 0.25 * 0.4])
    assert t.u_d == pytest.approx([factor * 0.4])
    assert t.u == pytest.approx(t.u_p + t.u_i + t.u_d)
    assert t.effective_gain == pytest.approx((0.1 + KAPPA) * abs(N1))
    assert t.psi_hat_norm == pytest.approx(math.hypot(0.1, 0.2))
    u, dxi = evaluate()
    assert t.u == pytest.approx(u) and t.state_derivative == pytest.approx(dxi)


def test_zero_nussbaum_argument_gives_zero_command():
    c = NussbaumPID(2, GAINS, zeta2_cos, RBFNetwork.evenly_spaced(5, (-1.0, 1.0), 1.0))
    u, dxi = c.command_and_derivative(
        c.initial_state(), np.zeros(2), np.zeros(2), np.ones(2), np.zeros(2)
    )
    assert u.tolist() == [0.0, 0.0]
    # Psi = 2 gamma e = 1 per joint, so zeta starts to grow at k_delta * ||Psi||^2.
    assert dxi[-1] == pytest.approx(0.1 * 2.0)


def test_linked_gains_equal_unlinked_pid_with_paper_ratios():
    """u equals a PID with k_p = 2 gamma k, k_i = gamma^2 k, k_d = k times -N."""
    rng = np.random.default_rng(3)
    c = NussbaumPID(3, GAINS, zeta2_cos, RBFNetwork.evenly_spaced(4, (-2.0, 2.0), 0.5))
    xi = rng.normal(size=c.state_size)
    q, qd, qr, qdr = rng.normal(size=(4, 3))
    t = c.terms(xi, q, qd, qr, qdr)
    k = GAINS.k_delta + t.kappa_delta
    n = zeta2_cos(xi[-1])
    e, ed, ie = qr - q, qdr - qd, xi[:3]
    g = GAINS.gamma
    assert t.u == pytest.approx(-n * (2 * g * k * e + g * g * k * ie + k * ed), rel=1e-12)
