"""Design-review analysis of the Nussbaum PID's gains with python-control.

This is the only module that imports ``control``, at its top: nothing a run
imports reaches it (the numpy-only gain maths a run needs is in
:mod:`fmu_ctrl.analysis.gains` and :mod:`fmu_ctrl.analysis.gain_window`, which
this module builds on; the sampled window is the one
:func:`fmu_ctrl.analysis.gain_window.sampled_stable_gains`, held to
python-control's closed loop :func:`sampled_stable` by the tests).  It is pure
analysis: no files, no printing; every result is a frozen dataclass, gathered
into one review by :mod:`fmu_ctrl.review.gain_review`.  Rendering lives in
:mod:`fmu_ctrl.review.text_report` (and the Markdown and JSON reports), figures
in :mod:`fmu_ctrl.review.plots`.

The model (docs/theory.md §5).  One joint of inertia m, gravity and Coriolis
dropped, the plant ``m q'' = u``.  The controller is written with a unit
derivative coefficient, ``u = K Psi`` with ``Psi = e' + a1 e + a0 int(e)``,
``e = q_d - q`` and the effective gain ``K = (k_Delta + kappa_Delta) |N(zeta)|``
(the Nussbaum gain is assumed to have found the control direction).  With the
paper's linking, ``a1 = 2 gamma`` and ``a0 = gamma**2``; for gains given
separately, ``a1 = k_p / k_d`` and ``a0 = k_i / k_d``.  Regulating to
``q_d = 0`` and writing ``x = int(e)`` (so ``q = -x'``), ``m q'' = u`` becomes
``-m x''' = K (x'' + a1 x' + a0 x)``: the characteristic polynomial is
``m s^3 + K s^2 + a1 K s + a0 K``, the closed loop of the plant ``1/(m s^2)``
and the PID ``K (s^2 + a1 s + a0) / s`` under unit negative feedback.  Routh:
Hurwitz iff ``a1, a0 > 0`` and ``K > m a0 / a1`` (``m gamma / 2`` when linked).

Only K/m enters either loop (continuous or sampled), so the stable gains of
inertia m are m times those of inertia 1: over an inertia range [m-, m+] the
lower bound binds at m+ and the upper bound at m-.

References
----------
.. [1] H. Rahimi Nohooji and H. Voos, "Nussbaum Function Based Approach for
   Tracking Control of Robot Manipulators," conference paper, University of
   Luxembourg (SnT), section III: the linked gains and the
   Hurwitz polynomial s^2 + 2 gamma s + gamma^2.  The joint loop, its Routh
   bound and the sampled window go beyond the paper: docs/theory.md §5.
"""

import math
from collections.abc import Callable
from dataclasses import dataclass

import control
import numpy as np

from fmu_ctrl.analysis.gain_window import sampled_stable_gains
from fmu_ctrl.analysis.gains import GainWindow, PIDGains, StableGains, stable_gains, window_over

#: Gains relative to K_min drawn in the continuous pole map (root locus).
LOCUS_SPAN = (0.1, 100.0)
LOCUS_POINTS = 121


@dataclass(frozen=True)
class PolynomialReview:
    """Roots of the error polynomial ``k_d s^2 + k_p s + k_i`` and what they say.

    Attributes
    ----------
    coefficients : tuple of float
        (k_d, k_p, k_i), highest power first.
    roots : tuple of complex
        Sorted by real part, then imaginary part.
    damping, natural_frequency : tuple of float
        Per root, as ``control.damp`` gives them (NaN damping for a root at 0).
    hurwitz : bool
        Every root has a negative real part.
    """

    coefficients: tuple[float, ...]
    roots: tuple[complex, ...]
    damping: tuple[float, ...]
    natural_frequency: tuple[float, ...]
    hurwitz: bool


def error_filter(gains: PIDGains) -> control.TransferFunction:
    """Return ``k_i / (k_d s^2 + k_p s + k_i)``: how e follows a disturbance once Psi = 0.

    Psi = 0 means ``k_d e' + k_p e + k_i int(e) = 0``; the filter's poles are
    the error polynomial's roots and its DC gain is 1 (for k_i != 0).
    """
    numerator = gains.k_i if gains.k_i != 0.0 else 1.0
    return control.tf([numerator], [gains.k_d, gains.k_p, gains.k_i])


