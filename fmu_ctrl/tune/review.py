"""The design review (``fmu-ctrl check-gains``) of the best gains a study found.

The same library calls as ``check-gains SCENARIO``: the review of the gains,
the direction check, and, for a sampled controller, the scenario run at its
period with K(t) judged against the window (its first
:data:`~fmu_ctrl.review.sampled_check.DEFAULT_CHECK_DURATION` seconds).
"""

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from fmu_ctrl.scenario.scenario import scenario_from_document


@dataclass(frozen=True)
class BestReview:
    """The review's verdict, its text (as check-gains prints it) and the report's files."""

    passed: bool
    text: str
    written: list[Path]


def review_best(document: dict[str, Any], source: str, report: Path) -> BestReview:
    """Review the best gains in `document` (a study scenario with them set); write `report`.

    Parameters
    ----------
    document : dict
        The scenario document of the first study scenario with the best parameters.
    source : str
        How messages name it.
    report : Path
        The Markdown review (its figures beside it, ``review_poles.png``, ``review_step.png``).
    """
    from fmu_ctrl.review.gain_review import review_gains
    from fmu_ctrl.review.gains_request import design_request, with_direction_check
    from fmu_ctrl.review.markdown_report import write_report
    from fmu_ctrl.review.sampled_check import (
        DEFAULT_CHECK_DURATION,
        check_sampled_window,
        with_sampled_run,
    )
    from fmu_ctrl.review.text_report import text_review

    scenario = scenario_from_document(document, report.with_suffix(".json"), source)
    request = design_request(scenario)
    review = review_gains(request.gains, request.inertia_range, request.period, None,
                          request.delay)  # fmt: skip
    review = with_direction_check(review, request)
    run = None
    if request.period is not None:
        g = request.gains
        gains = (g.gamma, g.k_d) if g.gamma is not None else None
        run = check_sampled_window(scenario, request.period, review.window, gains,
                                   DEFAULT_CHECK_DURATION, request.delay)  # fmt: skip
        review = with_sampled_run(review, run)
    text = text_review(request, review, run)
    written = write_report(request, review, report, run)
    return BestReview(review.passed, text, written)
