"""The parent's side of the isolation pipe: read what the child sends, watch it, end it.

The parent never blocks on the pipe: :func:`read_available` reads what is
there, without waiting, and refuses a message announced larger than
:data:`MAX_MESSAGE_BYTES` (an FMU writing into the pipe's descriptor).  What
it reads is data, never code: :mod:`fmu_ctrl.isolation.protocol` (no pickle)
checks each message's kind, shape and types, and anything else ends the run
as failed with the rows received before it.  :func:`watch` counts as
progress any message and any change of the child's count of FMU calls
(:mod:`fmu_ctrl.isolation.heartbeat`, in shared memory); the child's start-up
is counted against :data:`STARTUP_TIMEOUT`, not the stall timeout.
:func:`kill_group` ends the child and what the FMU started
(:mod:`fmu_ctrl.isolation.runner`).
"""

import multiprocessing.connection
import os
import select
import signal
import struct
import time
import warnings
from dataclasses import dataclass, field
from typing import Any

from fmu_ctrl.exceptions import FmuCtrlError, FmuCtrlWarning, FmuError, SimulationError
from fmu_ctrl.fmu.fmi_logging import emit
from fmu_ctrl.isolation import protocol
from fmu_ctrl.isolation.protocol import Message, ProtocolError
from fmu_ctrl.sim.recording import SimulationResult, rows_to_array
from fmu_ctrl.sim.status import Progress, RunStatus

#: How often the parent wakes up to check the child and the clocks [s].
POLL_INTERVAL = 0.1

#: Seconds a child may take from its start to its first sign of life (not counted as a stall).
STARTUP_TIMEOUT = 300.0

#: Largest message the parent accepts from the child (rows and the final result are far smaller).
MAX_MESSAGE_BYTES = 64 * 1024 * 1024

#: Seconds the child's keeper gets to end what the FMU started before its group is killed.
KEEPER_GRACE = 5.0


@dataclass
class _Stream:
    """What the parent has received from the child so far."""

    rows: list[list[float]] = field(default_factory=list)
    time: float = 0.0
    result: SimulationResult | None = None
    error: FmuCtrlError | None = None
    started: bool = False  # the child has shown a sign of life
    buffer: bytearray = field(default_factory=bytearray)
    row_width: int | None = None  # the values of each row (that of the first)


def watch(
    child: Any,
    receiver: multiprocessing.connection.Connection,
    stream: _Stream,
    progress: Progress | None,
    stall_timeout: float,
    hard_limit: float,
    calls: Any = None,
    startup_timeout: float = STARTUP_TIMEOUT,
) -> tuple[RunStatus, str]:
    """Collect the child's reports until it finishes, dies or the watchdog fires.

    Progress is any message from the child or a change of its FMU-call count
    `calls`; the stall clock starts at the child's first sign of life.

    Returns
    -------
    status : RunStatus
    message : str
        ``(RunStatus.OK, "")`` when the child delivered its result or error, else
        ``(RunStatus.FAILED, why)``.
    """
    started = last_progress = time.perf_counter()
    seen_calls = calls.value if calls is not None else 0
    fd = receiver.fileno()
    while True:
        try:
            messages, closed = read_available(fd, stream.buffer, POLL_INTERVAL, stream.row_width)
        except MalformedMessage as exc:
            kill_group(child)
            # What arrived whole before the garbage (in the same read) is the child's: keep it.
            for message in exc.messages:
                take(message, stream, progress)
            return RunStatus.FAILED, f"{exc}: killed the FMU process at t = {stream.time:.6g} s"
        now = time.perf_counter()
        for message in messages:
            stream.started = True
            last_progress = now
            if take(message, stream, progress):
                return RunStatus.OK, ""
        if calls is not None and calls.value != seen_calls:
            seen_calls, last_progress, stream.started = calls.value, now, True
        if closed or (not messages and not child.is_alive()):
            return RunStatus.FAILED, death_message(child, stream.time)
        # Checked on every pass: a child that never stops reporting must not starve it.
        if stream.started and now - last_progress > stall_timeout:
            kill_group(child)
            return RunStatus.FAILED, (
                f"no progress for {stall_timeout:g} s: watchdog killed the FMU process "
                f"at t = {stream.time:.6g} s"
            )
        if not stream.started and now - started > startup_timeout:
            kill_group(child)
            return RunStatus.FAILED, f"the FMU process did not start within {startup_timeout:g} s"
        if now - started > hard_limit:
            kill_group(child)
            return RunStatus.FAILED, (
                f"still running {hard_limit:g} s after the start: watchdog killed the FMU "
                f"process at t = {stream.time:.6g} s"
            )


