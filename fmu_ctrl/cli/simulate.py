"""``fmu-ctrl simulate``: run a scenario, write its results, say how it ended."""

import argparse
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any

from fmu_ctrl.cli.arguments import (
    Commands,
    add_compile_sources_flag,
    add_limit_flags,
    add_set_flag,
    add_verbose_flag,
    cli_overrides,
    load_checked_scenario,
    positive_float,
    read_cli_document,
)
from fmu_ctrl.cli.fmi_logging import add_fmi_logging_flags, fmi_logging_to
from fmu_ctrl.cli.run_report import print_run_summary
from fmu_ctrl.exceptions import InputError
from fmu_ctrl.outputs.echo import quote_text
from fmu_ctrl.outputs.progress import TimeBar
from fmu_ctrl.sim.status import EXIT_FAILED, EXIT_INTERRUPTED, RunStatus

if TYPE_CHECKING:
    from collections.abc import Callable

    from fmu_ctrl.outputs.directory import OutputDirectory
    from fmu_ctrl.outputs.figure_worker import FigureWorker
    from fmu_ctrl.process.interrupts import RunSignals
    from fmu_ctrl.scenario.scenario import Scenario
    from fmu_ctrl.sim.recording import SimulationResult


def add_parser(commands: Commands) -> None:
    """Add ``simulate``: run a scenario and write its results."""
    simulate = commands.add_parser("simulate", help="run a scenario and write its results")
    simulate.add_argument("scenario", type=Path, help="scenario JSON file (- reads stdin)")
    simulate.add_argument("-o", "--out", type=Path,
                          help="output folder (default: the scenario's)")  # fmt: skip
    simulate.add_argument("--stop-time", type=positive_float, help="override the stop time [s]")
    add_set_flag(simulate)
    talk = simulate.add_mutually_exclusive_group()
    talk.add_argument("--quiet", action="store_true", help="no progress bar, no summary")
    add_verbose_flag(talk, "the settings that ran and every file written")
    simulate.add_argument(
        "--isolate", action=argparse.BooleanOptionalAction, default=None,
        help="load the FMU in a child process under a watchdog, so a crash or hang in it "
        "keeps the results so far (default: on for FMU files, off for the built-in plant)",
    )  # fmt: skip
    simulate.add_argument(
        "--timeout", type=positive_float, metavar="SECONDS",
        help="watchdog: kill the FMU process after this long without progress "
        "(default 60; implies --isolate)",
    )  # fmt: skip
    add_compile_sources_flag(simulate)
    add_fmi_logging_flags(simulate)
    add_limit_flags(simulate)
    simulate.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Run ``fmu-ctrl simulate``.

    The signal handling is installed first and the output directory checked
    and locked before the FMU is touched: nothing computed can be lost to a
    signal or to a directory that turns out unusable after the run.
    """
    from fmu_ctrl.outputs.figure_worker import figure_worker_started, rehearsing
    from fmu_ctrl.process.interrupts import RunSignals

    # The figure worker starts as soon as the file is parsed, before it is checked: its
    # matplotlib loads while this process checks the scenario and loads the run's
    # modules (it is stopped at once if the scenario is refused or writes no figures).
    # An isolated run's child starts next, while the output folder is checked; it
    # touches the FMU only once run() gives it the go.
    with RunSignals(leaving_after_interrupt=True) as signals:
        document = read_cli_document(args.scenario, args)
        with figure_worker_started(may_ask_for_figures(document)) as worker:
            scenario = load_checked_scenario(args.scenario, args, document)
            figures = rehearsing(worker, scenario)
            with fmi_logging_to(args):  # --fmi-logging, --debug-logging: files written after
                status = run_and_write(args, scenario, signals, figures)
    return EXIT_INTERRUPTED if signals.interrupted else status


def may_ask_for_figures(document: dict[str, Any]) -> bool:
    """Whether a scenario document, not yet checked, may ask for figures.

    Only an explicit ``"figures": false`` says no: a peek so that the figure
    worker can start before the check; the checked scenario decides
    (:func:`fmu_ctrl.outputs.figure_worker.rehearsing` stops a worker it does not need).
    """
    output = document.get("output")
    return not (isinstance(output, dict) and output.get("figures") is False)


def run_and_write(
    args: argparse.Namespace,
    scenario: "Scenario",
    signals: "RunSignals",
    figures: "FigureWorker | None",
) -> int:
    """Run the checked scenario and write its results; return the exit status."""
    from fmu_ctrl.outputs.directory import OutputDirectory
    from fmu_ctrl.outputs.write import output_file_names

    with run_function(args, scenario) as run:
        with OutputDirectory(args.out or scenario.output.directory) as directory:
            # The user's own results.csv or positions.png is never replaced.
            directory.refuse_foreign(output_file_names(scenario))
            result = run_watched(run, scenario, signals, args.quiet)
            talk = {"verbose": args.verbose, "overrides": cli_overrides(args)}
            return write_and_report(result, scenario, directory, signals, args.quiet, figures,
                                    **talk)  # fmt: skip


def run_watched(
    run: "Callable[..., SimulationResult]", scenario: "Scenario", signals: "RunSignals", quiet: bool
) -> "SimulationResult":
    """Run the scenario; the first interrupt ends it with the rows recorded so far."""
    from fmu_ctrl.isolation.child import result_from_rows

    rows: list[list[float]] = []
    started = time.perf_counter()
    try:
        with TimeBar(scenario.simulation.stop_time, quiet) as progress:
            with signals.interruptible():
                return run(scenario, progress, rows.append)
    except KeyboardInterrupt:
        # Raised outside the master's own handler (e.g. while it released the FMU).
        message = "interrupted by the user"
        return result_from_rows(
            scenario, rows, RunStatus.INTERRUPTED, message, time.perf_counter() - started
        )


def write_and_report(
    result: "SimulationResult",
    scenario: "Scenario",
    directory: "OutputDirectory",
    signals: "RunSignals",
    quiet: bool,
    figures: "FigureWorker | None" = None,
    verbose: bool = False,
    overrides: dict[str, Any] | None = None,
) -> int:
    """Write the results (interrupts held back), print the end of the run; return the status.

    `verbose` adds the settings that ran (`overrides`: the ``--set`` ones) and every file.
    """
    from fmu_ctrl.outputs.directory import OutputWriteError
    from fmu_ctrl.outputs.write import write_outputs
    from fmu_ctrl.process.interrupts import masked

    failure = None
    with masked():  # never half the files: summary.json is written last
        try:
            written = write_outputs(result, scenario, directory, lambda: signals.interrupted,
                                    figures)  # fmt: skip
        except OutputWriteError as exc:
            failure, written = exc, []
    if not quiet:
        print_run_summary(result, directory.given, written, scenario.output.tracking_tolerance)
    if verbose:
        from fmu_ctrl.cli.verbose import run_lines

        print("\n".join(run_lines(result, scenario, written, overrides)))
    if result.status != "ok":  # the message may quote the FMU's own log: escaped
        print(f"fmu-ctrl: {result.status}: {quote_text(result.message)}", file=sys.stderr)
    if failure is not None:
        print(f"fmu-ctrl: error: {quote_text(str(failure))}", file=sys.stderr)
        return EXIT_FAILED
    if result.status != "ok":
        where = f"results up to t = {result.end_time:g} s are in {quote_text(str(directory.given))}"
        print(f"fmu-ctrl: {where}", file=sys.stderr)
    elif not signals.interrupted:  # a run recorded as interrupted has no verdict line
        print_tracking_shortfall(result, scenario.output.tracking_tolerance)
    return RunStatus(result.status).exit_code


def print_tracking_shortfall(result: "SimulationResult", tolerance: float) -> None:
    """Say on stderr when a run that ended ok does not track (the exit status stays 0).

    Ending ok means only that nothing failed or diverged; whether the arm follows
    the reference is the tracking verdict of summary.json (docs/scenario-format.md).
    """
    from fmu_ctrl.outputs.metrics import tracking_verdict, worst_joint_last_quarter

    if tracking_verdict(result.data, result.status, tolerance)["tracks"]:
        return
    joint, value = worst_joint_last_quarter(result.data)
    print(f"fmu-ctrl: run ended ok but does not track: max |e[{joint}]| over the last quarter "
          f"{value:.3g} rad > {tolerance:g} rad", file=sys.stderr)  # fmt: skip


@contextmanager
def run_function(
    args: argparse.Namespace, scenario: "Scenario"
) -> Iterator["Callable[..., SimulationResult]"]:
    """Yield ``run(scenario, progress, on_row)``: in this process or in a watched child.

    An FMU file is foreign native code, so by default it runs isolated; the
    built-in plant is this project's own tested C and runs in-process (no
    start-up cost, and a debugger sees it).  The isolated child is started on
    entering and killed on leaving (:class:`fmu_ctrl.isolation.child.IsolatedChild`).
    """
    isolate = args.isolate
    if isolate is None:
        isolate = args.timeout is not None or scenario.plant.builtin_model is None
    if not isolate:
        if args.timeout is not None:
            raise InputError("--timeout needs the FMU in a child process: drop --no-isolate")
        from fmu_ctrl.isolation.heartbeat import heartbeat
        from fmu_ctrl.process.exit_guard import exit_guard
        from fmu_ctrl.sim.master import simulate

        def in_process(
            scenario: "Scenario", progress: "Callable", on_row: "Callable"
        ) -> "SimulationResult":
            # The wall-time limit holds inside every FMU loop (see fmu_ctrl.isolation.heartbeat).
            with heartbeat(scenario.simulation.limits.max_wall_time), exit_guard():
                return simulate(scenario, progress, on_row)

        yield in_process
        return
    from fmu_ctrl.isolation.child import DEFAULT_STALL_TIMEOUT, IsolatedChild

    timeout = args.timeout if args.timeout is not None else DEFAULT_STALL_TIMEOUT
    with IsolatedChild(scenario, timeout) as child:

        def isolated(
            _scenario: "Scenario", progress: "Callable", _on_row: "Callable"
        ) -> "SimulationResult":
            # The parent keeps every streamed row itself: nothing to collect here.
            return child.run(progress)

        yield isolated
