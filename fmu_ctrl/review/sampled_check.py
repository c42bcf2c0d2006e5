"""The design review's sampled-window check: run the scenario sampled and judge its K(t).

The linearised review (:mod:`fmu_ctrl.review.stability`) says which constant
effective gains K keep the sampled loop stable, the window [K_min, K_max(h)];
the adaptation decides which K the loop actually gets, and only a run can tell.
So for a sampled period ``check-gains`` runs the scenario itself, in sampled
mode at that period, for its first :data:`DEFAULT_CHECK_DURATION` seconds (or
up to its stop time), through the project's own :func:`fmu_ctrl.sim.master.simulate`,
and judges the recorded ``K_eff`` column:

- the run must end ``ok`` over the checked window (a divergence is the
  failure the window predicts, named with its time and message);
- K(t) must never exceed K_max(h);
- K(t) must not fall below K_min once the Nussbaum search is over.  During
  the search, N(zeta) changes sign and K = (k_Delta + kappa_Delta)|N(zeta)|
  passes through 0 by construction (docs/design-review.md), so the lower edge
  is judged only after the last sign change of N in the window, from the
  first time K reaches K_min again.

When the scenario cannot be run (no scenario, gains the simulator cannot run,
an FMU that does not load), the check fails with the reason: an unchecked
window is not a pass.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from fmu_ctrl.controllers.nussbaum_pid import NussbaumPIDGains
from fmu_ctrl.exceptions import FmuCtrlError
from fmu_ctrl.scenario.scenario import Scenario, SimulationConfig

if TYPE_CHECKING:
    from fmu_ctrl.review.gain_review import GainReview
    from fmu_ctrl.sim.recording import SimulationResult

#: Seconds of the scenario the check runs (or its stop time, if shorter).
DEFAULT_CHECK_DURATION = 20.0

#: Spacing of the recorded K(t) samples (s): every controller sample when the
#: period is longer, else the largest whole multiple of the period below it.
RECORD_SPACING = 1e-3


@dataclass(frozen=True)
class SampledCheck:
    """What running the scenario sampled showed about K(t) against the window.

    Attributes
    ----------
    period, duration : float
        Controller period h and the seconds that were to be run.
    window : (float or None, float or None)
        [K_min, K_max(h)] the run is judged against.
    failure : str
        Why the check fails, one line; ``""`` when it passes.
    not_checked : bool
        The run could not be made (`failure` says why).
    status, message : str
        The run's status and end message (``""`` when not run).
    end_time : float or None
    peak, peak_time : float or None
        Largest K and when.
    sign_changes : int
        Sign changes of N(zeta) in the window.
    search_end : float or None
        Time of the last sign change (the end of the Nussbaum search seen).
    first_above : float or None
        First time K > K_max(h).
    settled_below : float or None
        First time K < K_min after the search, having reached K_min.
    guard_margin : float or None
        The deployment layer's gain-guard margin, when the scenario turns it on.
    """

    period: float
    duration: float
    window: tuple[float | None, float | None]
    failure: str
    not_checked: bool = False
    status: str = ""
    message: str = ""
    end_time: float | None = None
    peak: float | None = None
    peak_time: float | None = None
    sign_changes: int = 0
    search_end: float | None = None
    first_above: float | None = None
    settled_below: float | None = None
    guard_margin: float | None = None

    @property
    def passed(self) -> bool:
        """The run was made, ended ok, and K(t) stayed in the window."""
        return not self.failure


def gain_guard_margin(scenario: Scenario) -> float | None:
    """Return the deployment layer's gain-guard margin, None when the guard is off.

    Read defensively: the ``controller.deployment`` block (docs/deployment.md)
    may be absent from the scenario, or from this version of the project.
    """
    deployment = getattr(scenario.controller, "deployment", None)
    margin = getattr(deployment, "gain_guard_margin", None)
    return float(margin) if margin is not None else None


def sampled_check_scenario(
    scenario: Scenario,
    period: float,
    duration: float,
    gains: tuple[float, float],
    delay: bool = False,
) -> Scenario:
    """Return `scenario` switched to sampled mode at `period`, cut to `duration`, figures off.

    Parameters
    ----------
    scenario : Scenario
    period : float
        Controller period h (s).
    duration : float
        Seconds to run at most; the scenario's stop time if that is shorter.
    gains : (gamma, k_delta)
        The reviewed linked gains (command-line overrides included).
    delay : bool, optional
        Run with the one-sample computation delay (as the review's sampled loop).
    """
    stop = min(duration, scenario.simulation.stop_time)
    record_every = max(1, math.floor(RECORD_SPACING / period * (1 + 1e-12)))
    old: SimulationConfig = scenario.simulation
    # replace() keeps every other setting (limits, tolerances, substeps of a sampled run).
    simulation = replace(
        old,
        stop_time=max(stop, period),
        mode="sampled",
        period=period,
        substeps=old.substeps if old.mode == "sampled" else 1,
        output_interval=record_every * period,
        one_sample_delay=delay,
    )
    baseline, switching = scenario.controller.baseline, scenario.controller.switching
    # A known-sign or sign-switching PID: the reviewed k_Delta is its gain K.
    if baseline is not None:
        values = {**baseline.values, "gamma": gains[0], "gain": gains[1]}
        controller = replace(scenario.controller, baseline=replace(baseline, values=values))
    elif switching is not None:
        switched = replace(switching, gamma=gains[0], gain=gains[1])
        controller = replace(scenario.controller, switching=switched)
    else:
        controller_gains: NussbaumPIDGains = replace(
            scenario.controller.gains, gamma=gains[0], k_delta=gains[1]
        )
        controller = replace(scenario.controller, gains=controller_gains)
    output = replace(scenario.output, csv=False, summary=False, figures=False)
    return replace(scenario, simulation=simulation, controller=controller, output=output)


def run_scenario(scenario: Scenario) -> SimulationResult:
    """Run `scenario` as ``fmu-ctrl simulate`` would by default: FMU files isolated."""
    if scenario.plant.builtin_model is None:
        from fmu_ctrl.isolation.child import simulate_isolated

        return simulate_isolated(scenario)
    from fmu_ctrl.sim.master import simulate

    return simulate(scenario)


def check_sampled_window(
    scenario: Scenario | None,
    period: float,
    window: tuple[float | None, float | None],
    gains: tuple[float, float] | None,
    duration: float = DEFAULT_CHECK_DURATION,
    delay: bool = False,
) -> SampledCheck:
    """Run the scenario sampled at `period` and judge its K(t) against `window`.

    Parameters
    ----------
    scenario : Scenario or None
        None when only gains were given on the command line.
    period : float
        Controller period h (s).
    window : (K_min, K_max(h))
        The review's admissible window (None bounds: the window is unknown).
    gains : (gamma, k_delta) or None
        The reviewed linked gains; None for unlinked gains, which the
        simulator cannot run.
    duration : float, optional
        Seconds of the scenario to run (its stop time if shorter).
    delay : bool, optional
        Run with the one-sample computation delay (the review's ``delay``).

    Returns
    -------
    SampledCheck
    """
    if scenario is None:
        return unchecked(period, duration, window, "only gains given, no scenario to run")
    margin = gain_guard_margin(scenario)
    if gains is None:
        why = "unlinked gains (--kp/--ki/--kd): fmu-ctrl simulate cannot run them"
        return unchecked(period, duration, window, why, margin)
    k_min, k_max = window
    if k_min is None or k_max is None or not k_min < k_max:
        # Decided without a run: no K(t) can stay in an empty window.
        why = "the window [K_min, K_max(h)] is empty: no K(t) can stay in it (not run)"
        return SampledCheck(period, duration, window, why, guard_margin=margin)
    try:
        result = run_scenario(sampled_check_scenario(scenario, period, duration, gains, delay))
    except FmuCtrlError as exc:
        return unchecked(period, duration, window, f"the scenario cannot run: {exc}", margin)
    if result.status == "interrupted":
        return unchecked(period, duration, window, "the run was interrupted", margin)
    return judged_run(result, period, duration, window, margin)


def unchecked(
    period: float,
    duration: float,
    window: tuple[float | None, float | None],
    reason: str,
    margin: float | None = None,
) -> SampledCheck:
    """Return a failed check that could not run, saying why."""
    return SampledCheck(period, duration, window, reason, not_checked=True, guard_margin=margin)


def judged_run(
    result: SimulationResult,
    period: float,
    duration: float,
    window: tuple[float | None, float | None],
    margin: float | None,
) -> SampledCheck:
    """Return the verdict on a finished run's ``K_eff`` and ``N`` columns."""
    data = result.data
    # With the deployment layer on, K_applied is the gain the loop gets (K_eff is the law's).
    column = "K_applied" if "K_applied" in (data.dtype.names or ()) else "K_eff"
    times, gain, n = data["time"], data[column], data["N"]
    trace = gain_trace_verdict(times, gain, n, window)
    failure = trace.pop("failure")
    if result.status != "ok":
        ended = f"the sampled run {result.status} at t = {result.end_time:.6g} s: "
        failure = ended + (result.message or "no message") + (f"; {failure}" if failure else "")
    return SampledCheck(
        period,
        duration,
        window,
        failure,
        status=str(result.status),
        message=result.message,
        end_time=float(result.end_time),
        guard_margin=margin,
        **trace,
    )


def gain_trace_verdict(
    times: np.ndarray,
    gain: np.ndarray,
    nussbaum: np.ndarray,
    window: tuple[float | None, float | None],
) -> dict:
    """Judge a recorded K(t) against [K_min, K_max] (see the module docstring).

    Parameters
    ----------
    times, gain, nussbaum : ndarray
        Sample times, K(t) and N(zeta(t)), same length.
    window : (K_min, K_max)

    Returns
    -------
    dict
        ``failure`` ("" when K stays in the window) and the fields of
        :class:`SampledCheck` that describe the trace.
    """
    k_min, k_max = window
    verdict: dict = {"failure": "", "sign_changes": 0, "search_end": None}
    verdict |= {"first_above": None, "settled_below": None, "peak": None, "peak_time": None}
    if len(times) == 0:
        verdict["failure"] = "the sampled run recorded no sample"
        return verdict
    peak = int(np.argmax(gain))
    verdict |= {"peak": float(gain[peak]), "peak_time": float(times[peak])}
    if k_min is None or k_max is None or not k_min < k_max:
        verdict["failure"] = "the window [K_min, K_max(h)] is empty: no K(t) can stay in it"
        return verdict
    signs = np.sign(nussbaum)
    nonzero = np.flatnonzero(signs)
    flips = nonzero[1:][signs[nonzero[1:]] != signs[nonzero[:-1]]]
    verdict["sign_changes"] = len(flips)
    start = int(flips[-1]) if len(flips) else 0
    if len(flips):
        verdict["search_end"] = float(times[start])
    above = np.flatnonzero(gain > k_max)
    if len(above):
        verdict["first_above"] = float(times[above[0]])
        verdict["failure"] = (
            f"K(t) exceeds K_max(h) = {k_max:.6g} at t = {times[above[0]]:.6g} s "
            f"(peak {gain[peak]:.6g} at t = {times[peak]:.6g} s)"
        )
        return verdict
    reached = np.flatnonzero(gain[start:] >= k_min)
    if not len(reached):
        verdict["failure"] = (
            f"K(t) has not reached K_min = {k_min:.6g} after the Nussbaum search "
            f"by the end of the window, t = {times[-1]:.6g} s"
        )
        return verdict
    settled = start + int(reached[0])
    below = np.flatnonzero(gain[settled:] < k_min)
    if len(below):
        when = float(times[settled + int(below[0])])
        verdict["settled_below"] = when
        verdict["failure"] = f"K(t) falls below K_min = {k_min:.6g} at t = {when:.6g} s"
    return verdict


def with_sampled_run(review: GainReview, run: SampledCheck) -> GainReview:
    """Return `review` with the sampled-window check appended."""
    from fmu_ctrl.analysis.gains import Check

    return replace(review, checks=(*review.checks, Check("sampled_run_within_window", run.passed)))
