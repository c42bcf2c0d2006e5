"""Run a simulation in a child process, so a crash or a hang in FMU code loses nothing.

An FMU is native code.  A segfault in it kills the process that loaded it, and
an endless loop in it never returns to the master's wall-time check.  With
:func:`simulate_isolated` the FMU is loaded only in a child process; the child
streams every results row and its simulated time to the parent through a pipe
as it goes.  The parent never loads the FMU.  When the child dies by a signal,
exits early, or stops reporting for ``stall_timeout`` seconds (a watchdog then
kills it), the parent still holds every row sampled so far and returns them as
a ``failed`` result naming the signal or the watchdog and the last simulated
time.

How the child is started (:func:`start_method`): on Linux, from a process with
no thread but the main one and no FMU binary mapped, it is **forked**: it
shares the parent's imported numpy, scipy and fmpy (and the master, imported
just before), so isolation costs a fork instead of a fresh interpreter's
imports (seconds on a loaded machine).  Such a parent has nothing a fork could
break: no other thread can hold a lock the child would inherit locked, and no
FMU code has run in it (every FMU binary sits under ``binaries/<platform>/``
in its extraction folder; ``/proc/self/maps`` shows none).  numpy's and scipy's
OpenBLAS thread pools stop themselves across a fork (``pthread_atfork``).
Anywhere else (a Dask worker's threads, a process that ran an FMU in-process
before, macOS, Windows) it is **spawned**: a fresh interpreter that inherits no
threads and no loaded libraries.  Either way the child ignores SIGINT, so a
Ctrl-C in the terminal, which reaches the whole process group, is handled by
the parent alone: the parent kills the child and returns the rows as
``interrupted``.

:class:`IsolatedChild` starts the child before the run and lets it wait for a
go on a second pipe, so ``fmu-ctrl simulate`` can start it before the output
directory is checked without the FMU being touched before that check.

What the watchdog counts as progress is the child's count of FMU calls
(:mod:`fmu_ctrl.isolation.heartbeat`, in shared memory), besides its messages; the
child's start-up (a spawned interpreter importing numpy and scipy, slow on a
loaded machine) is not counted against ``stall_timeout`` but against
:data:`STARTUP_TIMEOUT`.  The parent never blocks on the pipe: it reads what
is there, without waiting, and refuses a message announced larger than
:data:`MAX_MESSAGE_BYTES` (an FMU writing into the pipe's descriptor).  What
it reads is data, never code: :mod:`fmu_ctrl.isolation.protocol` (no pickle)
checks each message's kind, shape and types, and anything else ends the run
as failed with the rows received before it.  The
child runs in a process group of its own, killed as a whole at the end (so a
daemon the FMU forked goes too), and dies with the parent (Linux
``PR_SET_PDEATHSIG``; elsewhere a thread that watches the parent's pid).
"""

import copyreg
import ctypes
import math
import multiprocessing
import multiprocessing.connection
import os
import re
import select
import shutil
import signal
import struct
import sys
import tempfile
import threading
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

from fmu_ctrl.exceptions import FmuCtrlError, FmuCtrlWarning, FmuError, InputError, SimulationError
from fmu_ctrl.fmu.fmi_logging import FmiLogging, configure, emit, fmi_settings
from fmu_ctrl.fmu.preflight import ResolvedFmu, resolve_fmu
from fmu_ctrl.isolation import protocol
from fmu_ctrl.isolation.protocol import Message, ProtocolError
from fmu_ctrl.process.interrupts import (
    forget_process_group,
    forget_temp_dir,
    masked,
    register_process_group,
    register_temp_dir,
)
from fmu_ctrl.process.parent_death import die_with_parent
from fmu_ctrl.scenario.scenario import Scenario
from fmu_ctrl.sim.recording import ColumnLayout, SimulationResult, extra_columns, rows_to_array
from fmu_ctrl.sim.status import INTERRUPTED_MESSAGE, Progress, RunStatus

#: Default seconds without any report from the child before the watchdog kills it.
DEFAULT_STALL_TIMEOUT = 60.0

#: How often the parent wakes up to check the child and the clocks [s].
POLL_INTERVAL = 0.1

#: Seconds a child may take from its start to its first sign of life (not counted as a stall).
STARTUP_TIMEOUT = 300.0

#: Largest message the parent accepts from the child (rows and the final result are far smaller).
MAX_MESSAGE_BYTES = 64 * 1024 * 1024


def read_only_mapping(items: dict[str, Any]) -> MappingProxyType:
    """Rebuild a read-only mapping on the other side of the pipe."""
    return MappingProxyType(items)


