"""Where a sweep's runs execute: local worker processes, or a Dask cluster.

Both executors take :class:`~fmu_ctrl.sweep.worker.RunTask` objects and yield
:class:`~fmu_ctrl.sweep.worker.RunOutcome` objects as runs finish, in any
order (``runs.csv`` is sorted afterwards).  A run that fails in any way is
one failed outcome; the sweep goes on.

Local: a :class:`concurrent.futures.ProcessPoolExecutor` of long-lived
worker processes, each running many runs.  Where the platform has it they are
forked from a ``forkserver`` that imported what a run needs once, so a
worker (and one started again after a crash) costs a fork, not an interpreter
importing numpy, scipy, fmpy and python-control (seconds on a loaded
machine); elsewhere they are spawned.  If a worker process dies (a crash in
an FMU run in-process), the pool is broken: its runs in flight are run again,
each isolated in a child process of its own, so the one at fault fails alone.

Dask: :class:`fmu_ctrl.sweep.dask_cluster.DaskExecutor`.
"""

import contextlib
import multiprocessing
import multiprocessing.util
import os
import tempfile
from collections.abc import Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import replace

from fmu_ctrl.exceptions import InputError
from fmu_ctrl.outputs.echo import quote_text
from fmu_ctrl.process.interrupts import private_temp_root
from fmu_ctrl.process.parent_death import die_with_parent, has_ended
from fmu_ctrl.sweep.worker import RunOutcome, RunTask, exception_line, run_task


def failed_outcome(task: RunTask, message: str) -> RunOutcome:
    """Return the outcome of a run that ended without an answer from its worker."""
    return RunOutcome(task.run_id, {"status": "failed", "end_time": 0.0, "message": message}, 0.0)


#: What a run imports, preloaded by the forkserver so each worker inherits it; first
#: the module that makes the server die with the client (fmu_ctrl/sweep/tether.py).
WORKER_PRELOAD = [
    "fmu_ctrl.sweep.tether", "fmu_ctrl.sweep.worker", "fmu_ctrl.sim.master",
    "fmu_ctrl.outputs.metrics", "fmu_ctrl.isolation.child", "fmu_ctrl.fmu.plant",
    "fmu_ctrl.analysis.deployment_setup",
    "fmpy.model_description", "lxml.etree", "scipy.integrate",
    # The loops and the warm machinery: once in the server, not at each worker's first run.
    "fmu_ctrl.sim.sampled_compiled", "fmu_ctrl.sim.continuous_compiled",
    "fmu_ctrl.compiled.loop", "fmu_ctrl.fmu.warm", "fmu_ctrl.isolation.kept",
]  # fmt: skip


#: Seconds to wait for each stopped worker process to end.
STOP_WAIT = 10.0


def tether_to_parent(client: int, temp_root: str | None = None) -> None:
    """End this worker when its parent ends; at once if the sweep's `client` is gone already.

    The pool's initializer (see fmu_ctrl/sweep/tether.py).  The parent is the
    forkserver (or the client, if spawned).  A client killed in the forkserver's
    first moments, before the server could tie itself to it, may still have its
    requests for workers queued on the server's socket: each worker started for
    one finds the client gone and leaves, and the server, its liveness pipe then
    closed, leaves after them.
    """
    die_with_parent(os.getppid())
    # After the request, not before: a client killed from now on takes the server down,
    # and the server this worker; one killed before is found ended here.
    if has_ended(client):
        os._exit(1)
    if temp_root is not None:  # the sweep's own folder: removed as a whole when it ends
        tempfile.tempdir = os.environ["TMPDIR"] = temp_root


#: Longest path of a Unix socket (``sun_path`` less its NUL: 107 on Linux, 103 on macOS).
SOCKET_PATH_MAX = 103
#: What multiprocessing adds to its folder's parent for the forkserver's socket:
#: ``/pymp-XXXXXXXX/listener-XXXXXXXX``.
SOCKET_NAME_LENGTH = len("/pymp-XXXXXXXX/listener-XXXXXXXX")
#: Short parents for that folder when the temporary folder's path is too long.
SHORT_TEMP_PARENTS = ("/tmp", "/var/tmp", "/dev/shm")  # noqa: S108 - mkdtemp: a 0700 folder


def forkserver_socket_folder() -> str:
    """Return multiprocessing's folder (its forkserver's socket goes there), short enough.

    A long ``$TMPDIR`` made the socket's path too long to bind (``OSError: AF_UNIX
    path too long``): the folder is then made in the first short parent that
    takes it (a private ``pymp-*`` folder, removed at exit by multiprocessing).

    Raises
    ------
    InputError
        No short parent takes it, or multiprocessing chose its folder already.
    """
    longest = SOCKET_PATH_MAX - SOCKET_NAME_LENGTH
    if len(os.fsencode(tempfile.gettempdir())) > longest:
        usable = [p for p in SHORT_TEMP_PARENTS if os.access(p, os.W_OK | os.X_OK)]
        saved, tempfile.tempdir = tempfile.tempdir, (usable or [None])[0]
        try:  # made (and kept for the process) now, in that parent
            multiprocessing.util.get_temp_dir()
        finally:
            tempfile.tempdir = saved
    folder = multiprocessing.util.get_temp_dir()
    if len(os.fsencode(folder)) + len("/listener-XXXXXXXX") > SOCKET_PATH_MAX:
        raise InputError(
            f"TMPDIR={quote_text(tempfile.gettempdir())}: longer than the "
            f"{longest} bytes a local worker's socket path allows and none of "
            f"{', '.join(SHORT_TEMP_PARENTS)} is writable: set a shorter TMPDIR"
        )
    return folder


