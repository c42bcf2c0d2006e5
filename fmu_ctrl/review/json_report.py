"""A design review as JSON (``check-gains --json``): the same figures as the text, as data."""

import json
import math
from typing import Any

from fmu_ctrl.review.gain_review import GainReview
from fmu_ctrl.review.gains_request import DesignRequest, DirectionReview
from fmu_ctrl.review.sampled_check import SampledCheck


def json_review(
    request: DesignRequest, review: GainReview, sampled_run: SampledCheck | None = None
) -> dict[str, Any]:
    """Return the review as a JSON-ready dict (infinite bounds as None, roots as [re, im]).

    Parameters
    ----------
    request : DesignRequest
    review : GainReview
    sampled_run : SampledCheck, optional

    Returns
    -------
    dict
    """
    k_lo, k_hi = review.window
    return {
        "scenario": {"name": request.name, "content_hash": request.content_hash},
        "sources": dict(request.sources),
        "gains": gains_json(review),
        "inertia_range": list(review.inertia_range),
        "error_polynomial": polynomial_json(review),
        "closed_loop": {
            "K_min": finite_or_none(review.continuous.k_min),
            "K_min_routh": review.k_min_routh,
        },
        "sampled": sampled_json(review),
        "window": {
            "K_min": finite_or_none(k_lo),
            "K_max": finite_or_none(k_hi),
            "empty": review.window_empty,
        },
        "step": step_json(review),
        "recorded_gain": recorded_json(review),
        "sampled_run": sampled_run_json(sampled_run),
        "direction": direction_json(request.direction),
        "checks": {c.name: c.passed for c in review.checks},
        "passed": review.passed,
    }


def direction_json(direction: DirectionReview | None) -> dict[str, Any] | None:
    """Return the direction coverage as a JSON-ready dict (kappa and covered None when unknown)."""
    if direction is None:
        return None
    kappa = [list(row) for row in direction.kappa] if direction.kappa is not None else None
    return {
        "controller": direction.controller,
        "covers": direction.covers,
        "kappa": kappa,
        "covered": direction.covered,
        "reason": direction.reason,
        "wrong_sign_detectable": direction.detectable,
        "detectability": direction.detectability or None,
    }


def finite_or_none(value: float | None) -> float | None:
    """Return `value` when it is a finite number, else None (JSON has no infinity)."""
    return value if value is not None and math.isfinite(value) else None


def gains_json(review: GainReview) -> dict[str, Any]:
    """Return the reviewed gains and whether they are linked, as a JSON-ready dict."""
    g = review.gains
    return {"k_p": g.k_p, "k_i": g.k_i, "k_d": g.k_d, "gamma": g.gamma, "linked": g.linked}


def polynomial_json(review: GainReview) -> dict[str, Any]:
    """Return the error polynomial, its roots as [re, im] and their damping, JSON-ready."""
    p = review.polynomial
    return {
        "coefficients": list(p.coefficients),
        "roots": [[r.real, r.imag] for r in p.roots],
        "damping": [finite_or_none(z) for z in p.damping],
        "natural_frequency": list(p.natural_frequency),
        "hurwitz": p.hurwitz,
    }


def sampled_json(review: GainReview) -> dict[str, Any] | None:
    """Return the sampled loop's gain bounds as a JSON-ready dict, None when continuous."""
    if review.sampled is None:
        return None
    return {
        "period": review.period,
        "one_sample_delay": review.delay,
        "K_low": finite_or_none(review.sampled.k_min),
        "K_max": finite_or_none(review.sampled.k_max),
        "is_interval": review.sampled.is_interval,
    }


def step_json(review: GainReview) -> dict[str, Any] | None:
    """Return the error filter's step response as a JSON-ready dict, None when not Hurwitz."""
    if review.step is None:
        return None
    return {
        "rise_time": review.step.rise_time,
        "settling_time": review.step.settling_time,
        "overshoot": review.step.overshoot,
    }


def recorded_json(review: GainReview) -> dict[str, Any] | None:
    """Return a run's recorded gain against K_max(h) as a JSON-ready dict, None without one."""
    r = review.recorded
    if r is None:
        return None
    return {
        "source": r.source,
        "peak": r.peak,
        "peak_time": r.peak_time,
        "fraction_above_K_max": r.fraction_above,
        "first_above_K_max": r.first_above,
    }


def sampled_run_json(run: SampledCheck | None) -> dict[str, Any] | None:
    """Return the sampled run's verdict as a JSON-ready dict, None when there is none."""
    if run is None:
        return None
    return {
        "checked": not run.not_checked,
        "passed": run.passed,
        "failure": run.failure,
        "period": run.period,
        "duration": run.duration,
        "status": run.status,
        "message": run.message,
        "end_time": run.end_time,
        "peak": run.peak,
        "peak_time": run.peak_time,
        "N_sign_changes": run.sign_changes,
        "search_end": run.search_end,
        "first_above_K_max": run.first_above,
        "first_below_K_min_after_search": run.settled_below,
        "gain_guard_margin": run.guard_margin,
    }


def json_text(
    request: DesignRequest, review: GainReview, sampled_run: SampledCheck | None = None
) -> str:
    """Return :func:`json_review` as indented JSON text ending with a newline."""
    document = json_review(request, review, sampled_run)
    return json.dumps(document, indent=2, allow_nan=False) + "\n"
