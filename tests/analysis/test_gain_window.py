"""The numpy gain window (summary.json's and the review's) against python-control's loops."""

import math

import pytest

from fmu_ctrl.analysis.gain_window import continuous_window, sampled_window
from fmu_ctrl.analysis.gains import PIDGains, linked_gains, stable_gains, window_over
from fmu_ctrl.analysis.scenario_design import builtin_inertia_range
from fmu_ctrl.review.stability import gain_window, sampled_plant, sampled_stable

PAPER_INERTIA = builtin_inertia_range({})


def same_window(ours, theirs) -> None:
    """Both empty, or the same bounds (the review's bisection stops at 1e-12 relative)."""
    assert ours.empty is theirs.empty
    for mine, reference in [(ours.k_min, theirs.k_min), (ours.k_max, theirs.k_max)]:
        if reference is None or math.isinf(reference):
            assert mine == reference
        else:
            assert mine == pytest.approx(reference, rel=1e-9)
    assert ours.is_interval is theirs.is_interval


@pytest.mark.parametrize(
    ("gains", "inertia"),
    [
        (linked_gains(0.5, 0.1), PAPER_INERTIA),  # the paper: K_min = m+ gamma / 2
        (linked_gains(2.0, 3.0), (0.5, 8.0)),
        (PIDGains(k_p=3.0, k_i=2.0, k_d=1.5), (1.0, 2.0)),  # unlinked: m+ k_i / k_p
        (PIDGains(k_p=1.0, k_i=0.0, k_d=1.0), (1.0, 2.0)),  # a root at 0: empty
        (PIDGains(k_p=-1.0, k_i=1.0, k_d=1.0), (1.0, 2.0)),  # not Hurwitz: empty
    ],
    ids=["paper", "linked", "unlinked", "no-integral", "negative-kp"],
)
def test_continuous_window_is_python_controls(gains, inertia):
    ours = continuous_window(inertia, gains)
    same_window(ours, gain_window(inertia, gains))
    assert ours.empty or ours.k_max == math.inf  # unbounded above


@pytest.mark.parametrize(
    ("gains", "inertia", "period", "delay", "empty"),
    [
        (linked_gains(0.5, 0.1), PAPER_INERTIA, 1e-3, False, False),
        (linked_gains(0.5, 0.1), PAPER_INERTIA, 1e-3, True, False),  # one-sample delay
        (linked_gains(0.5, 0.1), PAPER_INERTIA, 0.1, False, False),
        (linked_gains(0.5, 0.1), PAPER_INERTIA, 0.5, False, True),  # K_max(h) at m- < K_min
        (PIDGains(k_p=-1.0, k_i=1.0, k_d=1.0), (1.0, 2.0), 1e-3, False, True),  # none stable
    ],
    ids=["1ms", "1ms-delay", "100ms", "500ms-empty", "negative-kp"],
)
def test_sampled_window_is_python_controls(gains, inertia, period, delay, empty):
    """The eigenvalues of the written-out loop matrices against python-control's closed loop."""

    def control_stable_gains(inertia: float):
        plant = sampled_plant(inertia, period)
        return stable_gains(lambda k: sampled_stable(plant, gains, k, delay))

    ours = sampled_window(inertia, gains, period, delay)
    theirs = window_over(control_stable_gains(inertia[1]), control_stable_gains(inertia[0]))
    same_window(ours, theirs)
    assert gain_window(inertia, gains, period, delay) == ours  # the review takes this one
    assert ours.empty is empty
