"""The design-review analysis: error polynomial, Routh bound, sampled loop, inertia range."""

import math

import numpy as np
import pytest

from fmu_ctrl.analysis.gain_window import sampled_stable_gains
from fmu_ctrl.analysis.gains import PIDGains, linked_gains, routh_min_gain, stable_gains
from fmu_ctrl.analysis.scenario_design import builtin_inertia_range
from fmu_ctrl.exceptions import InputError
from fmu_ctrl.outputs.metrics import gain_window_fractions
from fmu_ctrl.review.gain_review import review_gains
from fmu_ctrl.review.stability import (
    closed_loop,
    continuous_stable,
    continuous_stable_gains,
    error_polynomial_review,
    gain_window,
    locus_stability,
    open_loop,
    sampled_closed_loop,
    sampled_plant,
    step_review,
)

PAPER = linked_gains(gamma=0.5, k_delta=0.1)
PAPER_INERTIA = builtin_inertia_range({})


@pytest.mark.parametrize(
    ("k_p", "k_i", "k_d", "roots", "hurwitz"),
    [
        (2.0, 1.0, 1.0, [-1.0, -1.0], True),  # (s + 1)^2
        (3.0, 2.0, 1.0, [-2.0, -1.0], True),  # (s + 1)(s + 2)
        (2.0, 5.0, 1.0, [-1 - 2j, -1 + 2j], True),  # underdamped
        (0.0, 1.0, 1.0, [-1j, 1j], False),  # on the imaginary axis
        (1.0, 0.0, 1.0, [-1.0, 0.0], False),  # a root at 0: no integral action
        (1.0, -1.0, 1.0, [-1.618033988749895, 0.6180339887498949], False),
        (-2.0, 1.0, 1.0, [1.0, 1.0], False),  # (s - 1)^2
    ],
)
def test_error_polynomial_roots_and_hurwitz_verdict(k_p, k_i, k_d, roots, hurwitz):
    review = error_polynomial_review(PIDGains(k_p=k_p, k_i=k_i, k_d=k_d))
    assert review.hurwitz is hurwitz
    assert np.array(review.roots) == pytest.approx(np.array(roots), abs=1e-6)
    assert review.coefficients == (k_d, k_p, k_i)


@pytest.mark.parametrize("gamma", [0.1, 0.5, 2.0, 10.0])
def test_linked_polynomial_is_a_critically_damped_double_pole_at_minus_gamma(gamma):
    gains = linked_gains(gamma, k_delta=0.3)
    assert (gains.k_p, gains.k_i, gains.k_d) == pytest.approx((0.6 * gamma, 0.3 * gamma**2, 0.3))
    assert gains.linked
    review = error_polynomial_review(gains)
    assert review.hurwitz
    assert np.array(review.roots) == pytest.approx([-gamma, -gamma], abs=1e-6 * gamma)
    assert review.damping == pytest.approx((1.0, 1.0), abs=1e-6)
    assert review.natural_frequency == pytest.approx((gamma, gamma), rel=1e-6)


@pytest.mark.parametrize(
    ("k_p", "k_i", "k_d", "linked"), [(1.0, 0.25, 1.0, True), (1, 1, 1, False)]
)
def test_unlinked_gains_are_recognised(k_p, k_i, k_d, linked):
    assert PIDGains(k_p=k_p, k_i=k_i, k_d=k_d).linked is linked


@pytest.mark.parametrize("inertia", [0.1, 1.0, 5.76])
@pytest.mark.parametrize("gamma", [0.2, 0.5, 3.0])
def test_closed_loop_denominator_is_the_stated_polynomial(inertia, gamma):
    k = 7.0
    den = np.array(closed_loop(inertia, linked_gains(gamma, 0.1), k).den[0][0])
    expected = np.array([inertia, k, 2 * gamma * k, gamma**2 * k])
    assert den / den[0] == pytest.approx(expected / expected[0], rel=1e-12)


@pytest.mark.parametrize("inertia", [0.137, 1.0, 5.76, 40.0])
@pytest.mark.parametrize("gamma", [0.1, 0.5, 2.0])
def test_python_control_k_min_is_the_routh_bound(inertia, gamma):
    gains = linked_gains(gamma, k_delta=0.1)
    found = continuous_stable_gains(inertia, gains)
    assert found.low == pytest.approx(inertia * gamma / 2, rel=1e-9)
    assert found.high == math.inf and found.is_interval
    assert routh_min_gain(inertia, gains) == pytest.approx(inertia * gamma / 2, rel=1e-15)


def test_k_min_over_an_inertia_range_binds_at_the_largest_inertia():
    review = review_gains(PAPER, (0.5, 8.0))
    assert review.continuous.k_min == pytest.approx(8.0 * 0.5 / 2, rel=1e-9)
    assert review.window == (review.continuous.k_min, math.inf)
    assert review.passed


