"""A design review of the gains: every check of :mod:`fmu_ctrl.review.stability` in one result.

:func:`review_gains` puts the error polynomial, the continuous and sampled
gain windows, the step response and the pole loci (python-control,
:mod:`fmu_ctrl.review.stability`) and a recorded K(t) (numpy,
:mod:`fmu_ctrl.analysis.gains`) into one frozen :class:`GainReview` with its
pass/fail :class:`~fmu_ctrl.analysis.gains.Check` lines; rendering lives in
:mod:`fmu_ctrl.review.text_report` (and the Markdown and JSON reports), figures
in :mod:`fmu_ctrl.review.plots`.
"""

from dataclasses import dataclass

import numpy as np

from fmu_ctrl.analysis.gains import (
    Check,
    GainWindow,
    PIDGains,
    RecordedGain,
    admissible_window,
    recorded_gain,
    routh_min_gain,
)
from fmu_ctrl.review.stability import (
    PoleLocus,
    PolynomialReview,
    StepReview,
    continuous_locus,
    error_polynomial_review,
    gain_window,
    sampled_locus,
    step_review,
)


@dataclass(frozen=True)
class GainReview:
    """Everything a design review of the gains finds.

    Attributes
    ----------
    gains : PIDGains
    inertia_range : (float, float)
        (m-, m+).
    period : float or None
        Controller period h; None for the continuous controller.
    polynomial : PolynomialReview
    continuous : GainWindow
        ``k_min`` is K_min, found with python-control; ``k_max`` is infinite.
    k_min_routh : float or None
        The Routh value m+ a0 / a1, to compare with K_min.
    sampled : GainWindow or None
        In sampled mode: K_low(h), the sampled loop's lower edge at m+, and
        K_max(h), its upper edge at m-.
    window : (float or None, float or None)
        The admissible window: [K_min, inf) when continuous; when sampled
        [max(K_min, K_low(h)), K_max(h)].
    step : StepReview or None
        None when the error polynomial is not Hurwitz.
    continuous_locus, sampled_locus : PoleLocus or None
    checks : tuple of Check
    recorded : RecordedGain or None
        A run's K(t) against the window, when one was given.
    delay : bool
        The sampled loop was reviewed with the one-sample computation delay.
    """

    gains: PIDGains
    inertia_range: tuple[float, float]
    period: float | None
    polynomial: PolynomialReview
    continuous: GainWindow
    k_min_routh: float | None
    sampled: GainWindow | None
    window: tuple[float | None, float | None]
    step: StepReview | None
    continuous_locus: PoleLocus | None
    sampled_locus: PoleLocus | None
    checks: tuple[Check, ...]
    recorded: RecordedGain | None = None
    delay: bool = False

    @property
    def passed(self) -> bool:
        """Every check passed."""
        return all(c.passed for c in self.checks)

    @property
    def window_empty(self) -> bool:
        """No effective gain is admissible."""
        k_min, k_max = self.window
        return k_min is None or k_max is None or not k_min < k_max


def review_gains(
    gains: PIDGains,
    inertia_range: tuple[float, float],
    period: float | None = None,
    trace: tuple[str, np.ndarray, np.ndarray] | None = None,
    delay: bool = False,
) -> GainReview:
    """Review a design: error polynomial, gain window, sampled loop, step response.

    Parameters
    ----------
    gains : PIDGains
    inertia_range : (float, float)
        (m-, m+), 0 < m- <= m+.
    period : float, optional
        Controller period h > 0; None for a continuous controller.
    trace : (str, ndarray, ndarray), optional
        A run's K(t) as (source, times, gains), checked against K_max(h).
    delay : bool
        Review the sampled loop with the one-sample computation delay.

    Returns
    -------
    GainReview
    """
    m_low, m_high = inertia_range
    polynomial = error_polynomial_review(gains)
    continuous = gain_window(inertia_range, gains)
    sampled = gain_window(inertia_range, gains, period, delay) if period is not None else None
    window = admissible_window(continuous, sampled)
    checks = window_checks(polynomial, continuous, sampled, window)
    recorded = None
    if trace is not None:
        recorded = recorded_gain(*trace, sampled.k_max if sampled is not None else None)
        checks.append(Check("recorded_gain_within_window", recorded.within_window))
    return GainReview(
        gains=gains,
        inertia_range=inertia_range,
        period=period,
        polynomial=polynomial,
        continuous=continuous,
        k_min_routh=routh_min_gain(m_high, gains),
        sampled=sampled,
        window=window,
        step=step_review(gains) if polynomial.hurwitz else None,
        continuous_locus=(
            continuous_locus(m_high, gains, continuous.k_min)
            if continuous.k_min is not None
            else None
        ),
        sampled_locus=(
            sampled_locus(m_low, gains, period, sampled.k_max, delay)
            if period is not None and sampled is not None and sampled.k_max is not None
            else None
        ),
        checks=tuple(checks),
        recorded=recorded,
        delay=delay and period is not None,
    )


def window_checks(
    polynomial: PolynomialReview,
    continuous: GainWindow,
    sampled: GainWindow | None,
    window: tuple[float | None, float | None],
) -> list[Check]:
    """Return the review's checks of the error polynomial and the gain windows."""
    checks = [
        Check("error_polynomial_hurwitz", polynomial.hurwitz),
        Check("closed_loop_stabilisable", continuous.k_min is not None),
    ]
    if sampled is not None:
        checks.append(Check("sampled_stable_gains_form_an_interval", sampled.is_interval))
        checks.append(
            Check("gain_window_not_empty", window[0] is not None and window[0] < window[1])
        )
    return checks
