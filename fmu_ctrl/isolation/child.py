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

The watchdog (:mod:`fmu_ctrl.isolation.watchdog`) counts the child's FMU
calls and messages as progress and reads the pipe without ever blocking on
it; what it reads is data, never code (:mod:`fmu_ctrl.isolation.protocol`).
The child's side (:mod:`fmu_ctrl.isolation.runner`) contains what the FMU
starts: on Linux a keeper process, the subreaper of the FMU's processes,
runs the FMU in a process of its own, which closes the descriptors it
inherited and does not need, and ends every process the FMU started, daemons
in new sessions included, when the run ends or fmu-ctrl dies (``kill -9`` too).
"""

import copyreg
import multiprocessing
import os
import re
import shutil
import sys
import tempfile
import threading
import time
from types import MappingProxyType
from typing import Any

from fmu_ctrl.fmu.fmi_logging import fmi_settings
from fmu_ctrl.fmu.preflight import ResolvedFmu, resolve_fmu
from fmu_ctrl.isolation.runner import child_main
from fmu_ctrl.isolation.watchdog import _Stream, kill_group, watch
from fmu_ctrl.process.interrupts import (
    forget_process_group,
    forget_temp_dir,
    masked,
    register_process_group,
    register_temp_dir,
)
from fmu_ctrl.scenario.scenario import Scenario
from fmu_ctrl.sim.recording import ColumnLayout, SimulationResult, extra_columns, rows_to_array
from fmu_ctrl.sim.status import INTERRUPTED_MESSAGE, Progress, RunStatus

#: Default seconds without any report from the child before the watchdog kills it.
DEFAULT_STALL_TIMEOUT = 60.0


def read_only_mapping(items: dict[str, Any]) -> MappingProxyType:
    """Rebuild a read-only mapping on the other side of the pipe."""
    return MappingProxyType(items)


# Scenario holds read-only mappings (MappingProxyType), which pickle cannot
# handle (the type is not importable by name): send them as plain dicts.
copyreg.pickle(MappingProxyType, lambda proxy: (read_only_mapping, (dict(proxy),)))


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
    fmu : ResolvedFmu, optional
        The scenario's plant FMU resolved already; resolved here when not given.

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
        fmu: ResolvedFmu | None = None,
    ) -> None:
        self.scenario = scenario
        self.stall_timeout = stall_timeout
        # Fail fast, exit status 2, before starting anything; the child gets the FMU as resolved.
        self.fmu = fmu if fmu is not None else resolve_fmu(scenario.plant)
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
                self.child_scenario(),
                self.fmu,
                sender,
                go,
                self.workdir,
                self.calls,
                os.getpid(),
                self.method == "fork",
                fmi_settings(),
            ),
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

    def child_scenario(self) -> Scenario | None:
        """Return the scenario the child starts with (None: it waits for each run's)."""
        return self.scenario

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
        stream, started, status = _Stream(), time.perf_counter(), None
        self.stream = stream
        try:
            try:
                self.go.send(self.go_message())  # into an empty pipe: never blocks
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
            self.after_run(status == RunStatus.OK)
        if stream.result is not None and status == RunStatus.OK:
            return stream.result
        if stream.error is not None and status == RunStatus.OK:
            raise stream.error
        if status == RunStatus.INTERRUPTED:
            message = f"{message} (stopped at t = {stream.time:.6g} s)"
        wall = time.perf_counter() - started
        return result_from_rows(self.scenario, stream.rows, status, message, wall, self.fmu)

    def go_message(self) -> Any:
        """Return what the child is sent to start its run: a go (it holds the scenario)."""
        return "go"

    def after_run(self, delivered: bool) -> None:
        """End the child after its run (`delivered`: it sent its result or error)."""
        # A child that delivered its result is exiting by itself: give it a moment.
        self.close(grace=2.0 if delivered else 0.0)

    def close(self, grace: float = 0.0) -> None:
        """Kill and reap the child, remove its folder (once; later calls do nothing)."""
        if self.child is None:
            return
        child, self.child = self.child, None
        with masked():  # a further signal must not stop the clean-up half-way
            self.go.close()  # a child still waiting for the go sees its end and runs nothing
            stop_child(child, grace)
            self.receiver.close()
            # A killed child cannot remove its extracted FMU: its temp folder is this one.
            shutil.rmtree(self.workdir, ignore_errors=True)
            forget_temp_dir(self.workdir)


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
