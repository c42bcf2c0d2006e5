"""A design review as the text the terminal shows: the numbered checks and their figures.

Pure formatting of a :class:`~fmu_ctrl.review.gains_request.DesignRequest` and its
:class:`~fmu_ctrl.review.gain_review.GainReview` (Markdown in
:mod:`fmu_ctrl.review.markdown_report`, JSON in :mod:`fmu_ctrl.review.json_report`).
Nothing here depends on the clock or the machine, so two reviews of one design
are byte-identical.
"""

import math

from fmu_ctrl.analysis.gains import GainWindow
from fmu_ctrl.review.gain_review import GainReview
from fmu_ctrl.review.gains_request import DesignRequest, DirectionReview
from fmu_ctrl.review.sampled_check import SampledCheck

CHECK_LABELS = {
    "error_polynomial_hurwitz": "error polynomial k_d s^2 + k_p s + k_i is Hurwitz",
    "closed_loop_stabilisable": "some effective gain K makes the linearised loop Hurwitz",
    "sampled_stable_gains_form_an_interval": "the sampled loop's stable gains form one interval",
    "gain_window_not_empty": "the window [K_min, K_max(h)] is not empty",
    "recorded_gain_within_window": "the recorded gain K(t) stays below K_max(h)",
    "sampled_run_within_window": "the scenario run sampled keeps K(t) in [K_min, K_max(h)]",
    "controller_covers_kappa": "the controller covers the plant's control direction plant.kappa",
    "wrong_sign_detectable": "the sign monitor sees a wrong sign of the heaviest joint",
}


def number(value: float | None) -> str:
    """Return a number with 6 significant digits; ``inf`` and ``-`` for none."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    if math.isinf(value):
        return "inf"
    return f"{value:.6g}"


def root_text(root: complex) -> str:
    """Return a root as ``-0.5`` or ``-0.5 +/- 0.866j`` style text (one of a pair)."""
    if root.imag == 0.0:
        return number(root.real)
    sign = "+" if root.imag > 0 else "-"
    return f"{number(root.real)} {sign} {number(abs(root.imag))}j"


def polynomial_text(coefficients: tuple[float, ...], variable: str = "s") -> str:
    """Return ``0.1 s^2 + 0.1 s + 0.025`` from coefficients, highest power first."""
    degree = len(coefficients) - 1
    terms = []
    for k, c in enumerate(coefficients):
        power = degree - k
        monomial = "" if power == 0 else (variable if power == 1 else f"{variable}^{power}")
        terms.append(f"{number(c)} {monomial}".strip())
    return " + ".join(terms).replace("+ -", "- ")


def gains_lines(request: DesignRequest) -> list[str]:
    """Return the lines describing the gains and whether they are linked."""
    g = request.gains
    lines = [f"k_p = {number(g.k_p)}, k_i = {number(g.k_i)}, k_d = {number(g.k_d)}"]
    if g.gamma is not None:
        lines.append(
            f"linked: gamma = {number(g.gamma)}, k_Delta = {number(g.k_d)} "
            "(k_p = 2 gamma k_Delta, k_i = gamma^2 k_Delta, k_d = k_Delta)"
        )
    elif g.linked:
        lines.append(f"given separately, but linked: k_p^2 = 4 k_i k_d, gamma = {number(g.a1 / 2)}")
    else:
        lines.append(
            "NOTE: given separately, these gains break the paper's linking "
            "(k_p^2 != 4 k_i k_d); the reviewed Psi is e' + (k_p/k_d) e + (k_i/k_d) int(e), "
            "which fmu-ctrl simulate cannot run"
        )
    return lines


def closed_loop_lines(review: GainReview) -> list[str]:
    """Return the lines of the continuous closed-loop section (item 2)."""
    m_low, m_high = review.inertia_range
    g = review.gains
    named = " (2 gamma, gamma^2)" if g.gamma is not None else " (k_p/k_d, k_i/k_d)"
    return [
        f"closed loop per joint: m s^3 + K s^2 + {number(g.a1)} K s + {number(g.a0)} K".replace(
            "+ -", "- "
        )
        + f"{named}, m in [{number(m_low)}, {number(m_high)}]",
        f"K_min = {number(review.continuous.k_min)} (python-control, at m+); "
        f"Routh m+ a0/a1 = {number(review.k_min_routh)}",
    ]


def sampled_lines(review: GainReview) -> list[str]:
    """Return the lines of the sampled-loop section (item 3)."""
    if review.sampled is None:
        return ["sampled loop: not reviewed (continuous controller; --period H reviews it)"]
    s: GainWindow = review.sampled
    k_lo, k_hi = review.window
    verdict = "EMPTY" if review.window_empty else "not empty"
    delay = ", one-sample computation delay" if review.delay else ""
    return [
        f"sampled loop, h = {number(review.period)} s (ZOH plant, forward-Euler integral, "
        f"measured velocity{delay}):",
        f"K_low(h) = {number(s.k_min)} at m+, K_max(h) = {number(s.k_max)} at m-"
        + ("" if s.is_interval else " (stable gains NOT one interval)"),
        f"window [max(K_min, K_low(h)), K_max(h)] = [{number(k_lo)}, {number(k_hi)}]: {verdict}",
    ]


def recorded_lines(review: GainReview) -> list[str]:
    """Return item 5: a run's K(t) against the window, or nothing without a trace."""
    r = review.recorded
    if r is None:
        return []
    lines = [
        f"recorded gain K(t) of {r.source}: peak {number(r.peak)} at t = {number(r.peak_time)} s"
    ]
    if r.fraction_above is None:
        lines.append("no upper bound without a period (--period H checks a sampled deployment)")
    elif r.first_above is None:
        lines.append(f"stays below K_max(h) = {number(review.window[1])} for the whole run")
    else:
        lines.append(
            f"above K_max(h) = {number(review.window[1])} for {100 * r.fraction_above:.3g} % "
            f"of the run, first at t = {number(r.first_above)} s: the adaptation will push "
            "this sampled loop out of its window"
        )
    return lines