# Scenario holds read-only mappings (MappingProxyType), which pickle cannot
# handle (the type is not importable by name): send them as plain dicts.
copyreg.pickle(MappingProxyType, lambda proxy: (read_only_mapping, (dict(proxy),)))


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


def simulate_isolated(
    scenario: Scenario,
    progress: Progress | None = None,
    stall_timeout: float = DEFAULT_STALL_TIMEOUT,
) -> SimulationResult:
    """Run :func:`fmu_ctrl.sim.master.simulate` in a child process under a watchdog.

    Parameters
    ----------
    scenario : Scenario
    progress : callable, optional
        Called in the parent with the child's simulated time.
    stall_timeout : float
        Seconds without any report from the child (progress or a row) after
        which it is killed.  Independently, a child still running
        ``stall_timeout`` seconds past ``limits.max_wall_time`` is killed too
        (the master stops itself at that limit, so this only catches a child
        that does not).

    Returns
    -------
    SimulationResult
        The child's own result, or one built from the streamed rows when the
        child died, was killed or was interrupted.

    Raises
    ------
    FmuError
        For an unusable FMU (checked here before the child starts, or reported by it).
    SimulationError
        For any other error the child reported before it started running.
    """
    with IsolatedChild(scenario, stall_timeout) as child:
        return child.run(progress)


#: Where an FMU binary lives once extracted (the FMI 2.0 archive layout: binaries/<platform>/).
FMU_BINARY = re.compile(r"/binaries/[^/\s]+/[^/\s]+\.(so|dylib|dll)\b")


def start_method() -> str:
    """Return ``"fork"`` where forking this process for the FMU child is safe, else ``"spawn"``.

    Safe means: Linux (macOS system libraries are not fork-safe), no Python
    thread but the main one (a thread could hold a lock the child would
    inherit locked), and no FMU binary mapped into this process (its code,
    threads or state must never reach the child: the FMU runs only there).
    """
    if not sys.platform.startswith("linux") or threading.active_count() != 1:
        return "spawn"
    try:
        with open("/proc/self/maps", encoding="utf-8", errors="replace") as maps:
            mapped = maps.read()
    except OSError:  # no procfs: cannot tell, so do not fork
        return "spawn"
    return "spawn" if FMU_BINARY.search(mapped) else "fork"


class IsolatedChild:
    """A child process that runs one scenario under the watchdog, started ahead of the run.

    Used as a context manager: entering starts the child (forked or spawned,
    :func:`start_method`), which loads nothing and waits; :meth:`run` gives it
    the go and watches it; leaving kills and reaps it (also when :meth:`run`
    was never called, e.g. an unusable output directory: then no FMU code ran).

    Parameters
    ----------
    scenario : Scenario
    stall_timeout : float
        As for :func:`simulate_isolated`.
    method : {"fork", "spawn"}, optional
        How to start the child; :func:`start_method` by default.

    Raises
    ------
    FmuError
        For an unusable FMU, checked here before anything is started.
    """

    def __init__(
        self,
        scenario: Scenario,
        stall_timeout: float = DEFAULT_STALL_TIMEOUT,
        method: str | None = None,
    ) -> None:
        self.scenario = scenario
        self.stall_timeout = stall_timeout
        # Fail fast, exit status 2, before starting anything; the child gets the FMU as resolved.
        self.fmu = resolve_fmu(scenario.plant)
        self.method = method or start_method()
        self.child: Any = None
        self.stream = _Stream()

    def __enter__(self) -> "IsolatedChild":
        if self.method == "fork":
            # Imported once, here, so the forked child finds them loaded (its start-up is a fork).
            import fmu_ctrl.isolation.heartbeat  # noqa: F401
            import fmu_ctrl.sim.master  # noqa: F401
        context = multiprocessing.get_context(self.method)
        self.receiver, sender = context.Pipe(duplex=False)
        go, self.go = context.Pipe(duplex=False)
        self.workdir = tempfile.mkdtemp(prefix="fmu-ctrl-isolated-")
        self.calls = context.RawValue("Q", 0)  # FMU calls made by the child: the progress
        self.child = context.Process(
            target=child_main,
            args=(
                self.scenario,
                self.fmu,
                sender,
                go,
                self.workdir,
                self.calls,
                os.getpid(),
                fmi_settings(),
            ),  # fmt: skip
            name="fmu-ctrl-fmu",
            daemon=True,
        )
        register_temp_dir(self.workdir)
        try:
            self.child.start()
            register_process_group(self.child.pid)  # a third Ctrl-C kills it too
        except BaseException:
            self.close()
            raise
        finally:
            sender.close()  # the child holds the only writing end: EOF when it dies
            go.close()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def run(self, progress: Progress | None = None) -> SimulationResult:
        """Let the child run the scenario; return its result or the rows it streamed.

        Parameters
        ----------
        progress : callable, optional
            Called with the child's simulated time.

        Returns
        -------
        SimulationResult
        """
        stream, started = self.stream, time.perf_counter()
        try:
            try:
                self.go.send("go")  # a few bytes into an empty pipe: never blocks
            except OSError:  # the child is gone already: watch() says how
                pass
            hard_limit = self.scenario.simulation.limits.max_wall_time + self.stall_timeout
            status, message = watch(
                self.child, self.receiver, stream, progress, self.stall_timeout, hard_limit,
                calls=self.calls,
            )  # fmt: skip
        except KeyboardInterrupt:
            status, message = RunStatus.INTERRUPTED, INTERRUPTED_MESSAGE
        finally:
            # A child that delivered its result is exiting by itself: give it a moment.
            self.close(grace=2.0 if stream.result or stream.error else 0.0)
        if stream.result is not None and status == RunStatus.OK:
            return stream.result
        if stream.error is not None and status == RunStatus.OK:
            raise stream.error
        if status == RunStatus.INTERRUPTED:
            message = f"{message} (stopped at t = {stream.time:.6g} s)"
        wall = time.perf_counter() - started
        return result_from_rows(self.scenario, stream.rows, status, message, wall, self.fmu)

    def close(self, grace: float = 0.0) -> None:
        """Kill and reap the child, remove its folder (once; later calls do nothing)."""
        if self.child is None:
            return
        child, self.child = self.child, None
        with masked():  # a further signal must not stop the clean-up half-way
            stop_child(child, grace)
            self.receiver.close()
            self.go.close()
            # A killed child cannot remove its extracted FMU: its temp folder is this one.
            shutil.rmtree(self.workdir, ignore_errors=True)
            forget_temp_dir(self.workdir)


