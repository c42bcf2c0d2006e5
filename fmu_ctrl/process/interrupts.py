"""Ctrl-C and SIGTERM during a run: the rows so far always reach the disk.

A run stopped by SIGTERM (a batch system, ``kill``, a container shutting
down) ends like one stopped by Ctrl-C.  Python's default for SIGTERM is to die
on the spot, and its default for SIGINT raises :class:`KeyboardInterrupt`
wherever the main thread happens to be, including in the middle of the
clean-up that follows a first Ctrl-C; both lose the run.

:class:`RunSignals` is installed before a run starts and replaces both
defaults with one rule, whatever the timing of the signals:

1. the **first** signal raises :class:`KeyboardInterrupt`, but only inside
   :meth:`RunSignals.interruptible` (the run itself) and never inside a
   :func:`masked` block (releasing the FMU, removing temporary folders,
   writing the files); a first signal arriving there is held back until the
   block ends, or, outside the run, only recorded;
2. the **second** signal is only recorded: it can never interrupt the
   clean-up or the writing that the first one started;
3. the **third** signal leaves at once (exit status 130), for a user who does
   not want to wait: the registered temporary folders are removed and the
   registered child process groups killed, but files not yet written are lost.

At most one KeyboardInterrupt is ever raised per run, so code that catches it
once (the master, the isolation parent, the command line) is never hit by a
second one while it saves what it has.
"""

import os
import shutil
import signal
import tempfile
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from types import FrameType

HANDLED = (signal.SIGINT, signal.SIGTERM)

#: Signals after which fmu-ctrl exits at once, abandoning what is not written yet.
SIGNALS_TO_LEAVE_AT_ONCE = 3


class _State:
    """What the handler knows; one per process (signal handlers are per process)."""

    def __init__(self) -> None:
        self.count = 0
        self.raised = False
        self.interruptible = False
        self.mask_depth = 0
        self.held = False  # a first signal arrived inside a masked block
        self.temp_dirs: set[str] = set()
        self.process_groups: set[int] = set()


_STATE = _State()


def signals_received() -> int:
    """Return how many SIGINT/SIGTERM arrived since :class:`RunSignals` was installed."""
    return _STATE.count


def register_temp_dir(path: str) -> None:
    """Remove `path` even on the third signal's immediate exit (see :func:`forget_temp_dir`)."""
    _STATE.temp_dirs.add(path)


def remove_registered_temp_dirs() -> None:
    """Remove every registered temporary folder now (for a hasty exit)."""
    for path in list(_STATE.temp_dirs):
        shutil.rmtree(path, ignore_errors=True)


def forget_temp_dir(path: str) -> None:
    """Stop tracking a temporary folder that has been removed."""
    _STATE.temp_dirs.discard(path)


#: Seconds :func:`remove_tree` keeps trying while processes that are ending still write.
REMOVE_PATIENCE = 5.0


def remove_tree(path: str, patience: float = REMOVE_PATIENCE) -> None:
    """Remove folder `path`; again while a process that is being stopped still writes into it.

    A child killed a moment ago (a sweep's worker, the FMU it ran) may create
    a file after one pass of ``rmtree``: passes are repeated, for at most
    `patience` seconds, until the folder is gone.
    """
    end = time.monotonic() + patience
    while True:
        shutil.rmtree(path, ignore_errors=True)
        if not os.path.lexists(path) or time.monotonic() > end:
            return
        time.sleep(0.05)


@contextmanager
def private_temp_root(prefix: str) -> Iterator[str]:
    """Yield a new temporary folder for child processes' files, removed however the block ends.

    Child processes told to put their temporary files there (a sweep's
    workers) leave nothing behind when they are stopped part-way: the folder
    goes as a whole, on leaving the block (Ctrl-C and SIGTERM included) and on
    the third signal's hasty exit.

    Yields
    ------
    str
    """
    root = tempfile.mkdtemp(prefix=prefix)
    register_temp_dir(root)
    try:
        yield root
    finally:
        with masked():
            remove_tree(root)
            forget_temp_dir(root)


def register_process_group(pgid: int) -> None:
    """Kill process group `pgid` on the third signal's immediate exit."""
    _STATE.process_groups.add(pgid)


def forget_process_group(pgid: int) -> None:
    """Stop tracking a process group that has ended."""
    _STATE.process_groups.discard(pgid)


