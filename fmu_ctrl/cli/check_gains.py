"""``fmu-ctrl check-gains``: the design review of the gains (Hurwitz, gain window, sampled loop)."""

import argparse
import math
from pathlib import Path
from typing import TYPE_CHECKING

from fmu_ctrl.cli.arguments import Commands, add_set_flag, command_line_number, read_cli_document
from fmu_ctrl.exceptions import InputError
from fmu_ctrl.files import NotARegularFile, refuse_unsafe_target
from fmu_ctrl.outputs.echo import quote_text
from fmu_ctrl.sim.status import EXIT_FAILED, EXIT_OK

if TYPE_CHECKING:
    from fmu_ctrl.review.gain_review import GainReview
    from fmu_ctrl.review.gains_request import DesignRequest
    from fmu_ctrl.review.sampled_check import SampledCheck
    from fmu_ctrl.review.sweep_review import Envelope
    from fmu_ctrl.scenario.scenario import Scenario


CHECK_GAINS_NUMBERS = {
    "--gamma": "linking parameter gamma (overrides the scenario's)",
    "--k-delta": "constant gain k_Delta (overrides the scenario's)",
    "--kp": "unlinked proportional gain (with --ki and --kd)",
    "--ki": "unlinked integral gain",
    "--kd": "unlinked derivative gain (> 0)",
    "--period": "controller period h [s]: review the sampled loop",
}


