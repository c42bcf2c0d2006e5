"""The isolation child's side: a keeper process that contains the FMU, and the run inside it.

On Linux the child started by :class:`fmu_ctrl.isolation.child.IsolatedChild`
is a **keeper**: it loads no FMU.  It makes itself the subreaper of its
descendants (:mod:`fmu_ctrl.process.containment`) and forks the **runner**,
which closes the descriptors it inherited and does not need (a forked child
holds all of fmu-ctrl's: the figure worker's stdin, a sweep's sockets), then
loads the FMU and runs the scenario.  Whatever the FMU starts, a daemon in a
session of its own included, is then a descendant of the keeper, or is
re-parented to it when its own parent ends.  When the runner ends the keeper
kills and reaps all of them, and leaves as the runner did (its exit status,
or the signal that killed it, is the keeper's).  When fmu-ctrl's watchdog or
clean-up asks it to end (SIGTERM), or fmu-ctrl dies, ``kill -9`` included
(``PR_SET_PDEATHSIG`` delivers SIGTERM), the keeper does the same at once.

Elsewhere (no prctl, no /proc) the child runs the scenario itself, as one
process in a process group of its own.
"""

import math
import multiprocessing.connection
import os
import resource
import signal
import sys
import tempfile
import warnings
from collections.abc import Callable
from functools import partial
from typing import Any, NoReturn

from fmu_ctrl.exceptions import FmuCtrlError, FmuCtrlWarning, InputError
from fmu_ctrl.fmu.fmi_logging import FmiLogging, configure
from fmu_ctrl.fmu.preflight import ResolvedFmu
from fmu_ctrl.isolation import protocol
from fmu_ctrl.process import containment
from fmu_ctrl.process.c_stdio import flush_c_streams
from fmu_ctrl.process.library_warnings import library_warning_text
from fmu_ctrl.process.parent_death import die_with_parent
from fmu_ctrl.scenario.scenario import Scenario