def error_polynomial_review(gains: PIDGains) -> PolynomialReview:
    """Return the roots, damping and natural frequencies of the error polynomial.

    Parameters
    ----------
    gains : PIDGains

    Returns
    -------
    PolynomialReview
    """
    with np.errstate(invalid="ignore", divide="ignore"):  # a root at 0 has no damping ratio
        wn, zeta, poles = control.damp(error_filter(gains), doprint=False)
    order = sorted(range(len(poles)), key=lambda k: (poles[k].real, poles[k].imag))
    return PolynomialReview(
        coefficients=(gains.k_d, gains.k_p, gains.k_i),
        roots=tuple(complex(poles[k]) for k in order),
        damping=tuple(float(zeta[k]) for k in order),
        natural_frequency=tuple(float(wn[k]) for k in order),
        hurwitz=bool(np.all(np.real(poles) < 0.0)),
    )


def closed_loop(inertia: float, gains: PIDGains, gain: float) -> control.TransferFunction:
    """Return the linearised continuous closed loop of one joint (reference to position).

    Parameters
    ----------
    inertia : float
        m of the plant ``1 / (m s^2)``.
    gains : PIDGains
        Fix a1 and a0 of Psi.
    gain : float
        Effective gain K.

    Returns
    -------
    control.TransferFunction
        Its denominator is ``m s^3 + K s^2 + a1 K s + a0 K``.
    """
    plant = control.tf([1.0], [inertia, 0.0, 0.0])
    pid = control.tf([gain, gain * gains.a1, gain * gains.a0], [1.0, 0.0])
    return control.feedback(pid * plant, 1)


def continuous_stable(inertia: float, gains: PIDGains, gain: float) -> bool:
    """Return whether the continuous closed loop has all poles in the open left half-plane."""
    return bool(np.max(np.real(closed_loop(inertia, gains, gain).poles())) < 0.0)


def sampled_plant(inertia: float, period: float) -> control.StateSpace:
    """Return the plant ``m q'' = u`` with outputs (q, q'), discretised with a zero-order hold."""
    plant = control.ss(
        [[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0 / inertia]], np.eye(2), [[0.0], [0.0]]
    )
    return control.c2d(plant, period, "zoh")


def sampled_closed_loop(
    plant: control.StateSpace, gains: PIDGains, gain: float, delay: bool = False
) -> control.StateSpace:
    """Return the sampled closed loop as the master runs it.

    At each sample the controller reads q and the measured velocity q', forms
    ``Psi = -a1 q - q' + a0 z`` (``q_d = 0``) from its integral state z, holds
    ``u = K Psi`` for one period, and steps ``z <- z + h e`` by forward Euler.
    With the one-sample computation delay (``simulation.one_sample_delay``)
    the command computed at sample k is held from sample k + 1: a unit delay
    z^-1 in series with the controller.

    Parameters
    ----------
    plant : control.StateSpace
        From :func:`sampled_plant`.
    gains : PIDGains
    gain : float
        Effective gain K.
    delay : bool
        Add the one-sample computation delay.

    Returns
    -------
    control.StateSpace
        States (q, q', z), and the held command with the delay.
    """
    h = plant.dt
    pid = control.ss([[1.0]], [[-h, 0.0]], [[gain * gains.a0]], [[-gain * gains.a1, -gain]], h)
    if delay:
        pid = control.series(pid, control.ss([[0.0]], [[1.0]], [[1.0]], [[0.0]], h))
    # The controller's output is the command itself, so it is fed back with a plus sign.
    return control.feedback(plant, pid, sign=1)


def sampled_stable(
    plant: control.StateSpace, gains: PIDGains, gain: float, delay: bool = False
) -> bool:
    """Return whether the sampled closed loop has all poles strictly inside the unit circle."""
    return bool(np.max(np.abs(sampled_closed_loop(plant, gains, gain, delay).poles())) < 1.0)


def continuous_stable_gains(inertia: float, gains: PIDGains) -> StableGains:
    """Return the gains K that make the continuous loop of inertia m stable.

    Parameters
    ----------
    inertia : float
    gains : PIDGains

    Returns
    -------
    StableGains
        ``low`` is K_min, found with python-control; Routh gives m a0 / a1.
    """
    scan = locus_stability(open_loop(inertia, gains))
    return stable_gains(lambda k: bool(scan(np.array([k]))[0]), scan)


def open_loop(inertia: float, gains: PIDGains) -> control.TransferFunction:
    """Return the continuous loop transfer at K = 1: ``(s^2 + a1 s + a0) / (s m s^2)``.

    :func:`closed_loop` at gain K is its negative unity feedback scaled by K.
    """
    return control.tf([1.0, gains.a1, gains.a0], [1.0, 0.0]) * control.tf([1.0], [inertia, 0, 0])


