"""``--fmi-logging`` and ``--debug-logging`` of ``fmu-ctrl simulate``: where the lines go.

``--fmi-logging`` turns on fmpy's trace of every FMI call, ``--debug-logging``
the FMU's own messages (all categories): :mod:`fmu_ctrl.fmu.fmi_logging`.  Each
takes an optional FILE; without one (or with ``-``) the lines go to stderr as
they come.  A file is written once, when the run ends however it ends, through
the one safe writer (:func:`fmu_ctrl.files.replace_file`), with at most
:data:`MAX_FILE_LINES` lines (a last line says how many more there were); both
flags may name the same file.  An isolated run's child sends its lines to this
process, so they survive a crash of the FMU.
"""

import argparse
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from fmu_ctrl.files import refuse_unsafe_target, replace_file
from fmu_ctrl.fmu.fmi_logging import CALLS, DEBUG, FmiLogging, configure, fmi_settings

STDERR = "-"
#: Most lines kept for one log file (a long run traces millions of calls).
MAX_FILE_LINES = 1_000_000


def add_fmi_logging_flags(parser: argparse.ArgumentParser) -> None:
    """Add ``--fmi-logging [FILE]`` and ``--debug-logging [FILE]``."""
    parser.add_argument(
        "--fmi-logging", nargs="?", const=STDERR, metavar="FILE",
        help="trace every FMI call with fmpy's call logger, to stderr or FILE "
        "(runs the calls through fmpy's wrappers, not the raw fast path)",
    )  # fmt: skip
    parser.add_argument(
        "--debug-logging", nargs="?", const=STDERR, metavar="FILE",
        help="switch on the FMU's own debug logging, every category it declares "
        "(the built-in arms: logCalls), to stderr or FILE",
    )  # fmt: skip


class LogFile:
    """The lines bound for one file, kept until the run ends."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.lines: list[str] = []
        self.dropped = 0

    def add(self, line: str) -> None:
        """Keep `line`, or count it once the file holds MAX_FILE_LINES."""
        if len(self.lines) < MAX_FILE_LINES:
            self.lines.append(line)
        else:
            self.dropped += 1

    def text(self) -> str:
        """Return the file's content."""
        tail = [f"... {self.dropped} more lines not kept"] if self.dropped else []
        return "".join(f"{line}\n" for line in self.lines + tail)


def write_stderr(line: str) -> None:
    """Write one line to stderr now."""
    sys.stderr.write(f"{line}\n")


@contextmanager
def fmi_logging_to(args: argparse.Namespace) -> Iterator[None]:
    """Switch FMI logging on as the flags ask for the block; write the log files after it.

    Raises
    ------
    NotARegularFile
        A FILE that is a link, a directory or a device, before anything runs.
    """
    destinations = {CALLS: args.fmi_logging, DEBUG: args.debug_logging}
    if not any(destinations.values()):
        yield
        return
    files: dict[Path, LogFile] = {}
    writers = {}
    for kind, where in destinations.items():
        if where is None:
            continue
        if where == STDERR:
            writers[kind] = write_stderr
            continue
        path = Path(where)
        refuse_unsafe_target(path)
        writers[kind] = files.setdefault(path.resolve(), LogFile(path)).add
    before = fmi_settings()
    settings = FmiLogging(calls=args.fmi_logging is not None, debug=args.debug_logging is not None)
    configure(settings, lambda kind, line: writers[kind](line))
    try:
        yield
    finally:
        configure(before, lambda kind, line: None)
        for log in files.values():
            replace_file(log.path, log.text().encode("utf-8"))
