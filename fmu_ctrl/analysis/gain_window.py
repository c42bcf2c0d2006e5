"""The gain window of the one-joint loop with numpy alone: what summary.json reports.

:mod:`fmu_ctrl.review.stability` finds the window with python-control (the design
review's checker, ``check-gains``); importing python-control costs more than a
whole run (it pulls in ``scipy.signal`` and ``scipy.stats``), so the summary of
every ``simulate`` computes the same window here from the loop's closed forms
(docs/theory.md §5), and ``tests/analysis/test_gain_window.py`` holds the two to each other.

- Continuous loop: the characteristic polynomial ``m s^3 + K s^2 + a1 K s + a0 K``
  is Hurwitz iff ``a1, a0 > 0`` and ``K > m a0 / a1`` (Routh), for every K above
  that bound: K_min is the bound at m+, and there is no K_max.  Unlike the scan
  of :func:`fmu_ctrl.analysis.gains.stable_gains` the closed form has no scan range
  (1e-9 to 1e12) and no bisection tolerance.
- Sampled loop: the ZOH-discretised plant and the forward-Euler integral as the
  master runs them (:func:`fmu_ctrl.review.stability.sampled_closed_loop`), with or
  without the one-sample computation delay, written out as one 3 x 3 (4 x 4
  with the delay) matrix per gain whose eigenvalues numpy computes for the
  whole gain grid at once; the edges are bisected by
  :func:`fmu_ctrl.analysis.gains.stable_gains`.  This is the one sampled window:
  the design review takes it too.
"""

import math

import numpy as np

from fmu_ctrl.analysis.gains import GainWindow, PIDGains, StableGains, stable_gains, window_over


def continuous_window(inertia_range: tuple[float, float], gains: PIDGains) -> GainWindow:
    """Return the continuous loop's window over [m-, m+]: the Routh bound at m+, no upper bound.

    Parameters
    ----------
    inertia_range : (float, float)
        (m-, m+).
    gains : PIDGains

    Returns
    -------
    GainWindow
        Empty (``k_min`` None) when a1 or a0 is not positive: no K stabilises.
    """
    if not (gains.a0 > 0.0 and gains.a1 > 0.0):
        return GainWindow(k_min=None, k_max=None, is_interval=True)
    return GainWindow(k_min=inertia_range[1] * gains.a0 / gains.a1, k_max=math.inf,
                      is_interval=True)  # fmt: skip


def sampled_loop_matrices(
    inertia: float, gains: PIDGains, period: float, k: np.ndarray, delay: bool = False
) -> np.ndarray:
    """Return the sampled closed loop's state matrices for the gains `k`.

    States (q, q', z).  The plant ``m q'' = u`` under a zero-order hold of
    period h moves ``q += h q' + h**2 / (2 m) u`` and ``q' += h / m u``; the
    controller computes ``K (a0 z - a1 q - q')`` (``q_d = 0``) and steps
    ``z += h e = -h q``.  Without the delay that is the u held over the
    period; with the one-sample computation delay it is held from the next
    sample on, a fourth state (the command held now).

    Returns
    -------
    ndarray
        Shape (len(k), 3, 3), or (len(k), 4, 4) with the delay.
    """
    k = np.asarray(k, dtype=float)
    b_q, b_v = period**2 / (2.0 * inertia), period / inertia  # ZOH input columns
    command = np.stack([-k * gains.a1, -k, k * gains.a0], -1)  # of (q, q', z)
    size = 4 if delay else 3
    matrices = np.zeros((k.size, size, size))
    matrices[:, 0, :3] = [1.0, period, 0.0]
    matrices[:, 1, :3] = [0.0, 1.0, 0.0]
    matrices[:, 2, :3] = [-period, 0.0, 1.0]
    if delay:  # the plant takes the held command; the new one is the fourth state
        matrices[:, 0, 3], matrices[:, 1, 3] = b_q, b_v
        matrices[:, 3, :3] = command
    else:
        matrices[:, 0, :3] += b_q * command
        matrices[:, 1, :3] += b_v * command
    return matrices


def sampled_stable_gains(
    inertia: float, gains: PIDGains, period: float, delay: bool = False
) -> StableGains:
    """Return the gains K for which the sampled loop of inertia m has spectral radius < 1.

    The whole gain grid's eigenvalues in one call, then the bisection of
    :func:`~fmu_ctrl.analysis.gains.stable_gains`; the tests hold it to python-control's
    closed loop (:func:`fmu_ctrl.review.stability.sampled_stable`).
    """

    def stable(k: np.ndarray) -> np.ndarray:
        loops = sampled_loop_matrices(inertia, gains, period, k, delay)
        return np.abs(np.linalg.eigvals(loops)).max(axis=1) < 1.0

    return stable_gains(lambda k: bool(stable(np.array([k]))[0]), stable)


def sampled_window(
    inertia_range: tuple[float, float], gains: PIDGains, period: float, delay: bool = False
) -> GainWindow:
    """Return the sampled loop's window over (m-, m+): K_min at m+, K_max(h) at m- (period h).

    `delay`: the loop has the one-sample computation delay (``simulation.one_sample_delay``).
    """
    m_low, m_high = inertia_range
    heavy = sampled_stable_gains(m_high, gains, period, delay)
    return window_over(heavy, sampled_stable_gains(m_low, gains, period, delay))