class MalformedMessage(Exception):
    """The pipe carried something the child's sender cannot have written.

    Attributes
    ----------
    messages : list
        The whole messages read ahead of the malformed one: rows the child did
        send, which the run keeps.
    """

    def __init__(self, text: str, messages: list[Message]) -> None:
        super().__init__(text)
        self.messages = messages


def read_available(
    fd: int, buffer: bytearray, timeout: float, row_width: int | None = None
) -> tuple[list[Message], bool]:
    """Read what the pipe holds (waiting at most `timeout`); return whole messages and EOF.

    Parses the framing of :meth:`multiprocessing.connection.Connection.send_bytes`
    (a big-endian length, then the payload) without ever blocking on a
    partial message, so the watchdog keeps running whatever arrives, and
    checks each payload (:func:`fmu_ctrl.isolation.protocol.decode`: data
    only, nothing unpickled).  `row_width` is the width of the rows received
    before; every row must have the width of the first.

    Raises
    ------
    MalformedMessage
        For a length above :data:`MAX_MESSAGE_BYTES` or a payload that is no message.
    """
    closed = False
    ready, _, _ = select.select([fd], [], [], timeout)
    if ready:
        chunk = os.read(fd, 1 << 20)
        closed = not chunk
        buffer += chunk
    messages = []
    while len(buffer) >= 4:
        (size,) = struct.unpack("!i", buffer[:4])
        header = 4
        if size == -1 and len(buffer) >= 12:
            (size,) = struct.unpack("!Q", buffer[4:12])
            header = 12
        elif size == -1:
            break
        if size < 0 or size > MAX_MESSAGE_BYTES:
            raise MalformedMessage(
                f"malformed message on the pipe ({size} bytes announced, limit "
                f"{MAX_MESSAGE_BYTES >> 20} MiB)",
                messages,
            )
        if len(buffer) < header + size:
            break
        payload = bytes(buffer[header : header + size])
        del buffer[: header + size]
        try:
            message = protocol.decode(payload, row_width)
        except ProtocolError as exc:
            raise MalformedMessage(f"malformed message on the pipe ({exc})", messages) from None
        if message.kind == "row":
            row_width = len(message.value)
        messages.append(message)
    return messages, closed


def kill_group(child: Any) -> None:
    """End the child, what the FMU started (daemons in new sessions too) and the child's group.

    The child's keeper (Linux, :mod:`fmu_ctrl.isolation.runner`) ends the FMU's
    processes on SIGTERM, then itself; the group is killed after it, or after
    :data:`KEEPER_GRACE` seconds if the keeper does not end (where there is no
    keeper, SIGTERM ends the child).
    """
    pid = getattr(child, "pid", None)
    if not (isinstance(pid, int) and pid > 0):
        child.kill()
        return
    if child.exitcode is None:  # not reaped yet: the pid is still the child's
        try:
            os.kill(pid, signal.SIGTERM)
            os.killpg(pid, signal.SIGCONT)  # a stopped keeper must see it too
        except OSError:  # gone already, or the group was never made
            pass
        child.join(KEEPER_GRACE)
    try:
        os.killpg(pid, signal.SIGKILL)
    except OSError:  # gone already
        pass
    child.kill()


def take(message: Message, stream: _Stream, progress: Progress | None) -> bool:
    """Record one checked report from the child; return whether it was the last one."""
    kind = message.kind
    if kind == "row":
        stream.rows.append(message.value)
        stream.row_width = len(message.value)
        # Time reports may be sparse (every 256 control periods): a row is news too.
        stream.time = max(stream.time, message.value[0])
    elif kind == "time":
        stream.time = message.value
        if progress is not None:
            progress(stream.time)
    elif kind == "warning":
        warnings.warn(message.value, FmuCtrlWarning, stacklevel=2)
    elif kind == "log":
        emit(*message.value)
    elif kind == "result":
        fields = dict(message.value)
        names = fields.pop("columns")
        stream.result = SimulationResult(data=rows_to_array(stream.rows, names), **fields)
        return True
    elif kind == "error":
        is_input, text = message.value
        stream.error = FmuError(text) if is_input else SimulationError(text)
        return True
    return False


def death_message(child: Any, t: float) -> str:
    """Return how the child ended, e.g. ``FMU process killed by signal SIGSEGV at t = 1 s``."""
    child.join(5.0)
    code = child.exitcode
    if code is not None and code < 0:
        try:
            name = signal.Signals(-code).name
        except ValueError:
            name = f"signal {-code}"
        return f"FMU process killed by signal {name} at t = {t:.6g} s"
    if code == protocol.LOST_PIPE_STATUS:
        return f"the FMU closed its pipe to fmu-ctrl at t = {t:.6g} s"
    return f"FMU process exited with status {code} before reporting a result at t = {t:.6g} s"
