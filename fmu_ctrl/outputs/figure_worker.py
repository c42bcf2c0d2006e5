"""A run's figures drawn in a worker process started before the run.

Drawing the figures costs more than the rest of what ``simulate`` does after the run,
and importing matplotlib nearly as much again. So ``simulate`` starts this worker
(``python -m fmu_ctrl.outputs.figure_process``, the worker's side) first, as soon as the
scenario file is parsed and before it is checked (:func:`figure_worker_started`; stopped
at once if the scenario is refused or writes no figures): while this process checks the
scenario, loads scipy and runs, the worker imports matplotlib and, once
:func:`rehearsing` has sent it the run's columns and time span, rehearses the figures on
made-up data (fonts, mathtext, the time axis laid out once,
:func:`fmu_ctrl.outputs.plots.rehearse`), on another core. After the run the parent
hands it the results and writes results.csv and the summary; meanwhile the worker forks
once and the two processes take the figures from a shared queue (one byte per figure in
a pipe), each writing its files atomically into the output directory and reporting them.
The parent writes summary.json only when every figure is reported, so the promises of
docs/reliability.md hold: a file with its final name is complete, summary.json comes
last.

A worker that dies, or reports nothing for :data:`STALL_TIMEOUT` seconds, is
killed and the figures it did not deliver are drawn in the parent after a
warning; one that cannot write a file (disk full) is an
:class:`~fmu_ctrl.outputs.directory.OutputWriteError` naming it, as in the
parent.  The worker ignores SIGINT (Ctrl-C reaches the whole terminal process
group; the parent decides what an interrupt means) and leaves on SIGTERM
after removing the temporary file it was writing.

Protocol: the parent writes pickled messages to the worker's stdin,
``("rehearse", {...})`` then ``("render", {...})``, and closes it; the worker
writes lines to its stdout: ``files NAME...`` (the figure files it will write)
once matplotlib is loaded and the rehearsal asked for, then ``done FILE`` per
file written, ``fail FILE<TAB>REASON`` when one cannot be, ``end`` when both
processes are done.  Each line is one ``write`` shorter than
``PIPE_BUF``, so the two processes' lines never interleave.
"""

import os
import pickle
import select
import signal
import subprocess
import sys
import tempfile
import warnings
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any

from fmu_ctrl.exceptions import FmuCtrlWarning
from fmu_ctrl.outputs.directory import atomic_write_bytes
from fmu_ctrl.outputs.figure_process import REASON_CHARS
from fmu_ctrl.process.interrupts import forget_process_group, register_process_group

if TYPE_CHECKING:
    from fmu_ctrl.scenario.scenario import Scenario

#: Seconds without a word from the worker after which it is taken for hung.
STALL_TIMEOUT = 120.0
#: Seconds a worker asked to stop (SIGTERM) gets before it is killed.
STOP_GRACE = 5.0
#: One thread each for BLAS and OpenMP: the worker draws, and a pool would slow its start.
WORKER_ENV = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


class WorkerGone(Exception):
    """The worker ended, or stalled, before delivering what was asked."""


class FigureFailed(Exception):
    """The worker could not write (or draw) one file: `name`, and why."""

    def __init__(self, name: str, reason: str) -> None:
        super().__init__(f"{name}: {reason}")
        self.name, self.reason = name, reason


