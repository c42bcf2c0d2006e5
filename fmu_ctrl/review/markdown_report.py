"""A design review as a Markdown report with its figures beside it (``check-gains --report``)."""

from pathlib import Path

from fmu_ctrl.review.gain_review import GainReview
from fmu_ctrl.review.gains_request import DesignRequest, DirectionReview
from fmu_ctrl.review.sampled_check import SampledCheck
from fmu_ctrl.review.text_report import (
    CHECK_LABELS,
    closed_loop_lines,
    delay_text,
    direction_lines,
    gains_lines,
    number,
    period_text,
    polynomial_text,
    recorded_lines,
    root_text,
    sampled_lines,
    sampled_run_lines,
    step_line,
)


def markdown_review(
    request: DesignRequest,
    review: GainReview,
    figures: dict[str, str],
    sampled_run: SampledCheck | None = None,
) -> str:
    """Return the review as a Markdown document.

    Parameters
    ----------
    request : DesignRequest
    review : GainReview
    figures : dict
        ``"poles"`` and ``"step"`` (when drawn) to the PNG file names beside the document.
    sampled_run : SampledCheck, optional
        The scenario run sampled (section 6).

    Returns
    -------
    str
    """
    out = [
        *markdown_input_lines(request, review),
        *markdown_polynomial_lines(review),
        *markdown_linearised_lines(review),
        *markdown_sampled_lines(review, figures),
        *markdown_step_lines(review, figures),
        *markdown_run_lines(review, sampled_run),
        *markdown_check_lines(review),
    ]
    return "\n".join(out)


def markdown_input_lines(request: DesignRequest, review: GainReview) -> list[str]:
    """Return the title, the table of inputs and where each came from, and the gains' notes."""
    m_low, m_high = review.inertia_range
    return [
        f"# Design review: {request.name}",
        "",
        "| input | value | from |",
        "|---|---|---|",
        f"| scenario | {request.name} | content hash `{request.content_hash}` |",
        f"| gains | {gains_lines(request)[0]} | {request.sources['gains']} |",
        f"| inertia range | m- = {number(m_low)}, m+ = {number(m_high)} kg m² "
        f"| {request.sources['inertia']} |",
        f"| controller | {period_text(review.period)} | {request.sources['period']} |",
        f"| computation delay | {delay_text(request.delay)} | {request.sources['delay']} |",
        "",
        *(f"{line}" for line in gains_lines(request)[1:]),
        "",
        *markdown_direction_lines(request.direction),
    ]


def markdown_direction_lines(direction: DirectionReview | None) -> list[str]:
    """Return the section on the control directions the controller covers, when reviewed."""
    if direction is None:
        return []
    return ["## Control directions", "", *(f"- {line}" for line in direction_lines(direction)), ""]


def markdown_polynomial_lines(review: GainReview) -> list[str]:
    """Return section 1: the error polynomial and the table of its roots."""
    p = review.polynomial
    return [
        "## 1. Error polynomial",
        "",
        f"`{polynomial_text(p.coefficients)}`: Hurwitz **{'yes' if p.hurwitz else 'no'}**.",
        "",
        "| root | damping ratio | natural frequency [rad/s] |",
        "|---|---|---|",
        *(
            f"| {root_text(r)} | {number(z)} | {number(w)} |"
            for r, z, w in zip(p.roots, p.damping, p.natural_frequency, strict=True)
        ),
        "",
    ]


def markdown_linearised_lines(review: GainReview) -> list[str]:
    """Return section 2: the linearised closed loop per joint, as a code block."""
    return [
        "## 2. Closed loop per joint, linearised",
        "",
        "Gravity and Coriolis dropped, effective gain K = (k_Δ + κ_Δ)·|N(ζ)|:",
        "",
        *(f"    {line}" for line in closed_loop_lines(review)),
        "",
    ]


def markdown_sampled_lines(review: GainReview, figures: dict[str, str]) -> list[str]:
    """Return section 3: the sampled loop, the table of gain bounds and the pole map."""
    out = [
        "## 3. Sampled controller",
        "",
        *(f"    {line}" for line in sampled_lines(review)),
        "",
        "| bound | value | where |",
        "|---|---|---|",
        f"| K_min (python-control) | {number(review.continuous.k_min)} | continuous loop, m+ |",
        f"| Routh m+ a0/a1 | {number(review.k_min_routh)} | continuous loop, m+ |",
    ]
    if review.sampled is not None:
        k_lo, k_hi = review.window
        out += [
            f"| K_low(h) | {number(review.sampled.k_min)} | sampled loop, m+ |",
            f"| K_max(h) | {number(review.sampled.k_max)} | sampled loop, m- |",
            f"| window | [{number(k_lo)}, {number(k_hi)}] "
            f"| {'**empty**' if review.window_empty else 'not empty'} |",
        ]
    return [*out, "", f"![pole map]({figures['poles']})" if "poles" in figures else "", ""]


def markdown_step_lines(review: GainReview, figures: dict[str, str]) -> list[str]:
    """Return section 4: the error filter's step response and its figure when drawn."""
    out = ["## 4. Step response of the error filter", "", step_line(review) + ".", ""]
    if "step" in figures:
        out += [f"![step response]({figures['step']})", ""]
    return out


def markdown_run_lines(review: GainReview, sampled_run: SampledCheck | None) -> list[str]:
    """Return sections 5 and 6: the recorded gain and the scenario run sampled, when present."""
    out = []
    if review.recorded is not None:
        out += ["## 5. Recorded gain", "", *(f"{line}." for line in recorded_lines(review)), ""]
    if sampled_run is not None:
        # Numbered after the recorded gain's section, or in its place without one.
        item = 5 if review.recorded is None else 6
        out += [f"## {item}. The scenario run sampled", ""]
        out += [*(f"- {line}" for line in sampled_run_lines(sampled_run)), ""]
    return out


def markdown_check_lines(review: GainReview) -> list[str]:
    """Return the table of checks and the verdict, ending with an empty line."""
    out = ["## Checks", "", "| check | result |", "|---|---|"]
    out += [
        f"| {CHECK_LABELS[c.name]} | {'pass' if c.passed else '**FAIL**'} |" for c in review.checks
    ]
    return [*out, "", f"**{'All checks pass.' if review.passed else 'A check failed.'}**", ""]


def figure_names(report: Path) -> dict[str, str]:
    """Return the PNG file names written beside a Markdown report ``NAME.md``."""
    return {"poles": f"{report.stem}_poles.png", "step": f"{report.stem}_step.png"}


def write_report(
    request: DesignRequest,
    review: GainReview,
    report: Path,
    sampled_run: SampledCheck | None = None,
) -> list[Path]:
    """Write the Markdown review and its figures; return the files written.

    Parameters
    ----------
    request : DesignRequest
    review : GainReview
    report : Path
        The Markdown file; the PNGs go beside it.
    sampled_run : SampledCheck, optional

    Returns
    -------
    list of Path
    """
    # Imported here: matplotlib and the writer are needed only for a report.
    from fmu_ctrl.outputs.write import atomic_write_bytes
    from fmu_ctrl.review.plots import review_figures

    report.parent.mkdir(parents=True, exist_ok=True)
    names = figure_names(report)
    images = review_figures(review)
    written = []
    for key, payload in images.items():
        written.append(report.parent / names[key])
        atomic_write_bytes(written[-1], payload)
    drawn = {k: v for k, v in names.items() if k in images}
    document = markdown_review(request, review, drawn, sampled_run)
    atomic_write_bytes(report, document.encode("utf-8"))
    return [*written, report]