def child_main(
    scenario: Scenario,
    fmu: ResolvedFmu,
    sender: multiprocessing.connection.Connection,
    go: multiprocessing.connection.Connection,
    workdir: str,
    calls: Any,
    parent: int,
    logging: FmiLogging | None = None,
) -> None:
    """Body of the child process: wait for the go, simulate, stream rows and time to the parent.

    Parameters
    ----------
    scenario : Scenario
    fmu : ResolvedFmu
        The plant FMU as the parent resolved it.
    sender : Connection
        Writing end of the pipe to the parent.
    go : Connection
        Reading end of the parent's go; end of file (the parent gave up) runs nothing.
    workdir : str
        Folder for the child's temporary files (the parent removes it).
    calls : multiprocessing RawValue
        Shared counter of FMU calls (the watchdog's progress).
    parent : int
        Pid of the parent, to die with it.
    logging : FmiLogging, optional
        The parent's FMI logging: its lines are sent to the parent, which writes them.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # interrupts are the parent's to handle
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # a forked child inherits the parent's handler
    os.setpgid(0, 0)  # a group of its own: killed as a whole, daemons an FMU forks included
    die_with_parent(parent)
    fresh_fault_handler()
    tempfile.tempdir = workdir
    from fmu_ctrl.isolation.heartbeat import heartbeat
    from fmu_ctrl.sim.master import simulate

    # Only now does the stall clock start: imports are start-up, FMU calls are progress.
    sender.send_bytes(protocol.encode_started())
    try:
        go.recv()
    except EOFError:  # the parent gave up before the run (e.g. an unusable output folder)
        return
    go.close()

    report_time = time_reporter(sender)
    forward_reports(sender, logging)
    try:
        with heartbeat(scenario.simulation.limits.max_wall_time, calls):
            result = simulate(
                scenario,
                report_time,
                on_row=lambda row: sender.send_bytes(protocol.encode_row(row)),
                fmu=fmu,
            )
    except Exception as exc:  # noqa: BLE001 - fmu-ctrl's errors, bugs, loader failures alike
        sender.send_bytes(protocol.encode_error(*error_message(exc)))
    else:
        # The parent holds every row already: the result travels without them.
        sender.send_bytes(protocol.encode_result(result))
    sender.close()
    flush_c_streams()


def error_message(exc: Exception) -> tuple[bool, str]:
    """Return what the ``error`` message of a failed run says: whether it is bad input, one line."""
    if isinstance(exc, FmuCtrlError):
        return (isinstance(exc, InputError), str(exc))
    # A bug or a loader failure: one line, not a traceback.
    return (False, escaped_line(f"{type(exc).__name__}: {exc}"))


def time_reporter(sender: multiprocessing.connection.Connection) -> Callable[[float], None]:
    """Return the run's time callback: it sends each new time to the parent, a repeat not."""
    last = [-math.inf]

    def report_time(t: float) -> None:
        if t != last[0]:
            last[0] = t
            sender.send_bytes(protocol.encode_time(t))

    return report_time


