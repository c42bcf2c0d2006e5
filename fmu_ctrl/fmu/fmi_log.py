"""An FMU's log messages and failing FMI calls, as one-line errors.

fmpy's variadic-formatting proxy holds one logger for the whole process:
:data:`SHARED_LOGGER` routes each message to the log of the plant whose
component environment (a key) it carries (:data:`LOG_SINKS`), keeping its last
:data:`LOG_LINES_KEPT` lines, escaped, on one line each.  :class:`FmiFailure`
turns a failing FMI call into one :class:`~fmu_ctrl.exceptions.SimulationError`
that quotes the FMU's last message; :func:`loader_reason` words a library that
does not load.
"""

import itertools
from ctypes import c_size_t
from typing import TYPE_CHECKING, Any

from fmpy.fmi1 import FMICallException, printLogMessage
from fmpy.fmi2 import fmi2CallbackLoggerTYPE, fmi2Fatal

from fmu_ctrl.fmu.fmi_logging import debug_line, fmi_settings
from fmu_ctrl.outputs.echo import quote_text

if TYPE_CHECKING:
    from fmu_ctrl.fmu.plant_base import PlantFMU

#: Lines of an FMU's log kept for its error messages.
LOG_LINES_KEPT = 20
LOG_SINKS: dict[int, list[str]] = {}
_LOG_KEYS = itertools.count(1)


def route_log_message(
    environment: int | None, name: bytes, status: int, category: bytes, message: bytes
) -> None:
    """Append an FMU's log message to its plant's log; others go to fmpy's printer.

    fmpy's variadic-formatting proxy holds one logger for the whole process, so
    every instance's messages arrive here and the component environment (a key
    set per plant) says whose they are.
    """
    sink = LOG_SINKS.get(environment or 0)
    if sink is None:
        printLogMessage(environment, name, status, category, message)
        return
    keep_log_message(sink, category, message)


def keep_log_message(sink: list[str], category: bytes | None, message: bytes | None) -> None:
    """Append an FMU's log message to `sink` on one line, keeping the last LOG_LINES_KEPT."""
    text = message.decode("utf-8", "replace") if message else ""
    # An FMU's message may carry newlines or terminal escapes: kept escaped, on one line.
    sink.append(quote_text(f"[{category.decode('utf-8', 'replace') if category else ''}] {text}"))
    debug_line(sink[-1])  # --debug-logging: the line goes out as it is kept
    del sink[:-LOG_LINES_KEPT]


SHARED_LOGGER = fmi2CallbackLoggerTYPE(route_log_message)


def value_count(n: int) -> Any:
    """Return a hot-path value count: a c_size_t, made once; an int when fmpy traces the calls.

    fmpy's call logger slices the buffers by the count, which must then be an int.
    """
    return n if fmi_settings().calls else c_size_t(n)


class FmiFailure:
    """Turns a failing FMI call in its ``with`` block into a SimulationError naming `what`.

    A class rather than ``contextlib.contextmanager``: it wraps the hot-path calls.
    """

    __slots__ = ("plant", "what")

    def __init__(self, plant: "PlantFMU", what: str) -> None:
        self.plant = plant
        self.what = what

    def __enter__(self) -> None:
        return None

    def __exit__(self, kind: type[BaseException] | None, exc: BaseException | None, _: Any) -> None:
        if kind is not None and issubclass(kind, FMICallException):
            if getattr(exc, "status", None) == fmi2Fatal:
                self.plant._fatal = True  # FMI 2.0: nothing may be called after fmi2Fatal
            raise self.plant._failure(self.what, str(exc)) from None


def loader_reason(exc: BaseException, library: str) -> str:
    """Return the loader's reason on one line, without the temporary path it names."""
    text = str(exc).strip() or type(exc).__name__
    if library:  # fmpy: "Failed to load shared library <lib>. <lib>: <loader's reason>"
        text = text.replace(f"Failed to load shared library {library}. ", "")
        text = text.replace(f"{library}: ", "").replace(library, "the library")
    return quote_text(text)