def sampled_run_lines(run: SampledCheck | None) -> list[str]:
    """Return the item of the scenario run sampled: its K(t) against the window, the guard."""
    if run is None:
        return []
    if run.not_checked:
        return [f"sampled window not checked: {run.failure}"]
    k_min, k_max = run.window
    lines = (
        []
        if not run.status
        else [
            f"the scenario run sampled at h = {number(run.period)} s for its first "
            f"{number(run.duration)} s (or to its stop time): {run.status}, "
            f"t = {number(run.end_time)} s",
            f"K(t) peak {number(run.peak)} at t = {number(run.peak_time)} s; N(zeta) changed sign "
            f"{run.sign_changes} times"
            + (f", last at t = {number(run.search_end)} s" if run.search_end is not None else ""),
        ]
    )
    if run.guard_margin is not None:
        bound = run.guard_margin * k_max if k_max is not None else None
        lines.append(
            f"gain guard on: the window is enforced at run time, K held at or below "
            f"margin {number(run.guard_margin)} x K_max(h) = {number(bound)}"
        )
    else:
        lines.append(
            "gain guard off (controller.deployment.gain_guard_margin): "
            "nothing holds K in the window at run time"
        )
    if run.passed:
        lines.append(
            f"K(t) stays in [{number(k_min)}, {number(k_max)}] (below K_min only during "
            "the Nussbaum search)"
        )
    else:
        lines.append(f"sampled window FAILED: {run.failure}")
    return lines


def direction_lines(direction: DirectionReview | None) -> list[str]:
    """Return what the controller covers and its verdict on the plant's kappa (or the note)."""
    if direction is None:
        return []
    if direction.covered is None:
        verdict = f"NOTE: {direction.reason}"
    else:
        verdict = f"{'covered' if direction.covered else 'NOT covered'}: {direction.reason}"
    lines = [f"{direction.controller} covers {direction.covers}", verdict]
    if direction.detectable is not None:
        seen = "detectable" if direction.detectable else "NOT detectable"
        lines.append(f"{seen}: {direction.detectability}")
    return lines


def numbered(item: int, lines: list[str]) -> list[str]:
    """Return lines as item `item` of a numbered list, continuation lines indented."""
    return [f"{f'{item}.' if k == 0 else '  '} {line}" for k, line in enumerate(lines)]


def step_line(review: GainReview) -> str:
    """Return the step-response line (item 4)."""
    if review.step is None:
        return "error filter step response: none (the error polynomial is not Hurwitz)"
    st = review.step
    return (
        f"error filter k_i/(k_d s^2 + k_p s + k_i) step: rise time {number(st.rise_time)} s, "
        f"settling time {number(st.settling_time)} s (2 %), overshoot {number(st.overshoot)} %"
    )


def text_review(
    request: DesignRequest, review: GainReview, sampled_run: SampledCheck | None = None
) -> str:
    """Return the review as the terminal shows it.

    Parameters
    ----------
    request : DesignRequest
    review : GainReview
    sampled_run : SampledCheck, optional
        The scenario run sampled (item 6), when the period is sampled.

    Returns
    -------
    str
        Ends with a newline.
    """
    p = review.polynomial
    m_low, m_high = review.inertia_range
    lines = [
        f"design review   {request.name} (sha256 {request.content_hash[:16]})",
        f"gains           {gains_lines(request)[0]} [{request.sources['gains']}]",
        *(f"                {line}" for line in gains_lines(request)[1:]),
        f"inertia         m- = {number(m_low)}, m+ = {number(m_high)} kg m^2 "
        f"[{request.sources['inertia']}]",
        f"period          {period_text(review.period)} [{request.sources['period']}]",
        f"delay           {delay_text(request.delay)} [{request.sources['delay']}]",
        *(
            f"{'directions' if k == 0 else '':<16}{line}"
            for k, line in enumerate(direction_lines(request.direction))
        ),
        "",
        f"1. error polynomial {polynomial_text(p.coefficients)}",
        "   root                 damping    natural frequency [rad/s]",
        *(
            f"   {root_text(r):<20} {number(z):<10} {number(w)}"
            for r, z, w in zip(p.roots, p.damping, p.natural_frequency, strict=True)
        ),
        f"   Hurwitz: {'yes' if p.hurwitz else 'NO'}",
        *numbered(2, closed_loop_lines(review)),
        *numbered(3, sampled_lines(review)),
        *numbered(4, [step_line(review)]),
        *(numbered(5, recorded_lines(review)) if review.recorded else []),
        *numbered(5 if review.recorded is None else 6, sampled_run_lines(sampled_run)),
        "",
        "checks",
        *(f"  {'PASS' if c.passed else 'FAIL'}  {CHECK_LABELS[c.name]}" for c in review.checks),
        f"result          {'all checks pass' if review.passed else 'a check FAILED'}",
    ]
    return "\n".join(lines) + "\n"


def delay_text(delay: bool) -> str:
    """Return the computation delay of the reviewed sampled loop as text."""
    return "one sample (the command of sample k is applied at k + 1)" if delay else "none"


def period_text(period: float | None) -> str:
    """Return the controller period as text."""
    return "continuous" if period is None else f"sampled, h = {number(period)} s"