def _leave_now(signum: int) -> None:
    """Leave on the third signal: clean what can be cleaned in a moment, exit with 130."""
    for pgid in list(_STATE.process_groups):
        try:
            os.killpg(pgid, signal.SIGKILL)
        except OSError:
            pass
    remove_registered_temp_dirs()
    name = signal.Signals(signum).name
    os.write(2, f"fmu-ctrl: {name} received three times: leaving at once, results not written\n"
             .encode())  # fmt: skip
    os._exit(130)


def _handle(signum: int, _frame: FrameType | None) -> None:
    """Signal handler implementing the rule of the module docstring."""
    state = _STATE
    state.count += 1
    if state.count >= SIGNALS_TO_LEAVE_AT_ONCE:
        _leave_now(signum)
    if state.raised or state.count > 1:
        return
    if state.mask_depth:
        state.held = True
        return
    if state.interruptible:
        state.raised = True
        raise KeyboardInterrupt(signal.Signals(signum).name)


class RunSignals:
    """Install the run's SIGINT/SIGTERM handling for the duration of a ``with`` block.

    The previous handlers come back when the block ends.  With
    `leaving_after_interrupt` (the command line, which exits after the block),
    an interrupted block instead ends with SIGINT and SIGTERM ignored for the
    rest of the process (:func:`hold_signals_while_leaving`).  Outside the main
    thread (where handlers cannot be installed) it does nothing.

    Parameters
    ----------
    leaving_after_interrupt : bool
        Whether the process exits once an interrupted block ends.
    """

    def __init__(self, leaving_after_interrupt: bool = False) -> None:
        self._leaving = leaving_after_interrupt

    def __enter__(self) -> "RunSignals":
        self._installed = threading.current_thread() is threading.main_thread()
        if self._installed:
            global _STATE
            _STATE = _State()
            self._previous = {s: signal.signal(s, _handle) for s in HANDLED}
        return self

    def __exit__(self, *exc: object) -> None:
        if not self._installed:
            return
        if self._leaving and self.interrupted:
            # The command is on its way out with status 130: a second signal landing
            # after this block would meet Python's defaults (SIGTERM kills, SIGINT a
            # traceback), also during the interpreter's teardown.
            hold_signals_while_leaving()
            return
        for s, handler in self._previous.items():
            signal.signal(s, handler)

    @property
    def interrupted(self) -> bool:
        """Whether any SIGINT or SIGTERM arrived."""
        return _STATE.count > 0

    @contextmanager
    def interruptible(self) -> Iterator[None]:
        """Let the first signal raise KeyboardInterrupt inside the block (the run).

        Yields
        ------
        None
        """
        _STATE.interruptible = True
        try:
            if _STATE.count and not _STATE.raised:  # arrived before the run began
                _STATE.raised = True
                raise KeyboardInterrupt("interrupted before the run")
            yield
        finally:
            _STATE.interruptible = False


@contextmanager
def masked() -> Iterator[None]:
    """Hold back a first interrupt for the block (clean-up, writing files); nestable.

    A first signal that arrived inside the block raises KeyboardInterrupt when
    the outermost masked block ends, if the run is still interruptible.
    Outside :class:`RunSignals` (a library caller, Python's default handler)
    it still protects the block against a KeyboardInterrupt from SIGINT.

    Yields
    ------
    None
    """
    state = _STATE
    own_handler = signal.getsignal(signal.SIGINT) is _handle
    previous = None
    if not own_handler and threading.current_thread() is threading.main_thread():
        previous = signal.signal(signal.SIGINT, _hold_default)
    state.mask_depth += 1
    try:
        yield
    finally:
        state.mask_depth -= 1
        if previous is not None:
            signal.signal(signal.SIGINT, previous)
    if state.mask_depth == 0 and state.held:
        state.held = False
        if own_handler and state.interruptible and not state.raised:
            state.raised = True
            raise KeyboardInterrupt("held back during clean-up")
        if previous is not None:
            raise KeyboardInterrupt("held back during clean-up")


def _hold_default(_signum: int, _frame: FrameType | None) -> None:
    """SIGINT inside a masked block when no RunSignals is installed: raise after it."""
    _STATE.held = True


def hold_signals_while_leaving() -> None:
    """Ignore SIGINT and SIGTERM for the rest of an interrupted command's life.

    Python's teardown puts back the default handlers of signals that have a
    Python handler (SIGTERM then kills, SIGINT raises a traceback), so a second
    signal landing after the files are written, while the interpreter winds
    down, would change the exit status from 130.  An ignored signal stays
    ignored through the teardown.  For the command line's exit path only.
    """
    if threading.current_thread() is threading.main_thread():
        for s in HANDLED:
            signal.signal(s, signal.SIG_IGN)