def child_main(
    scenario: Scenario | None,
    fmu: ResolvedFmu,
    sender: multiprocessing.connection.Connection,
    go: multiprocessing.connection.Connection,
    workdir: str,
    calls: Any,
    parent: int,
    forked: bool = False,
    logging: FmiLogging | None = None,
) -> None:
    """Body of the child process: contain the FMU's run (Linux) or run it here.

    Parameters
    ----------
    scenario : Scenario or None
        The run; None: a kept child, which runs each scenario the parent sends
        on `go` (:func:`serve_scenarios`).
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
    forked : bool
        Whether this process was forked from the parent (it then holds the
        parent's descriptors; a spawned one holds only those it was given).
    logging : FmiLogging, optional
        The parent's FMI logging: its lines are sent to the parent, which writes them.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # interrupts are the parent's to handle
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # a forked child inherits the parent's handler
    os.setpgid(0, 0)  # a group of its own: killed as a whole
    fresh_fault_handler()
    tempfile.tempdir = workdir
    run = partial(run_scenario, scenario, fmu, sender, go, calls, logging)
    if scenario is None:  # a kept child
        one_run = partial(simulate_and_report, fmu=fmu, sender=sender, calls=calls)
        run = partial(serve_scenarios, sender, go, logging, one_run)
    if not containment.available():
        die_with_parent(parent)
        status = run()
        flush_c_streams()
        sys.exit(status)
    keep(run, parent, (sender, go), forked)


def keep(
    run: Callable[[], int], parent: int, pipes: tuple[Any, ...], forked: bool = False
) -> NoReturn:
    """Fork a runner for `run` and contain it and all it starts; end as the runner ended.

    Parameters
    ----------
    run : callable
        The run; returns the runner's exit status.
    parent : int
        Pid of fmu-ctrl: its death ends everything here.
    pipes : tuple of Connection
        The runner's pipes, closed here once it has them (its end of file is the parent's sign).
    forked : bool
        Whether this process was forked from fmu-ctrl: the runner then closes
        every descriptor but its pipes and standard streams.  The keeper keeps
        its own (it loads no FMU and ends with the run), among them the one
        multiprocessing watches to tell the keeper's end.
    """
    keeper = os.getpid()
    signal.signal(signal.SIGTERM, end_everything)  # before the fork: no moment without it
    die_with_parent(parent, signal.SIGTERM)
    containment.become_subreaper()
    runner = os.fork()
    if runner == 0:
        status = 1
        try:
            signal.signal(signal.SIGTERM, signal.SIG_DFL)
            die_with_parent(keeper)
            if forked:
                containment.close_inherited_descriptors({pipe.fileno() for pipe in pipes})
            status = run()
        finally:
            flush_c_streams()
            os._exit(status)
    for pipe in pipes:
        pipe.close()
    _, status = os.waitpid(runner, 0)  # a SIGTERM meanwhile runs end_everything
    end_as(status)


def end_everything(signum: int, _frame: object) -> NoReturn:
    """SIGTERM handler of the keeper: kill the runner and all it started, then leave."""
    containment.end_descendants()
    os._exit(128 + signum)


def end_as(status: int) -> NoReturn:
    """Kill what the runner left behind, then end as it ended (`status` from ``waitpid``)."""
    containment.end_descendants()
    if os.WIFSIGNALED(status):
        signum = os.WTERMSIG(status)
        import faulthandler

        faulthandler.disable()  # the runner's fault is reported, not the keeper's stack
        resource.setrlimit(resource.RLIMIT_CORE, (0, 0))  # a core dump, if any, is the runner's
        try:
            signal.signal(signum, signal.SIG_DFL)
        except (OSError, ValueError):  # SIGKILL and SIGSTOP keep their action anyway
            pass
        os.kill(os.getpid(), signum)
        os._exit(128 + signum)  # a signal whose default is to be ignored
    os._exit(os.waitstatus_to_exitcode(status))


def run_scenario(
    scenario: Scenario,
    fmu: ResolvedFmu,
    sender: multiprocessing.connection.Connection,
    go: multiprocessing.connection.Connection,
    calls: Any,
    logging: FmiLogging | None = None,
) -> int:
    """Wait for the go, simulate, stream rows and time to the parent; return the exit status.

    An FMU that closes (or reuses) the pipe's descriptor leaves the run
    without a way to report: it ends with the exit status
    :data:`~fmu_ctrl.isolation.protocol.LOST_PIPE_STATUS`, which the parent
    names, instead of a traceback.
    """
    from fmu_ctrl.sim.loops import import_loop_modules

    import_loop_modules(scenario.simulation.mode)
    try:
        # Only now does the stall clock start: imports are start-up, FMU calls are progress.
        sender.send_bytes(protocol.encode_started())
        try:
            go.recv()
        except EOFError:  # the parent gave up before the run (e.g. an unusable output folder)
            return 0
        go.close()
        forward_reports(sender, logging)
        simulate_and_report(scenario, fmu, sender, calls)
        sender.close()
    except OSError:  # the pipe is gone: nothing more can reach the parent
        return protocol.LOST_PIPE_STATUS
    return 0


def serve_scenarios(
    sender: multiprocessing.connection.Connection,
    go: multiprocessing.connection.Connection,
    logging: FmiLogging | None,
    one_run: Callable[[Scenario], None],
) -> int:
    """Run each scenario the parent sends on `go` until its end of file; return the exit status.

    The body of a kept child (:class:`fmu_ctrl.isolation.kept.KeptChild`): the
    FMU's instance is kept between runs and reset, as a sweep worker keeps one
    in its own process (:mod:`fmu_ctrl.fmu.warm`).  The scenarios arrive
    pickled: the parent is fmu-ctrl; what goes the other way is data only.
    Each run begins with ``started`` and ends with its result or error
    (``one_run``: :func:`simulate_and_report` of the child's FMU).
    """
    from fmu_ctrl.fmu.warm import reusing_instances
    from fmu_ctrl.sim.loops import import_loop_modules

    try:
        forward_reports(sender, logging)
        while True:
            try:
                scenario = go.recv()
            except EOFError:  # the parent closed the child
                return 0
            import_loop_modules(scenario.simulation.mode)  # start-up, not a stall (run_scenario)
            sender.send_bytes(protocol.encode_started())
            with reusing_instances():
                one_run(scenario)
    except OSError:  # the pipe is gone: nothing more can reach the parent
        return protocol.LOST_PIPE_STATUS


def simulate_and_report(
    scenario: Scenario,
    fmu: ResolvedFmu,
    sender: multiprocessing.connection.Connection,
    calls: Any,
) -> None:
    """Simulate, streaming rows and time; send the result (without its rows) or the error."""
    from fmu_ctrl.isolation.heartbeat import heartbeat
    from fmu_ctrl.sim.master import simulate

    report_time = time_reporter(sender)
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
    """Send every warning to the parent from now on, as the text of an fmu-ctrl warning.

    fmu-ctrl's warnings (a suspicious mapping at the start) are the parent's
    to print; so are numpy's and scipy's, as one-line messages of its own
    (:mod:`fmu_ctrl.process.library_warnings`), never Python's raw format.
    """
    warnings.simplefilter("always", FmuCtrlWarning)

    def forward(message: Warning | str, category: type[Warning], *_: Any) -> None:
        if issubclass(category, FmuCtrlWarning):
            text = str(message)
        else:
            text = library_warning_text(message, category)
        sender.send_bytes(protocol.encode_warning(text))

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


def escaped_line(text: str) -> str:
    """Return `text` on one line (newlines and other control characters escaped)."""
    from fmu_ctrl.outputs.echo import quote_text

    return quote_text(text)
