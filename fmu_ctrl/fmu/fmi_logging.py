"""FMI logging: fmpy's trace of every FMI call and the FMU's own debug messages.

Two switches, as FMPy's command line has them (``fmu-ctrl simulate
--fmi-logging``, ``--debug-logging``):

- **calls**: fmpy's call logger (``fmiCallLogger``), one line per FMI call with
  its arguments and status, e.g. ``[FMI] fmi2DoStep(component=0x..., ...) -> OK``.
  fmpy logs only the calls made through its function wrappers, so with calls
  on the master takes the wrapped path everywhere (``raw_calls_apply`` says no
  to the raw calls of the compiled loops).
- **debug**: the FMU's own messages, every category it declares
  (``fmi2Instantiate`` with ``loggingOn`` and ``fmi2SetDebugLogging`` with no
  category named, which FMI defines as all of them; the built-in arms trace
  each call under ``logCalls``).  Each message is a line ``[category] text``.

The switches and the sink that takes the lines are per process
(:func:`configure`, set by the command line; an isolated run's child forwards
its lines to the parent through the pipe).  With both off nothing is changed
on any path.
"""

from collections.abc import Callable
from dataclasses import dataclass

CALLS, DEBUG = "calls", "debug"

#: Where a line goes: sink(kind, line), kind CALLS or DEBUG.
Sink = Callable[[str, str], None]


@dataclass(frozen=True)
class FmiLogging:
    """Which FMI logging is on.

    Attributes
    ----------
    calls : bool
        fmpy's trace of every FMI call.
    debug : bool
        The FMU's own debug messages, all categories.
    """

    calls: bool = False
    debug: bool = False


def _drop(kind: str, line: str) -> None:
    """Drop a line: the sink when nothing is configured."""


_state: list[tuple[FmiLogging, Sink]] = [(FmiLogging(), _drop)]


def configure(settings: FmiLogging, sink: Sink) -> None:
    """Switch FMI logging for the FMUs this process loads from now on, lines to `sink`."""
    _state[0] = (settings, sink)


def fmi_settings() -> FmiLogging:
    """Return the switches in force."""
    return _state[0][0]


def emit(kind: str, line: str) -> None:
    """Hand one line to the sink (`kind`: CALLS or DEBUG)."""
    _state[0][1](kind, line)


def call_logger() -> Callable[[str], None] | None:
    """Return the ``fmiCallLogger`` for fmpy's FMU classes, None with calls off."""
    if not fmi_settings().calls:
        return None
    return lambda message: emit(CALLS, f"[FMI] {message}")


def debug_line(line: str) -> None:
    """Pass an FMU's message on (already one line, ``[category] text``) when debug is on."""
    if fmi_settings().debug:
        emit(DEBUG, line)