@dataclass
class FigureWorker:
    """The parent's end of a figure worker: send it work, collect its reports.

    Made by :func:`figure_worker_for`, which also closes it.
    """

    process: subprocess.Popen
    stderr: IO[bytes]
    stall_timeout: float = STALL_TIMEOUT
    files: list[str] | None = None
    done: set[str] = field(default_factory=set)
    failures: dict[str, str] = field(default_factory=dict)
    _pending: bytes = b""
    _ended: bool = False
    _asked: bool = False

    def send(self, kind: str, body: dict[str, Any], last: bool = False) -> None:
        """Send one message; `last` closes the worker's stdin after it.

        Raises
        ------
        WorkerGone
            If the worker's stdin is closed (it died).
        """
        try:
            pickle.dump((kind, body), self.process.stdin, protocol=pickle.HIGHEST_PROTOCOL)
            self.process.stdin.flush()
            if last:
                self.process.stdin.close()
        except (OSError, ValueError) as exc:  # a broken pipe, or stdin closed already
            raise WorkerGone(self.gone_reason()) from exc

    def file_names(self) -> list[str]:
        """Return the files the worker will write, in order (waits until it has said).

        Raises
        ------
        WorkerGone
        """
        while self.files is None:
            self.read_reports()
        return self.files

    def render(self, request: dict[str, Any]) -> None:
        """Hand the worker the results to draw (see :func:`render_request`).

        Raises
        ------
        WorkerGone
        """
        self._asked = True
        self.send("render", request, last=True)

    def wait_for(self, name: str) -> None:
        """Return once the worker has reported file `name` written.

        Raises
        ------
        FigureFailed
            If the worker reported that it could not write the file.
        WorkerGone
            If it ended or stalled without reporting the file.
        """
        while name not in self.done:
            if name in self.failures:
                raise FigureFailed(name, self.failures[name])
            if self._ended:
                raise WorkerGone(self.gone_reason())
            self.read_reports()

    def read_reports(self) -> None:
        """Read what the worker reports, waiting up to the stall timeout for it.

        Raises
        ------
        WorkerGone
            On end of file or after the stall timeout.
        """
        fd = self.process.stdout.fileno()
        ready, _, _ = select.select([fd], [], [], self.stall_timeout)
        if not ready:
            raise WorkerGone(f"no word from it for {self.stall_timeout:g} s")
        chunk = os.read(fd, 65536)
        if not chunk:
            self._ended = True
            raise WorkerGone(self.gone_reason())
        *lines, self._pending = (self._pending + chunk).split(b"\n")
        for line in lines:
            self.take_report(line.decode("utf-8", "replace"))

    def take_report(self, line: str) -> None:
        """Record one report line."""
        kind, _, rest = line.partition(" ")
        if kind == "files":
            self.files = rest.split()
        elif kind == "done":
            self.done.add(rest)
        elif kind == "fail":
            name, _, reason = rest.partition("\t")
            self.failures[name] = reason
        elif kind == "end":
            self._ended = True

    def gone_reason(self) -> str:
        """Return why the worker is no more, as far as one can tell (exit status, last error)."""
        try:
            status = self.process.wait(timeout=STOP_GRACE)  # its output ended: it is ending
        except subprocess.TimeoutExpired:
            return "it stopped answering"
        self.stderr.seek(0)
        lines = self.stderr.read().decode("utf-8", "replace").strip().splitlines()
        how = f"killed by signal {-status}" if status < 0 else f"exit status {status}"
        return f"{how}: {lines[-1][:REASON_CHARS]}" if lines else how

    def close(self) -> None:
        """Stop the worker if it still runs, and reap it."""
        delivered = self.files is not None and self.done.issuperset(self.files)
        if self._ended or delivered:
            # It said "end", closed its output or wrote every file: it is leaving on its
            # own (a SIGTERM now would cost it an unwinding and a teardown to wait for).
            try:
                self.process.wait(timeout=STOP_GRACE)
            except subprocess.TimeoutExpired:
                pass
        if self.process.poll() is None:
            # Before a request it has written nothing: no need to let it tidy up.
            self.stop(signal.SIGTERM if self._asked else signal.SIGKILL)
        self.process.wait()
        forget_process_group(self.process.pid)
        for stream in (self.process.stdin, self.process.stdout, self.stderr):
            try:
                stream.close()
            except OSError:
                pass

    def stop(self, signum: int) -> None:
        """Signal the worker's process group; kill it if not gone after :data:`STOP_GRACE`."""
        try:
            os.killpg(self.process.pid, signum)
            os.killpg(self.process.pid, signal.SIGCONT)  # a stopped worker must see it too
            self.process.wait(timeout=STOP_GRACE)
        except subprocess.TimeoutExpired:
            os.killpg(self.process.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass


def start_figure_worker() -> FigureWorker | None:
    """Start a figure worker process; None if it cannot be started.

    Returns
    -------
    FigureWorker or None
    """
    package_root = str(Path(__file__).resolve().parents[2])  # the worker runs this code
    path = os.pathsep.join(filter(None, [package_root, os.environ.get("PYTHONPATH")]))
    env = {**os.environ, **WORKER_ENV, "PYTHONPATH": path}
    stderr = tempfile.TemporaryFile()
    try:
        process = subprocess.Popen(
            [sys.executable, "-m", "fmu_ctrl.outputs.figure_process"], stdin=subprocess.PIPE,
            stdout=subprocess.PIPE, stderr=stderr, env=env, start_new_session=True,
        )  # fmt: skip
    except OSError:
        stderr.close()
        return None
    register_process_group(process.pid)  # a third Ctrl-C kills it too
    return FigureWorker(process, stderr)


@contextmanager
def figure_worker_started(wanted: bool = True) -> Iterator[FigureWorker | None]:
    """Start a figure worker now, and stop and reap it on leaving; None if it cannot start.

    ``simulate`` starts it before checking the scenario: matplotlib then loads
    in the worker while this process checks it and loads the rest.
    :func:`rehearsing` gives it the scenario.

    Parameters
    ----------
    wanted : bool
        False: start nothing (yields None).

    Yields
    ------
    FigureWorker or None
    """
    worker = start_figure_worker() if wanted else None
    try:
        yield worker
    finally:
        if worker is not None:
            worker.close()


def rehearsing(worker: FigureWorker | None, scenario: "Scenario") -> FigureWorker | None:
    """Return `worker` rehearsing the scenario's figures; None if it writes none (worker stopped).

    Parameters
    ----------
    worker : FigureWorker or None
        From :func:`figure_worker_started`.
    scenario : Scenario

    Returns
    -------
    FigureWorker or None
    """
    if worker is None or not scenario.output.figures:
        if worker is not None:
            worker.close()
        return None
    from fmu_ctrl.sim.recording import ColumnLayout

    rehearsal = {"columns": ColumnLayout(scenario.joints, False).names,
                 "stop_time": scenario.simulation.stop_time,
                 "formats": scenario.output.figure_formats, "dpi": scenario.output.dpi,
                 "labels": {"scenario": scenario.name}}  # fmt: skip
    try:
        worker.send("rehearse", rehearsal)
    except WorkerGone:
        pass  # found out, and said, when the figures are asked for
    return worker


@contextmanager
def figure_worker_for(scenario: "Scenario") -> Iterator[FigureWorker | None]:
    """Start a figure worker for the scenario's run, rehearsing while the run executes.

    Yields None when the scenario writes no figures or no worker could start.

    Yields
    ------
    FigureWorker or None
    """
    if not scenario.output.figures:
        yield None
        return
    with figure_worker_started() as worker:
        yield rehearsing(worker, scenario)


def render_request(
    data: Any, labels: dict[str, Any], sign_change_times: list[float], directory: Path
) -> dict[str, Any]:
    """Return the ``render`` message: the results, the figures' labels, where to write."""
    return {"data": data, "labels": labels, "times": sign_change_times,
            "directory": str(directory)}  # fmt: skip


class FigureFiles:
    """The figure files of one run: drawn by the worker when there is one, here otherwise.

    Parameters
    ----------
    worker : FigureWorker or None
    request : dict
        From :func:`render_request`.
    draw_here : callable
        Returns ``{file name: render}`` (:func:`fmu_ctrl.outputs.plots.figure_files`) for
        drawing in this process: without a worker, or for the files a failed
        worker did not deliver.
    """

    def __init__(
        self,
        worker: FigureWorker | None,
        request: dict[str, Any],
        draw_here: Callable[[], dict[str, Callable[[], bytes]]],
    ) -> None:
        self.worker, self.request = worker, request
        self._draw_here = draw_here
        self._here: dict[str, Callable[[], bytes]] | None = None
        self.names = self._names()

    def _names(self) -> list[str]:
        if self.worker is not None:
            try:
                return self.worker.file_names()
            except WorkerGone as exc:
                self._give_up(str(exc))
        return list(self.here())

    def here(self) -> dict[str, Callable[[], bytes]]:
        """Return the files to render in this process (matplotlib imported on first call)."""
        if self._here is None:
            self._here = self._draw_here()
        return self._here

    def start(self) -> None:
        """Hand the worker the results: it draws while the caller writes its own files."""
        if self.worker is not None:
            try:
                self.worker.render(self.request)
            except WorkerGone as exc:
                self._give_up(str(exc))

    def write(self, name: str, path: Path) -> None:
        """Have file `name` written at `path`: wait for the worker's report, or draw it here.

        Raises
        ------
        FigureFailed
            If the worker could not write it.
        OSError
            If it cannot be written here.
        """
        if self.worker is not None:
            try:
                self.worker.wait_for(name)
                return
            except WorkerGone as exc:
                self._give_up(str(exc))
        for stray in path.parent.glob(f".{name}.*.part"):  # a killed worker's half-written file
            stray.unlink(missing_ok=True)
        atomic_write_bytes(path, self.here()[name]())

    def delivered(self) -> list[str]:
        """Return the files the worker has reported written, in writing order."""
        done = self.worker.done if self.worker is not None else set()
        return [name for name in self.names if name in done]

    def _give_up(self, reason: str) -> None:
        """Warn, stop the worker, and draw what is left here."""
        warnings.warn(f"the figure worker failed ({reason}); drawing the figures in this process",
                      FmuCtrlWarning, stacklevel=3)  # fmt: skip
        worker, self.worker = self.worker, None
        if worker is not None:
            worker.close()