def forward_warnings(sender: multiprocessing.connection.Connection) -> None:
    """Send fmu-ctrl's warnings to the parent from now on; others go to the handler in place."""
    # fmu-ctrl's warnings (a suspicious mapping at the start) are the parent's to print.
    warnings.simplefilter("always", FmuCtrlWarning)
    default = warnings.showwarning

    def forward(message: Warning | str, category: type[Warning], *rest: Any) -> None:
        if issubclass(category, FmuCtrlWarning):
            sender.send_bytes(protocol.encode_warning(str(message)))
        else:
            default(message, category, *rest)

    warnings.showwarning = forward


def forward_reports(
    sender: multiprocessing.connection.Connection, logging: FmiLogging | None
) -> None:
    """Send fmu-ctrl's warnings and the FMI logging's lines to the parent from now on.

    The lines travel as messages, in order with the rows, so the parent has
    every line up to a crash of the FMU.
    """
    forward_warnings(sender)
    if logging is not None:
        configure(logging, lambda kind, line: sender.send_bytes(protocol.encode_log(kind, line)))


def fresh_fault_handler() -> None:
    """Leave the fault handler as a fresh interpreter would have it (a fork inherits it).

    A fatal signal in the FMU is reported by the parent on one line; Python's
    dump of the child's threads appears only where the user asked for it
    (``PYTHONFAULTHANDLER``, ``-X faulthandler``), as with a spawned child.
    """
    import faulthandler

    if not (os.environ.get("PYTHONFAULTHANDLER") or "faulthandler" in sys._xoptions):
        faulthandler.disable()


def flush_c_streams() -> None:
    """Flush the C library's stdio buffers (what an FMU printed): a forked child ends in _exit."""
    sys.stdout.flush()
    sys.stderr.flush()
    try:
        ctypes.CDLL(None).fflush(None)
    except (OSError, AttributeError):  # no such symbol here (Windows): spawned children exit
        pass


def escaped_line(text: str) -> str:
    """Return `text` on one line (newlines and other control characters escaped)."""
    from fmu_ctrl.outputs.echo import quote_text

    return quote_text(text)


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
    """Kill the child and every process in its group (daemons an FMU forked)."""
    pid = getattr(child, "pid", None)
    if isinstance(pid, int) and pid > 0:
        try:
            os.killpg(pid, signal.SIGKILL)
        except OSError:  # already gone, or the group was never made
            pass
    child.kill()


def take(message: Message, stream: _Stream, progress: Progress | None) -> bool:
    """Record one checked report from the child; return whether it was the last one."""
    kind = message.kind
    if kind == "row":
        stream.rows.append(message.value)
        stream.row_width = len(message.value)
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
    return f"FMU process exited with status {code} before reporting a result at t = {t:.6g} s"


def stop_child(child: Any, grace: float) -> None:
    """Kill the child's process group once the child ends (or after `grace` s), and reap it."""
    if child.pid is None:  # never started
        return
    child.join(grace)
    # The whole group, also when the child ended by itself: an FMU's daemon must not outlive us.
    kill_group(child)
    child.join(5.0)
    forget_process_group(child.pid)


def result_from_rows(
    scenario: Scenario,
    rows: list[list[float]],
    status: RunStatus,
    message: str,
    wall: float,
    fmu: ResolvedFmu | None = None,
) -> SimulationResult:
    """Return a result made of the rows recorded before a run ended abnormally.

    Parameters
    ----------
    scenario : Scenario
    rows : list of list of float
        Results rows in the order of :class:`fmu_ctrl.sim.recording.ColumnLayout`.
    status : RunStatus
    message : str
        How the run ended.
    wall : float
        Seconds the run took.
    fmu : ResolvedFmu, optional
        The plant FMU; resolved again when not given.

    Returns
    -------
    SimulationResult
    """
    fmu = fmu if fmu is not None else resolve_fmu(scenario.plant)
    extra = extra_columns(scenario)
    names = ColumnLayout(scenario.joints, bool(scenario.plant.torques), extra).names
    if rows and len(rows[0]) != len(names):  # torques mapped but not recorded, or back
        names = ColumnLayout(scenario.joints, not scenario.plant.torques, extra).names
    return SimulationResult(
        data=rows_to_array(rows, names),
        status=status,
        message=message,
        end_time=rows[-1][0] if rows else 0.0,
        solver_stats={},
        wall_time=wall,
        fmu=fmu.identity,
    )
