"""The gain maths of the one-joint loop that needs numpy alone: gains, scans, windows.

The design review (:mod:`fmu_ctrl.review.stability`, python-control) and every
``simulate`` (summary.json's window, the deployment layer's gain guard:
:mod:`fmu_ctrl.analysis.gain_window`) share these pieces, so ``simulate`` never
imports python-control: the constant PID gains of a design (:class:`PIDGains`,
the paper's linking), the scan of :data:`GAIN_GRID` and the bisection of a
stability edge (:func:`stable_gains`), the window of an inertia range
(:class:`GainWindow`), a recorded K(t) against it (:class:`RecordedGain`) and a
review's pass/fail lines (:class:`Check`).  The model is docs/theory.md §5
(see :mod:`fmu_ctrl.review.stability`).
"""

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

#: Effective gains scanned for stability before bisecting an edge: 20 points a
#: decade (neighbours 12 % apart) from 1e-9 to 1e12, wide enough for any
#: physical inertia, gain and period, dense enough that the third-order loops
#: here cannot hide a stable stretch between two points.
GAIN_GRID = np.logspace(-9.0, 12.0, 421)

#: Bisection ends when the bracket's relative width is below this.
BISECTION_RTOL = 1.0e-12

#: A design of unlinked gains is treated as linked when k_p**2 = 4 k_i k_d to this tolerance.
LINKING_RTOL = 1.0e-9


@dataclass(frozen=True)
class PIDGains:
    """The constant PID gains of a design.

    Attributes
    ----------
    k_p, k_i, k_d : float
        Proportional, integral and derivative gains; the error polynomial is
        ``k_d s^2 + k_p s + k_i``.
    gamma : float or None
        The linking parameter when the gains came from (gamma, k_Delta).
    """

    k_p: float
    k_i: float
    k_d: float
    gamma: float | None = None

    @property
    def a1(self) -> float:
        """Proportional coefficient of Psi relative to its derivative coefficient."""
        return self.k_p / self.k_d

    @property
    def a0(self) -> float:
        """Integral coefficient of Psi relative to its derivative coefficient."""
        return self.k_i / self.k_d

    @property
    def linked(self) -> bool:
        """Whether k_p = 2 gamma k_d and k_i = gamma**2 k_d for some gamma (k_p**2 = 4 k_i k_d)."""
        return math.isclose(self.k_p**2, 4.0 * self.k_i * self.k_d, rel_tol=LINKING_RTOL)


def linked_gains(gamma: float, k_delta: float) -> PIDGains:
    """Return the paper's linked gains k_p = 2 gamma k_Delta, k_i = gamma**2 k_Delta, k_d = k_Delta.

    Parameters
    ----------
    gamma : float
        Linking parameter.
    k_delta : float
        Constant gain k_Delta (> 0).

    Returns
    -------
    PIDGains
    """
    return PIDGains(k_p=2.0 * gamma * k_delta, k_i=gamma**2 * k_delta, k_d=k_delta, gamma=gamma)


@dataclass(frozen=True)
class StableGains:
    """The effective gains K > 0 for which a loop is stable.

    Attributes
    ----------
    low : float or None
        Smallest stable gain (None when none is stable).
    high : float or None
        Largest stable gain; ``math.inf`` when stable up to the top of the scan;
        None when none is stable.
    is_interval : bool
        The scan found the stable gains in one unbroken run.
    """

    low: float | None
    high: float | None
    is_interval: bool

    @property
    def empty(self) -> bool:
        """No gain is stable."""
        return self.low is None


def stable_gains(
    is_stable: Callable[[float], bool],
    scan: Callable[[np.ndarray], np.ndarray] | None = None,
) -> StableGains:
    """Return the stable gains of a loop: scan :data:`GAIN_GRID`, then bisect both edges.

    Parameters
    ----------
    is_stable : callable
        K -> whether the loop is stable at effective gain K.
    scan : callable, optional
        The same for an array of gains at once (faster); default: `is_stable` per gain.

    Returns
    -------
    StableGains
    """
    if scan is not None:
        flags = np.asarray(scan(GAIN_GRID), dtype=bool)
    else:
        flags = np.array([is_stable(float(k)) for k in GAIN_GRID])
    if not flags.any():
        return StableGains(low=None, high=None, is_interval=True)
    first = int(np.argmax(flags))
    last = len(flags) - 1 - int(np.argmax(flags[::-1]))
    low = float(GAIN_GRID[0])
    if first > 0:
        low = stability_edge(is_stable, float(GAIN_GRID[first - 1]), float(GAIN_GRID[first]))
    high = math.inf
    if last < len(flags) - 1:
        high = stability_edge(is_stable, float(GAIN_GRID[last + 1]), float(GAIN_GRID[last]))
    return StableGains(low=low, high=high, is_interval=bool(flags[first : last + 1].all()))


