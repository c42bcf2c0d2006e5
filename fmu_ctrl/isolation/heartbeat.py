"""Progress counted per FMU call, and the wall-clock limit checked at every one.

The plant wrapper calls :func:`beat` on every FMU call that can take long
(set-up calls, ``fmi2DoStep``, ``fmi2GetDerivatives``).  That does two things
when a :class:`Heartbeat` is installed:

- it counts, so the isolation watchdog (:mod:`fmu_ctrl.isolation.child`) sees
  progress per FMU call, not per output row: a slow but healthy
  co-simulation FMU (20 ms per step, a results row every 2 s) is never taken
  for a hung one.  The count lives in shared memory the parent reads; no
  message is needed, and a hung FMU call stops it;
- it enforces ``limits.max_wall_time`` inside every loop of the master, even
  within one co-simulation period of a million substeps: past the deadline it
  raises :class:`WallTimeLimitReached`, which ends the run as ``diverged``.

Work that makes no FMU call but is bounded, extracting a large FMU, runs
inside :func:`busy`: a thread counts for it, so the watchdog does not take
it for a stall (the archive check bounds what extraction may write, and the
watchdog's hard limit still holds).

Without an installed heartbeat :func:`beat` and :func:`busy` do nothing (library callers).
"""

import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

from fmu_ctrl.exceptions import SimulationError

#: Calls between two looks at the clock (reading it costs more than counting).
CLOCK_EVERY = 16

#: Seconds between two counts while :func:`busy` work runs.
BUSY_TICK = 0.05


class WallTimeLimitReached(SimulationError):
    """``limits.max_wall_time`` ran out inside an FMU loop."""


class Heartbeat:
    """The per-run counter and deadline.

    Parameters
    ----------
    max_wall_time : float
        Seconds from now after which :meth:`tick` raises.
    shared : object with a ``value`` attribute, optional
        Shared-memory counter the watchdog in the parent process reads.
    """

    def __init__(self, max_wall_time: float, shared: Any = None) -> None:
        self.max_wall_time = max_wall_time
        self.deadline = time.perf_counter() + max_wall_time
        self.shared = shared
        self.count = 0

    def tick(self, calls: int = 1) -> None:
        """Count `calls` FMU calls (several: made in C); raise past the deadline."""
        self.count += calls
        if self.shared is not None:
            self.shared.value = self.count
        if (calls > 1 or self.count % CLOCK_EVERY == 0) and time.perf_counter() > self.deadline:
            raise WallTimeLimitReached(f"wall-time limit of {self.max_wall_time:g} s reached")

    def count_while(self, done: threading.Event) -> None:
        """Thread body: count every :data:`BUSY_TICK` seconds until `done` is set."""
        while not done.wait(BUSY_TICK):
            self.count += 1
            if self.shared is not None:
                self.shared.value = self.count


_CURRENT: Heartbeat | None = None


def beat() -> None:
    """Count an FMU call for the installed heartbeat, if any (cheap when there is none)."""
    current = _CURRENT
    if current is not None:
        current.tick()


def beats(calls: int) -> None:
    """Count `calls` FMU calls at once, as :func:`beat` counts one (a loop running in C)."""
    current = _CURRENT
    if current is not None and calls:
        current.tick(calls)


@contextmanager
def heartbeat(max_wall_time: float, shared: Any = None) -> Iterator[Heartbeat]:
    """Install a :class:`Heartbeat` for the block.

    Yields
    ------
    Heartbeat
    """
    global _CURRENT
    previous, _CURRENT = _CURRENT, Heartbeat(max_wall_time, shared)
    try:
        yield _CURRENT
    finally:
        _CURRENT = previous


@contextmanager
def busy() -> Iterator[None]:
    """Count progress for the block, which makes no FMU call (extraction); nothing if no heartbeat.

    Yields
    ------
    None
    """
    current = _CURRENT
    if current is None:
        yield
        return
    done = threading.Event()
    counter = threading.Thread(target=current.count_while, args=(done,), daemon=True)
    counter.start()
    try:
        yield
    finally:
        done.set()
        counter.join()