def worker_context() -> multiprocessing.context.BaseContext:
    """Return the start method of the local workers: a preloaded forkserver, else spawn.

    Both start each worker from a fresh single-threaded process, never from
    the client (whose threads and libraries a plain fork would copy).
    """
    if "forkserver" not in multiprocessing.get_all_start_methods():
        return multiprocessing.get_context("spawn")
    forkserver_socket_folder()
    context = multiprocessing.get_context("forkserver")
    context.set_forkserver_preload(WORKER_PRELOAD)  # read when the server first starts
    return context


class LocalExecutor:
    """Runs on `workers` long-lived local processes (from a fresh process, never forked from us).

    Used as a context manager, the worker processes (and what they keep warm:
    the plant FMUs loaded, the controller library) and their temporary folder
    last until the block ends, across calls of :meth:`outcomes`; otherwise each
    call starts its own and stops them at its end.
    """

    def __init__(self, workers: int) -> None:
        self.workers = workers
        self._pool: ProcessPoolExecutor | None = None
        self._kept = False
        self._temp = contextlib.ExitStack()

    def __enter__(self) -> "LocalExecutor":
        self._kept = True
        return self

    def __exit__(self, *exc: object) -> None:
        self._kept = False
        self.close()

    def close(self) -> None:
        """Stop the worker processes once their runs are done, then remove their folder."""
        pool, self._pool = self._pool, None
        if pool is not None:
            pool.shutdown(wait=True, cancel_futures=True)
        self._temp.close()

    def _live_pool(self) -> ProcessPoolExecutor:
        """Return the pool of worker processes, started (with its temporary folder) if none.

        The workers' temporary files (extracted FMUs, isolation folders) go into
        one folder of theirs, removed when they are stopped, interrupted too.
        """
        if self._pool is None:
            temp_root = self._temp.enter_context(private_temp_root("fmu-ctrl-sweep-"))
            # Each worker dies with its parent (the forkserver, or this process if spawned).
            self._pool = ProcessPoolExecutor(self.workers, mp_context=worker_context(),
                                             initializer=tether_to_parent,
                                             initargs=(os.getpid(), temp_root))  # fmt: skip
        return self._pool

    def outcomes(self, tasks: list[RunTask]) -> Iterator[RunOutcome]:
        """Yield each task's outcome as it finishes."""
        pending = list(reversed(tasks))
        try:
            while pending:
                yield from self._until_broken(pending)
        finally:
            if not self._kept:
                self.close()

    def _until_broken(self, pending: list[RunTask]) -> Iterator[RunOutcome]:
        """Run `pending` (popped from its end) until done or a worker process dies.

        The runs in flight when a worker died are put back, each to run alone in
        an isolation child (a run isolated already is that run's failed row).
        """
        pool = self._live_pool()
        in_flight: dict[Future, RunTask] = {}
        broken = False
        with self._stopped_on_interrupt():
            while (pending or in_flight) and not broken:
                while pending and len(in_flight) < 2 * self.workers:
                    task = pending.pop()
                    in_flight[pool.submit(run_task, task)] = task
                done, _ = wait(in_flight, return_when=FIRST_COMPLETED)
                for future in done:
                    task = in_flight.pop(future)
                    try:
                        yield future.result()
                    except BrokenProcessPool:
                        broken = True
                        in_flight[future] = task
                    except Exception as exc:  # noqa: BLE001 - e.g. an unpicklable result
                        yield failed_outcome(task, exception_line(exc))
        if broken:
            pool.shutdown(wait=True)  # its runs all failed with it; a new pool runs the rest
            self._pool = None
        for task in in_flight.values():  # a worker died: each again, alone in a child
            if task.isolate:
                yield failed_outcome(task, "the worker process died during the run")
            else:
                pending.append(replace(task, isolate=True))

    @contextlib.contextmanager
    def _stopped_on_interrupt(self) -> Iterator[None]:
        """Stop the workers at once on Ctrl-C, before the pool would wait for their runs."""
        try:
            yield
        except (KeyboardInterrupt, GeneratorExit):
            self.cancel()
            raise

    def cancel(self) -> None:
        """Drop queued runs and stop the worker processes (after Ctrl-C)."""
        pool, self._pool = self._pool, None
        if pool is not None:
            processes = list((pool._processes or {}).values())  # noqa: SLF001
            pool.shutdown(wait=False, cancel_futures=True)
            for process in processes:  # a run in a worker would otherwise finish first
                process.terminate()
            for process in processes:  # gone before their temporary folder is removed
                process.join(STOP_WAIT)
        self._temp.close()
