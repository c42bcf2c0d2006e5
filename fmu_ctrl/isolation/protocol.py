"""The isolation pipe's messages: data only, every kind, shape and type checked by the parent.

The child runs the FMU, code fmu-ctrl does not trust, so what arrives on the
pipe may have been written by it.  Nothing the parent reads is executed or
turned into objects by name (no pickle): a message is one byte naming its kind
and a body the parent checks before it keeps anything.

| kind | body |
|---|---|
| ``s`` started | empty |
| ``r`` row | the row's values, little-endian float64 |
| ``t`` time | one little-endian float64, finite |
| ``w`` warning | UTF-8 text |
| ``l`` log line | ``c`` (an FMI call) or ``d`` (an FMU message), then UTF-8 text |
| ``e`` error | JSON ``{"input": bool, "text": str}`` |
| ``x`` result | JSON: the result's fields but its rows, and its ``columns`` |

Anything else (another kind, a row of another width than the first, a result
whose fields do not have their types) is :class:`ProtocolError`; the parent
then ends the run as failed and keeps the rows it has.  The framing around a
message (a length header) is :mod:`multiprocessing.connection`'s, read by
:func:`fmu_ctrl.isolation.watchdog.read_available`.  A child whose pipe is gone (the FMU
closed its descriptor) cannot send anything: it ends with :data:`LOST_PIPE_STATUS`.
"""

import dataclasses
import json
import math
import re
import struct
from collections.abc import Callable
from typing import Any

from fmu_ctrl.fmu.identity import FmuIdentity
from fmu_ctrl.sim.recording import SimulationResult
from fmu_ctrl.sim.status import RunStatus

#: Most values a row may carry (a row of a 3-link arm with every column has about 70).
MAX_ROW_VALUES = 100_000

#: Longest text (a warning, an error) the parent keeps from the child [characters].
MAX_TEXT = 64 * 1024

#: A results column name: ``q[1]``, ``zeta``, ``u_cmd[2]``, or a recorded FMU variable's
#: name (``output.plant_variables``, FMI names such as ``der(q[1])``): printable, one line.
COLUMN_NAME = re.compile(r"\A[^\x00-\x1f\x7f]{1,256}\Z")

STARTED, ROW, TIME, WARNING, ERROR, RESULT = b"s", b"r", b"t", b"w", b"e", b"x"
LOG = b"l"
#: The kinds of log line (fmu_ctrl.fmu.fmi_logging's CALLS, DEBUG) by their byte.
LOG_KINDS = {b"c": "calls", b"d": "debug"}

#: Exit status of a child whose pipe to the parent is gone (the FMU closed or reused it).
LOST_PIPE_STATUS = 113


class ProtocolError(Exception):
    """A message the child's own sender cannot have written."""


# -- the child's side ---------------------------------------------------------------------


def encode_started() -> bytes:
    """Return the child's first message: it is alive, imports done."""
    return STARTED


def encode_row(row: list[float]) -> bytes:
    """Return a results row as a message."""
    return ROW + struct.pack(f"<{len(row)}d", *row)


def encode_time(t: float) -> bytes:
    """Return a report of the simulated time reached."""
    return TIME + struct.pack("<d", t)


def encode_warning(text: str) -> bytes:
    """Return one of fmu-ctrl's warnings as a message."""
    return WARNING + text.encode("utf-8", "backslashreplace")


def encode_log(kind: str, text: str) -> bytes:
    """Return one line of FMI logging (`kind`: ``"calls"`` or ``"debug"``) as a message."""
    return LOG + kind[:1].encode() + text.encode("utf-8", "backslashreplace")


def encode_error(is_input: bool, text: str) -> bytes:
    """Return a run's error (`is_input`: bad input rather than a failure) as a message."""
    return ERROR + json.dumps({"input": is_input, "text": text}).encode()


def encode_result(result: Any) -> bytes:
    """Return a :class:`fmu_ctrl.sim.recording.SimulationResult` without its rows as a message."""
    fields = {f.name: getattr(result, f.name) for f in dataclasses.fields(result)}
    fields["columns"] = list(fields.pop("data").dtype.names)
    fields["fmu"] = fields["fmu"].plain()
    fields["status"] = str(fields["status"].value)
    return RESULT + json.dumps(fields, default=_plain).encode()


def _plain(value: Any) -> Any:
    """Return numpy scalars and tuples the result may hold as JSON values."""
    if hasattr(value, "tolist"):
        return value.tolist()
    raise TypeError(f"{type(value).__name__} cannot cross the isolation pipe")


# -- the parent's side --------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class Message:
    """One checked message: its kind (``"started"``, ``"row"``...) and its value."""

    kind: str
    value: Any = None


