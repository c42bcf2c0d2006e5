"""What several sub-commands share: flags, number types, reading and checking a scenario.

The three ``export-*`` commands share their arguments and their run too
(:func:`add_export_arguments`, :func:`run_export`).
"""

import argparse
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeAlias

from fmu_ctrl.exceptions import InputError
from fmu_ctrl.files import refuse_unsafe_target
from fmu_ctrl.outputs.echo import quote_text
from fmu_ctrl.sim.status import EXIT_OK

if TYPE_CHECKING:
    from fmu_ctrl.scenario.scenario import Scenario


#: What ``add_subparsers`` returns: where each sub-command is added.
Commands: TypeAlias = "argparse._SubParsersAction[argparse.ArgumentParser]"

#: Command-line flags that raise a resource bound: flag -> (limits key, help).
LIMIT_FLAGS = {
    "--max-memory": ("max_memory_mib", "MiB a run may hold (output rows, solver matrices)"),
    "--max-fmu-steps": ("max_fmu_steps", "FMU steps a sampled run may take"),
    "--max-fmu-size": ("max_fmu_unpacked_mib", "MiB an FMU archive may unpack to"),
    "--max-fmu-entries": ("max_fmu_entries", "entries an FMU archive may hold"),
}


def add_set_flag(parser: argparse.ArgumentParser, where: str = "") -> None:
    """Add ``--set PATH=VALUE`` (repeatable): a scenario override applied before validation."""
    parser.add_argument(
        "--set", action="append", default=[], metavar="PATH=VALUE", dest="overrides",
        help=f"set a scenario path{where} before it is checked, e.g. controller.gamma=1.5 "
        "(the value as JSON, a bare word as a string; repeatable)",
    )  # fmt: skip


def add_verbose_flag(parser: "argparse._ActionsContainer", what: str) -> None:
    """Add ``-v/--verbose``: more lines on stdout, `what` they say."""
    parser.add_argument("-v", "--verbose", action="store_true", help=f"also print {what}")


def add_compile_sources_flag(parser: argparse.ArgumentParser) -> None:
    """Add ``--compile-sources``: a source-only FMU compiled into the user's cache."""
    parser.add_argument(
        "--compile-sources", action="store_true",
        help="compile an FMU that ships C sources but no binary for this platform "
        "(as plant.compile_sources: true; cached in $FMU_CTRL_CACHE_DIR or the user's cache)",
    )  # fmt: skip


def add_isolation_flags(parser: argparse.ArgumentParser) -> None:
    """Add ``--isolate/--no-isolate`` and ``--timeout``: each run's FMU in a watched child."""
    parser.add_argument(
        "--isolate", action=argparse.BooleanOptionalAction, default=None,
        help="each run's FMU in a child process (default: as simulate, on for FMU files)",
    )  # fmt: skip
    parser.add_argument("--timeout", type=positive_float, metavar="SECONDS",
                        help="watchdog of an isolated run (default 60)")  # fmt: skip


def add_limit_flags(parser: argparse.ArgumentParser) -> None:
    """Add the ``--max-*`` flags that override ``simulation.limits`` (sim/limits.py)."""
    for flag, (key, meaning) in LIMIT_FLAGS.items():
        parser.add_argument(flag, type=positive_float, dest=key, metavar="N",
                            help=f"{meaning} (simulation.limits.{key})")  # fmt: skip


def positive_float(text: str) -> float:
    """Parse a command-line number that must be finite and > 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not (value > 0 and value != float("inf")):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0: {text!r}")
    return value


def positive_int(text: str) -> int:
    """Parse a command-line count that must be a whole number >= 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a whole number: {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1: {text!r}")
    return value


def command_line_number(flag: str, text: str | None) -> float | None:
    """Parse an optional command-line number; a bad one is an InputError (exit status 2)."""
    if text is None:
        return None
    try:
        return float(text)
    except ValueError:
        raise InputError(f"{flag}: not a number: {text!r}") from None


def cli_overrides(args: argparse.Namespace) -> dict[str, Any]:
    """Return the ``--set`` assignments as an ordered path -> value dict (a later one wins)."""
    from fmu_ctrl.scenario.overrides import parse_assignment

    return dict(parse_assignment(text) for text in getattr(args, "overrides", []))


def read_cli_document(path: Path, args: argparse.Namespace) -> dict[str, Any]:
    """Read a scenario named on the command line (``-``: stdin), ``--set`` applied."""
    from fmu_ctrl.scenario.overrides import apply_overrides
    from fmu_ctrl.scenario.strict_json import read_scenario_document, read_stdin_document

    document = read_stdin_document() if is_stdin(path) else read_scenario_document(path)
    overrides = cli_overrides(args)
    if not overrides:
        return document
    return apply_overrides(document, overrides, source_name(path), "--set")


def is_stdin(path: Path | None) -> bool:
    """Whether a scenario argument is ``-``, standard input."""
    return path is not None and str(path) == "-"


def source_name(path: Path) -> str:
    """Return how messages name a scenario argument (``<stdin>`` for ``-``)."""
    from fmu_ctrl.scenario.strict_json import STDIN_SOURCE

    return STDIN_SOURCE if is_stdin(path) else str(path)


def load_checked_scenario(
    path: Path, args: argparse.Namespace, document: dict[str, Any] | None = None
) -> "Scenario":
    """Load a scenario with the command line's overrides and check what the run can afford.

    ``simulate`` and ``validate`` both come here, so they apply the same rules;
    `document` is the file already read (:func:`read_cli_document`, ``--set`` applied).
    A scenario on stdin (``-``) resolves its relative paths against the working
    directory and is named ``stdin`` unless it has a name.
    """
    from fmu_ctrl.scenario.scenario import checked_scenario
    from fmu_ctrl.sim.limits import ready_to_run

    if document is None:
        document = read_cli_document(path, args)
    where = Path.cwd() / "stdin.json" if is_stdin(path) else path
    scenario = checked_scenario(document, where, source_name(path))
    raised = {key: getattr(args, key, None) for key, _ in LIMIT_FLAGS.values()}
    compile_sources = getattr(args, "compile_sources", False)
    stop_time = getattr(args, "stop_time", None)
    # The library's one step after the overrides: simulate() takes it again on its own.
    return ready_to_run(scenario, stop_time=stop_time, compile_sources=compile_sources, **raised)


def add_export_arguments(parser: argparse.ArgumentParser, output_help: str) -> None:
    """Add an ``export-*`` command's scenario file and its ``-o/--output`` (`output_help`)."""
    parser.add_argument("scenario", type=Path, help="scenario JSON file")
    parser.add_argument("-o", "--output", type=Path, required=True, help=output_help)


def run_export(args: argparse.Namespace, export: "Callable[[Scenario, Path], Path]") -> int:
    """Run an ``export-*`` command: `export` the scenario to ``--output``, say what it wrote."""
    from fmu_ctrl.scenario.scenario import load_scenario

    refuse_unsafe_target(args.output)  # before the compiler runs
    path = export(load_scenario(args.scenario), args.output)
    print(f"wrote {quote_text(str(path))}")
    return EXIT_OK