def locus_stability(loop: control.TransferFunction) -> Callable[[np.ndarray], np.ndarray]:
    """Return gains -> whether the loop's negative unity feedback at each gain is stable.

    The closed-loop poles for all gains come from python-control's root locus
    (``control.root_locus_map``) in one call, instead of one closed loop built
    per gain (about 20x faster); a test holds it to :func:`continuous_stable`.
    """

    def stable(ks: np.ndarray) -> np.ndarray:
        loci = control.root_locus_map(loop, np.asarray(ks, dtype=float)).loci
        return np.max(np.real(loci), axis=1) < 0.0

    return stable


def gain_window(
    inertia_range: tuple[float, float],
    gains: PIDGains,
    period: float | None = None,
    delay: bool = False,
) -> GainWindow:
    """Return the window of effective gains stable for every inertia in [m-, m+].

    Parameters
    ----------
    inertia_range : (float, float)
        (m-, m+).
    gains : PIDGains
    period : float, optional
        Controller period h; None for the continuous loop.
    delay : bool
        Sampled loop: with the one-sample computation delay.

    Returns
    -------
    GainWindow
    """
    m_low, m_high = inertia_range
    if period is None:
        heavy = light = continuous_stable_gains(m_high, gains)
    else:
        heavy = sampled_stable_gains(m_high, gains, period, delay)
        light = sampled_stable_gains(m_low, gains, period, delay)
    return window_over(heavy, light)


@dataclass(frozen=True)
class StepReview:
    """Step response of the error filter, from ``control.step_info`` and ``control.step_response``.

    Attributes
    ----------
    rise_time, settling_time : float
        10-90 % rise and 2 % settling, s.
    overshoot : float
        Percent.
    time, response : tuple of float
        The response, for the figure.
    """

    rise_time: float
    settling_time: float
    overshoot: float
    time: tuple[float, ...]
    response: tuple[float, ...]


def step_review(gains: PIDGains) -> StepReview:
    """Return the step response figures of the error filter (Hurwitz gains only).

    Parameters
    ----------
    gains : PIDGains

    Returns
    -------
    StepReview
    """
    system = error_filter(gains)
    info = control.step_info(system)
    # Twice the settling time shows the approach and the flat end; 401 points is smooth.
    t = np.linspace(0.0, 2.0 * info["SettlingTime"], 401)
    response = control.step_response(system, t)
    return StepReview(
        rise_time=float(info["RiseTime"]),
        settling_time=float(info["SettlingTime"]),
        overshoot=float(info["Overshoot"]),
        time=tuple(float(v) for v in response.time),
        response=tuple(float(v) for v in np.ravel(response.outputs)),
    )


@dataclass(frozen=True)
class PoleLocus:
    """Closed-loop poles of one joint over a range of effective gains (a root locus).

    Attributes
    ----------
    inertia : float
    period : float or None
        None for the continuous loop (s-plane), else the sampled loop (z-plane).
    gains : tuple of float
        The effective gains K.
    poles : tuple of tuple of complex
        The closed-loop poles at each gain.
    """

    inertia: float
    period: float | None
    gains: tuple[float, ...]
    poles: tuple[tuple[complex, ...], ...]


def continuous_locus(inertia: float, gains: PIDGains, k_min: float) -> PoleLocus:
    """Return the continuous loop's poles for K from 0.1 to 100 times K_min."""
    ks = k_min * np.logspace(*np.log10(LOCUS_SPAN), LOCUS_POINTS)
    return PoleLocus(
        inertia=inertia,
        period=None,
        gains=tuple(float(k) for k in ks),
        poles=tuple(sorted_poles(closed_loop(inertia, gains, float(k)).poles()) for k in ks),
    )


def sampled_locus(
    inertia: float, gains: PIDGains, period: float, k_max: float, delay: bool = False
) -> PoleLocus:
    """Return the sampled loop's poles for K from 1e-3 to 1.5 times K_max."""
    plant = sampled_plant(inertia, period)
    ks = k_max * np.logspace(-3.0, math.log10(1.5), LOCUS_POINTS)
    return PoleLocus(
        inertia=inertia,
        period=period,
        gains=tuple(float(k) for k in ks),
        poles=tuple(
            sorted_poles(sampled_closed_loop(plant, gains, float(k), delay).poles()) for k in ks
        ),
    )


def sorted_poles(poles: np.ndarray) -> tuple[complex, ...]:
    """Return poles as complex numbers sorted by real part, then imaginary part."""
    return tuple(sorted((complex(p) for p in poles), key=lambda p: (p.real, p.imag)))