def test_unlinked_k_min_is_m_ki_over_kp():
    gains = PIDGains(k_p=3.0, k_i=2.0, k_d=1.5)
    assert continuous_stable_gains(2.0, gains).low == pytest.approx(2.0 * 2.0 / 3.0, rel=1e-9)


@pytest.mark.parametrize("gains", [PIDGains(1.0, -1.0, 1.0), PIDGains(1.0, 0.0, 1.0)])
def test_no_gain_stabilises_a_loop_with_a_non_hurwitz_error_polynomial(gains):
    review = review_gains(gains, (1.0, 2.0), period=1e-3)
    assert review.continuous.k_min is None and routh_min_gain(2.0, gains) is None
    assert review.window_empty and not review.passed and review.step is None


def hand_sampled_loop(inertia, gains, k, h):
    """The sampled loop written out: ZOH double integrator, forward-Euler integral."""
    a = np.array([[1.0, h], [0.0, 1.0]])
    b = np.array([h * h / (2 * inertia), h / inertia])
    gain_row = k * np.array([-gains.a1, -1.0, gains.a0])  # u = K (-a1 q - q' + a0 z)
    top = np.column_stack([a, np.zeros(2)]) + np.outer(b, gain_row)
    return np.vstack([top, [-h, 0.0, 1.0]])  # z <- z + h e, e = -q


@pytest.mark.parametrize(("inertia", "k", "h"), [(0.137, 50.0, 1e-3), (5.76, 3.0, 2e-4)])
def test_sampled_loop_has_the_poles_of_the_hand_written_recursion(inertia, k, h):
    poles = sampled_closed_loop(sampled_plant(inertia, h), PAPER, k).poles()
    expected = np.linalg.eigvals(hand_sampled_loop(inertia, PAPER, k, h))
    assert np.sort_complex(poles) == pytest.approx(np.sort_complex(expected), abs=1e-9)


@pytest.mark.parametrize("h", [1e-3, 5e-4, 2e-4, 1e-4])
def test_sampled_stable_gains_scale_with_inertia_and_one_over_h(h):
    light = sampled_stable_gains(0.137, PAPER, h)
    heavy = sampled_stable_gains(5.76, PAPER, h)
    assert light.is_interval and heavy.is_interval
    assert heavy.high / light.high == pytest.approx(5.76 / 0.137, rel=1e-9)
    # The velocity loop of a ZOH double integrator flips at K h / m = 2.
    assert light.high == pytest.approx(2 * 0.137 / h, rel=1e-3)
    # As h -> 0 the lower edge approaches the continuous Routh bound.
    assert heavy.low == pytest.approx(5.76 * 0.25, rel=20 * h)


def test_sampled_stable_gains_are_stable_inside_and_unstable_outside():
    h, m = 1e-3, 0.137
    found = sampled_stable_gains(m, PAPER, h)
    for k, stable in [(found.low * 0.99, False), (found.low * 1.01, True),
                      (found.high * 0.99, True), (found.high * 1.01, False)]:  # fmt: skip
        radius = np.max(np.abs(np.linalg.eigvals(hand_sampled_loop(m, PAPER, k, h))))
        assert bool(radius < 1.0) is stable


@pytest.mark.parametrize(("h", "empty"), [(0.5, True), (0.1, False), (1e-3, False)])
def test_sampled_window_of_the_paper_gains(h, empty):
    review = review_gains(PAPER, PAPER_INERTIA, period=h)
    assert review.window_empty is empty
    assert review.passed is not empty
    checks = {c.name: c.passed for c in review.checks}
    assert checks["gain_window_not_empty"] is not empty


def test_window_is_empty_when_k_max_at_m_minus_is_below_k_min_at_m_plus():
    review = review_gains(PAPER, PAPER_INERTIA, period=0.5)
    k_low, k_max = review.window
    assert review.sampled.k_max < review.continuous.k_min  # the reason it is empty
    assert k_low > k_max


def test_stable_gains_reports_a_set_that_is_not_an_interval():
    found = stable_gains(lambda k: 1.0 < k < 10.0 or 100.0 < k < 1000.0)
    assert not found.is_interval
    assert (found.low, found.high) == pytest.approx((1.0, 1000.0), rel=1e-9)


def test_stable_gains_of_a_never_stable_loop_is_empty():
    found = stable_gains(lambda k: False)
    assert found.empty and found.low is None and found.high is None