def decode(payload: bytes, row_width: int | None) -> Message:
    """Return the message `payload` holds, checked.

    Parameters
    ----------
    payload : bytes
        One framed message's body.
    row_width : int or None
        The width of the rows received so far (None before the first): every row has it.

    Raises
    ------
    ProtocolError
        For anything but a well-formed message of a known kind.
    """
    kind, body = payload[:1], payload[1:]
    if kind == STARTED and not body:
        return Message("started")
    if kind == ROW:
        return Message("row", _row(body, row_width))
    if kind == TIME:
        if len(body) != 8 or not math.isfinite(t := struct.unpack("<d", body)[0]):
            raise ProtocolError("a time report that is not one finite number")
        return Message("time", t)
    if kind == WARNING:
        return Message("warning", _text(body.decode("utf-8", "backslashreplace"), "a warning"))
    if kind == LOG and body[:1] in LOG_KINDS:
        line = body[1:].decode("utf-8", "backslashreplace")
        return Message("log", (LOG_KINDS[body[:1]], _text(line, "a log line")))
    if kind == ERROR:
        data = _json(body, "an error")
        if not (isinstance(data, dict) and set(data) == {"input", "text"}):
            raise ProtocolError("an error report without exactly 'input' and 'text'")
        if not isinstance(data["input"], bool):
            raise ProtocolError("an error report whose 'input' is not true or false")
        return Message("error", (data["input"], _text(data["text"], "an error")))
    if kind == RESULT:
        return Message("result", _result_fields(_json(body, "a result"), row_width))
    raise ProtocolError(f"a message of unknown kind {kind!r}")


def _row(body: bytes, row_width: int | None) -> list[float]:
    count, rest = divmod(len(body), 8)
    if rest or not 0 < count <= MAX_ROW_VALUES:
        raise ProtocolError(f"a row of {len(body)} bytes, not 1 to {MAX_ROW_VALUES} float64 values")
    if row_width is not None and count != row_width:
        raise ProtocolError(f"a row of {count} values after rows of {row_width}")
    return list(struct.unpack(f"<{count}d", body))


def _text(value: Any, what: str) -> str:
    if not isinstance(value, str) or len(value) > MAX_TEXT:
        raise ProtocolError(f"{what} whose text is not a string of at most {MAX_TEXT} characters")
    return value


def _json(body: bytes, what: str) -> Any:
    try:
        return json.loads(body.decode("utf-8"))
    except (UnicodeDecodeError, ValueError, RecursionError):
        raise ProtocolError(f"{what} that is not JSON") from None


def _number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _status(value: Any) -> bool:
    return isinstance(value, str) and value in {status.value for status in RunStatus}


def _counts(value: Any) -> bool:
    return isinstance(value, dict) and all(
        isinstance(k, str) and isinstance(v, int) and not isinstance(v, bool)
        for k, v in value.items()
    )


def _identity(value: Any) -> bool:
    try:
        FmuIdentity.from_plain(value)
    except ValueError:
        return False
    return True


def _strings(value: Any) -> bool:
    return isinstance(value, list) and all(isinstance(v, str) for v in value)


#: What each field of a result must be; a field not named here (added later) stays plain JSON.
RESULT_FIELDS: dict[str, Callable[[Any], bool]] = {
    "status": _status,
    "message": lambda v: isinstance(v, str),
    "end_time": _number,
    "solver_stats": _counts,
    "wall_time": _number,
    "fmu": _identity,
    "bounds": lambda v: v is None or isinstance(v, dict),
    "warnings": _strings,
    "controller_implementation": lambda v: isinstance(v, str),
}


def _result_fields(data: Any, row_width: int | None) -> dict[str, Any]:
    """Return the result's fields as the parent rebuilds them (``columns`` among them)."""
    if not isinstance(data, dict):
        raise ProtocolError("a result that is not a JSON object")
    columns = data.get("columns")
    if not (_strings(columns) and all(map(COLUMN_NAME.match, columns))):
        raise ProtocolError("a result whose columns are not a list of column names")
    if len(set(columns)) != len(columns) or row_width not in (None, len(columns)):
        raise ProtocolError(f"a result of {len(columns)} columns for rows of {row_width} values")
    fields = {f.name: f for f in dataclasses.fields(SimulationResult) if f.name != "data"}
    unknown = sorted(set(data) - set(fields) - {"columns"})
    if unknown:
        raise ProtocolError(f"a result with the unknown field {unknown[0]!r}")
    missing = [name for name in RESULT_FIELDS if name in fields and name not in data]
    if missing:
        raise ProtocolError(f"a result without {missing[0]!r}")
    for name, check in RESULT_FIELDS.items():
        if name in data and not check(data[name]):
            raise ProtocolError(f"a result whose {name!r} has the wrong type")
    data["status"] = RunStatus(data["status"])
    data["fmu"] = FmuIdentity.from_plain(data["fmu"])
    data["warnings"] = tuple(data["warnings"])
    return data