def add_parser(commands: Commands) -> None:
    """Add ``check-gains``: the design review of the gains."""
    check = commands.add_parser(
        "check-gains", help="design review of the gains (Hurwitz, gain window, sampled loop)"
    )
    check.add_argument("scenario", type=Path, nargs="?", help="scenario JSON file (optional)")
    add_set_flag(check)
    for flag, meaning in CHECK_GAINS_NUMBERS.items():
        check.add_argument(flag, metavar=flag.strip("-").upper().replace("-", "_"), help=meaning)
    check.add_argument(
        "--inertia",
        nargs=2,
        metavar=("MMIN", "MMAX"),
        help="inertia range [kg m^2] (default: the scenario's or built-in arm's)",
    )
    check.add_argument(
        "--k-eff",
        type=Path,
        metavar="RESULTS_CSV",
        help="check a run's recorded K(t) (e.g. the continuous run) against K_max(h)",
    )
    check.add_argument(
        "--check-duration", metavar="SECONDS",
        help="with a sampled period: seconds of the scenario run sampled to check K(t) "
        "against the window (default 20, or the stop time if shorter)",
    )  # fmt: skip
    check.add_argument(
        "--one-sample-delay", action="store_true",
        help="review the sampled loop with a one-sample computation delay (as the scenario's "
        "simulation.one_sample_delay)",
    )  # fmt: skip
    check.add_argument("--report", type=Path, help="write a Markdown review (PNGs beside it)")
    check.add_argument(
        "--sweep", type=Path, metavar="RUNS_CSV",
        help="add a sweep's envelope (its runs.csv, docs/sweeps.md) to the review",
    )  # fmt: skip
    check.add_argument("--json", action="store_true", help="print the review as JSON")
    check.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Run ``fmu-ctrl check-gains``: exit 0 when every check passes, 1 when one fails."""
    from fmu_ctrl.review.gain_review import review_gains
    from fmu_ctrl.review.gains_request import (
        design_request,
        recorded_gain_trace,
        with_direction_check,
    )
    from fmu_ctrl.review.json_report import json_text
    from fmu_ctrl.review.sampled_check import with_sampled_run
    from fmu_ctrl.review.text_report import text_review

    n, unlinked, inertia = command_line_gains(args)
    if args.report is not None:
        refuse_unsafe_target(args.report)  # before the review's work; the writer checks again
    envelope = None
    if args.sweep is not None:  # read before the review's work: bad input fails fast
        from fmu_ctrl.review.sweep_review import read_envelope

        envelope = read_envelope(args.sweep)
    trace = None
    if args.k_eff is not None:
        trace = recorded_gain_trace(args.k_eff)
    scenario = gains_scenario(args)
    try:
        request = design_request(
            scenario, gamma=n["--gamma"], k_delta=n["--k-delta"],
            unlinked=unlinked if unlinked[0] is not None else None,
            inertia=inertia, period=n["--period"], delay=args.one_sample_delay,
        )  # fmt: skip
        review = review_gains(request.gains, request.inertia_range, request.period, trace,
                              request.delay)  # fmt: skip
        review = with_direction_check(review, request)
    except InputError:
        raise
    except (ArithmeticError, ValueError) as exc:  # overflow; LinAlgError on inf or nan
        raise beyond_double_precision(exc) from None
    run = sampled_window(args, request, review, scenario)
    if run is not None:
        review = with_sampled_run(review, run)
    try:
        text = json_text(request, review, run) if args.json else text_review(request, review, run)
    except (ArithmeticError, ValueError) as exc:  # e.g. squaring a gain near 1e308
        raise beyond_double_precision(exc) from None
    print(text, end="")
    if envelope is not None and not args.json:
        print(f"envelope        {envelope.tracking}/{envelope.runs} runs of the sweep track")
    if args.report is not None:
        write_review_report(args, request, review, run, envelope)
    return EXIT_OK if review.passed else EXIT_FAILED


def command_line_gains(
    args: argparse.Namespace,
) -> tuple[dict[str, float | None], tuple[float | None, ...], tuple[float | None, ...] | None]:
    """Return the numbers given as flags, the unlinked gains and the inertia range (None: none).

    Raises
    ------
    InputError
        If a number does not parse or only some of --kp, --ki, --kd are given.
    """
    n = {flag: command_line_number(flag, getattr(args, flag[2:].replace("-", "_")))
         for flag in CHECK_GAINS_NUMBERS}  # fmt: skip
    unlinked = (n["--kp"], n["--ki"], n["--kd"])
    if any(v is not None for v in unlinked) and not all(v is not None for v in unlinked):
        raise InputError("--kp, --ki and --kd go together")
    inertia = None
    if args.inertia is not None:
        inertia = tuple(command_line_number("--inertia", v) for v in args.inertia)
    return n, unlinked, inertia


def write_review_report(
    args: argparse.Namespace,
    request: "DesignRequest",
    review: "GainReview",
    run: "SampledCheck | None",
    envelope: "Envelope | None",
) -> None:
    """Write ``--report`` (and the sweep's envelope beside it); print what was written."""
    from fmu_ctrl.outputs.directory import os_reason
    from fmu_ctrl.review.markdown_report import write_report

    try:
        written = write_report(request, review, args.report, run)
    except NotARegularFile:
        raise
    except OSError as exc:
        reason = os_reason(exc)
        if isinstance(exc, FileExistsError | NotADirectoryError):
            reason = "a parent is not a directory"
        raise InputError(f"{args.report}: cannot write the report: {reason}") from None
    if envelope is not None:
        from fmu_ctrl.review.sweep_review import append_envelope

        written = [*written[:-1], *append_envelope(args.report, args.sweep)]
    if not args.json:
        print(f"report          {', '.join(quote_text(str(p)) for p in written)}")


def beyond_double_precision(exc: Exception) -> InputError:
    """Return the one-line error for gains or a period a double-precision review cannot take."""
    return InputError(
        "check-gains: the gains or the period are beyond what a double-precision review "
        f"can compute ({type(exc).__name__}: {quote_text(str(exc))})"
    )


def gains_scenario(args: argparse.Namespace) -> "Scenario | None":
    """Return check-gains' scenario, ``--set`` applied; None without one."""
    if args.scenario is None:
        if args.overrides:
            raise InputError("--set needs a scenario file")
        return None
    from fmu_ctrl.scenario.scenario import checked_scenario

    return checked_scenario(read_cli_document(args.scenario, args), args.scenario)


def sampled_window(
    args: argparse.Namespace,
    request: "DesignRequest",
    review: "GainReview",
    scenario: "Scenario | None",
) -> "SampledCheck | None":
    """Run the scenario sampled at the reviewed period and judge K(t); None when continuous."""
    if request.period is None:
        return None
    from fmu_ctrl.review.sampled_check import DEFAULT_CHECK_DURATION, check_sampled_window

    g = request.gains
    gains = (g.gamma, g.k_d) if g.gamma is not None else None
    duration = command_line_number("--check-duration", args.check_duration)
    if duration is None:
        duration = DEFAULT_CHECK_DURATION
    elif not (math.isfinite(duration) and duration > 0.0):
        raise InputError(f"--check-duration must be a finite number > 0, got {duration:g}")
    return check_sampled_window(scenario, request.period, review.window, gains, duration,
                                request.delay)  # fmt: skip