@pytest.mark.parametrize("gamma", [0.5, 2.0])
def test_step_response_of_the_linked_filter_is_critically_damped(gamma):
    step = step_review(linked_gains(gamma, 0.1))
    # (s/gamma + 1)^-2: 10-90 % rise 3.3577/gamma, 2 % settling 5.8339/gamma, no overshoot.
    assert step.rise_time == pytest.approx(3.3577 / gamma, rel=0.01)
    assert step.settling_time == pytest.approx(5.8339 / gamma, rel=0.01)
    assert step.overshoot == pytest.approx(0.0, abs=1e-9)
    assert step.response[-1] == pytest.approx(1.0, abs=1e-3)


def test_builtin_inertia_range_is_the_mass_matrix_at_q2_zero():
    # Both extremes at q2 = 0: M = [[I1 + I2 + m2 l1^2 + 2 m2 l1 lc2, I2 + m2 l1 lc2], [., I2]].
    expected = np.linalg.eigvalsh(np.array([[5.53, 1.12], [1.12, 0.37]]))
    assert PAPER_INERTIA == pytest.approx(tuple(expected), rel=1e-12)


def test_builtin_inertia_range_uses_the_scenarios_parameters():
    heavier = builtin_inertia_range({"m2": 3.0, "kappa[1,1]": -1.0})
    assert heavier[1] > PAPER_INERTIA[1]


def test_gain_window_binds_k_max_at_the_smallest_inertia():
    window = gain_window((0.137, 5.76), PAPER, period=1e-3)
    assert window.k_max == pytest.approx(sampled_stable_gains(0.137, PAPER, 1e-3).high)
    assert window.k_min == pytest.approx(sampled_stable_gains(5.76, PAPER, 1e-3).low)


def test_gain_window_fractions_are_time_weighted():
    t = np.array([0.0, 1.0, 2.0, 3.0, 4.0])
    k = np.array([0.0, 0.0, 5.0, 5.0, 50.0])
    data = np.rec.fromarrays([t, k], names=["time", "K_eff"])
    window = gain_window_fractions(data, k_min=1.0, k_max=None)
    # Below at t = 0, 1: trapezoid weights 0.5 + 0.5 (half of [1, 2]) over 4 s.
    assert window["fraction_below_K_min"] == pytest.approx(1.5 / 4)
    assert window["K_max"] is None and window["fraction_above_K_max"] is None
    assert gain_window_fractions(data, 1.0, 10.0)["fraction_above_K_max"] == pytest.approx(0.5 / 4)


def test_builtin_inertia_range_refuses_a_mass_matrix_that_is_not_positive_definite():
    # A heavier link 2 with the same I2 = 0.37 is no longer a physical rod.
    with pytest.raises(InputError, match="positive definite"):
        builtin_inertia_range({"m2": 4.0})


@pytest.mark.parametrize(
    ("inertia", "gamma"), [(0.137, 0.5), (5.76, 0.5), (1.0, 3.0), (20.0, 0.05)]
)
def test_root_locus_scan_agrees_with_a_closed_loop_per_gain(inertia, gamma):
    """The one-call root locus flags the same gains as building each closed loop."""
    gains = linked_gains(gamma, 0.1)
    ks = np.logspace(-6.0, 9.0, 61)
    flags = locus_stability(open_loop(inertia, gains))(ks)
    expected = [continuous_stable(inertia, gains, float(k)) for k in ks]
    assert flags.tolist() == expected
    assert any(expected) and not all(expected)  # the scan straddles K_min
    per_gain = stable_gains(lambda k: continuous_stable(inertia, gains, k))
    assert continuous_stable_gains(inertia, gains).low == pytest.approx(per_gain.low, rel=1e-11)


def test_the_arm_catalogue_mass_matrix_of_a_straight_three_link_arm():
    # All links along one line (q = 0): M11 is the inertia of the rigid arm about
    # joint 1, by the parallel-axis theorem from each link's centre of mass.
    from fmu_ctrl.builtin.arm_catalogue import ARMS

    arm = ARMS["ThreeLinkArm"]
    m, lengths, lc, inertia = arm.masses, arm.lengths, arm.centres, arm.inertias
    reach = [sum(lengths[:i]) + lc[i] for i in range(3)]
    about_joint_1 = sum(inertia[i] - m[i] * lc[i] ** 2 + m[i] * reach[i] ** 2 for i in range(3))
    mass = arm.mass_matrix(np.zeros((1, 3)))[0]
    assert mass[0, 0] == pytest.approx(about_joint_1, rel=1e-12)
    assert mass[2, 2] == pytest.approx(inertia[2], rel=1e-12)
    assert np.allclose(mass, mass.T) and np.all(np.linalg.eigvalsh(mass) > 0)


def test_check_gains_reviews_every_built_in_arm():
    from fmu_ctrl.analysis.scenario_design import builtin_inertia_range

    low, high = builtin_inertia_range({}, "ThreeLinkArm")
    assert 0 < low < high
