"""The ``fmu-ctrl`` command line: parse, call the library, print, set the exit status.

One module per sub-command (``fmu_ctrl/cli/<command>.py``, as MNE's
``commands/``), each with ``add_parser(commands)`` and ``run(args)``; this
module holds the parser, the dispatch and what every command shares on the way
out. Exit status: 0 success, 1 a run that failed or diverged (results up to
there are written), 2 bad input (one line on stderr, no traceback), 130
interrupted.
"""

import argparse
import difflib
import gc
import os
import sys
import warnings
from collections.abc import Iterator, Sequence
from contextlib import contextmanager

from fmu_ctrl import __version__
from fmu_ctrl.cli import (
    build_plant,
    check_gains,
    export_container,
    export_controller,
    export_ssp,
    identify,
    inspect,
    simulate,
    sweep,
    tune,
    validate,
)
from fmu_ctrl.exceptions import FmuCtrlError, FmuCtrlWarning, InputError
from fmu_ctrl.outputs.echo import quote_text
from fmu_ctrl.process.interrupts import hold_signals_while_leaving
from fmu_ctrl.sim.status import EXIT_FAILED, EXIT_INPUT, EXIT_INTERRUPTED

#: The sub-commands, in the order ``--help`` lists them: the one registry of commands.
COMMANDS = (simulate, inspect, check_gains, validate, sweep, build_plant, export_controller,
            export_ssp, export_container, tune, identify)  # fmt: skip


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser with every sub-command of :data:`COMMANDS`."""
    parser = argparse.ArgumentParser(
        prog="fmu-ctrl",
        description="Nussbaum-function PID control of manipulator plant FMUs.",
    )
    parser.add_argument("--version", action="version", version=f"fmu-ctrl {__version__}")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for command in COMMANDS:
        command.add_parser(commands)
    return parser


@contextmanager
def warnings_as_lines() -> Iterator[None]:
    """Print warnings as ``fmu-ctrl: warning: ...`` lines on stderr: fmu-ctrl's every time.

    A library's (numpy, scipy) is one such line too, never Python's format
    (:mod:`fmu_ctrl.process.library_warnings`).  "always": a warning of
    fmu-ctrl's repeated in a later run of the same process (tests, a
    notebook) is still shown.
    """
    from fmu_ctrl.process.library_warnings import library_warning_text

    with warnings.catch_warnings():
        warnings.simplefilter("always", FmuCtrlWarning)

        def show(message, category, filename, lineno, file=None, line=None) -> None:  # noqa: ANN001
            text = str(message)
            if not issubclass(category, FmuCtrlWarning):
                text = library_warning_text(message, category)
            print(f"fmu-ctrl: warning: {quote_text(text)}", file=sys.stderr)

        warnings.showwarning = show
        yield


def refuse_unknown_command(parser: argparse.ArgumentParser, arguments: list[str]) -> None:
    """Exit with status 2 and a did-you-mean when the first argument is no sub-command.

    argparse (before Python 3.14) only lists the choices; a close match saves a look.
    """
    if not arguments or arguments[0].startswith("-"):
        return
    choices = next(
        action.choices
        for action in parser._actions  # argparse exposes its sub-commands only here
        if isinstance(action, argparse._SubParsersAction)
    )
    command = arguments[0]
    if command in choices:
        return
    close = difflib.get_close_matches(command, list(choices), n=1, cutoff=0.6)
    hint = f"; did you mean {close[0]!r}?" if close else ""
    parser.error(f"unknown command {command!r}{hint} (choose from {', '.join(choices)})")


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``fmu-ctrl`` console script.

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments without the program name; ``sys.argv[1:]`` by default.

    Returns
    -------
    int
        Exit status.
    """
    parser = build_parser()
    arguments = list(sys.argv[1:] if argv is None else argv)
    refuse_unknown_command(parser, arguments)
    args = parser.parse_args(arguments)
    try:
        with warnings_as_lines():
            status = args.handler(args)
        sys.stdout.flush()  # here, not at exit: a closed pipe must be caught below
        if status == EXIT_INTERRUPTED:
            hold_signals_while_leaving()
        return status
    except BrokenPipeError:
        # The reader went away (``| head -1``): say so once; no flush error at exit.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        print("fmu-ctrl: error: output closed early (broken pipe)", file=sys.stderr)
        return EXIT_FAILED
    except InputError as exc:
        print(f"fmu-ctrl: error: {quote_text(str(exc))}", file=sys.stderr)
        return EXIT_INPUT
    except FmuCtrlError as exc:
        print(f"fmu-ctrl: error: {quote_text(str(exc))}", file=sys.stderr)
        return EXIT_FAILED
    except KeyboardInterrupt:
        print("fmu-ctrl: interrupted", file=sys.stderr)
        hold_signals_while_leaving()
        return EXIT_INTERRUPTED


def console_main() -> None:
    """Entry point of the ``fmu-ctrl`` console script and of ``python -m fmu_ctrl``.

    :func:`main`, then exit with its status.  When it returns every file is
    written and closed and every child reaped; what is left is the
    interpreter's teardown, which frees what the command imported (numpy,
    scipy, fmpy) collection by collection: a quarter of a second here.
    Frozen objects are left to the operating system; atexit handlers and
    buffered streams are still run and flushed as on any exit.
    """
    status = main()
    gc.freeze()
    sys.exit(status)


if __name__ == "__main__":
    console_main()