def stability_edge(is_stable: Callable[[float], bool], unstable: float, stable: float) -> float:
    """Return the stability boundary between an unstable and a stable gain, by bisection.

    The bisection is geometric (the gains span decades) and returns the
    stable end of the final bracket.
    """
    while abs(stable / unstable - 1.0) > BISECTION_RTOL:
        middle = math.sqrt(unstable * stable)
        if is_stable(middle):
            stable = middle
        else:
            unstable = middle
    return stable


def routh_min_gain(inertia: float, gains: PIDGains) -> float | None:
    """Return the Routh bound m a0 / a1 (m gamma / 2 when linked), None if no K stabilises."""
    return inertia * gains.a0 / gains.a1 if gains.a0 > 0.0 and gains.a1 > 0.0 else None


@dataclass(frozen=True)
class GainWindow:
    """The effective gains admissible over an inertia range.

    Attributes
    ----------
    k_min : float or None
        Lower bound: the stable gains' lower edge at m+ (None: nothing stabilises).
    k_max : float or None
        Upper bound at m- (``math.inf`` for the continuous loop).
    is_interval : bool
        The stable gains at m- and at m+ each formed one interval.
    """

    k_min: float | None
    k_max: float | None
    is_interval: bool

    @property
    def empty(self) -> bool:
        """No gain is stable at both ends of the inertia range."""
        return self.k_min is None or self.k_max is None or not self.k_min < self.k_max


def window_over(heavy: StableGains, light: StableGains) -> GainWindow:
    """Return the window of an inertia range from its ends' stable gains (m+ heavy, m- light)."""
    return GainWindow(
        k_min=heavy.low,
        k_max=light.high,
        is_interval=heavy.is_interval and light.is_interval,
    )


@dataclass(frozen=True)
class Check:
    """One pass/fail line of a review.

    Attributes
    ----------
    name : str
        Stable identifier, e.g. ``"error_polynomial_hurwitz"``.
    passed : bool
    """

    name: str
    passed: bool


@dataclass(frozen=True)
class RecordedGain:
    """The effective gain K(t) = (k_Delta + kappa_Delta)|N(zeta)| a run actually reached.

    The linearised window says which constant K keeps the loop stable; the
    adaptation decides which K the loop gets.  Checking a recorded K(t), e.g.
    of the continuous run, against K_max(h) is what tells up front that a
    sampled deployment will leave the window.

    Attributes
    ----------
    source : str
        Where the trace came from (a results.csv).
    peak, peak_time : float
        Largest K and when.
    fraction_above : float or None
        Fraction of the run's time with K > K_max(h); None without a sampled window.
    first_above : float or None
        First time K exceeded K_max(h).
    """

    source: str
    peak: float
    peak_time: float
    fraction_above: float | None
    first_above: float | None

    @property
    def within_window(self) -> bool:
        """K(t) never exceeded K_max(h) (always true without a sampled window)."""
        return not self.fraction_above


def recorded_gain(
    source: str, times: np.ndarray, gains: np.ndarray, k_max: float | None
) -> RecordedGain:
    """Return how a recorded K(t) sits against the upper edge K_max(h) of the window.

    Parameters
    ----------
    source : str
        Name of the trace, for the review.
    times, gains : ndarray
        Sample times and K(t), same length (at least 2).
    k_max : float or None
        K_max(h); None (or infinite) for a continuous controller.

    Returns
    -------
    RecordedGain
    """
    peak_index = int(np.argmax(gains))
    fraction, first = None, None
    if k_max is not None and math.isfinite(k_max):
        above = gains > k_max
        # Time-weighted: each sample stands for half of each neighbouring interval.
        weights = np.gradient(times)
        fraction = float(np.sum(weights[above]) / np.sum(weights))
        first = float(times[np.argmax(above)]) if above.any() else None
    return RecordedGain(source, float(gains[peak_index]), float(times[peak_index]), fraction, first)


def admissible_window(
    continuous: GainWindow, sampled: GainWindow | None
) -> tuple[float | None, float | None]:
    """Return [K_min, K_max]: the continuous window, narrowed by the sampled one if any."""
    if sampled is None:
        return continuous.k_min, continuous.k_max
    if continuous.k_min is None or sampled.k_min is None or sampled.k_max is None:
        return None, None
    return max(continuous.k_min, sampled.k_min), sampled.k_max
