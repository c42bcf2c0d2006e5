"""SIGTERM handled like Ctrl-C, and interrupts held back while results are written.

A run stopped by SIGTERM (a batch system, ``kill``, a container shutting down)
must end like one stopped by Ctrl-C: the master catches the
:class:`KeyboardInterrupt`, keeps the rows so far and reports ``interrupted``.
Python's default for SIGTERM is to die on the spot, losing everything.
"""

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from types import FrameType

HANDLED = (signal.SIGINT, signal.SIGTERM)


def raise_keyboard_interrupt(signum: int, _frame: FrameType | None) -> None:
    """Signal handler: turn the signal into a KeyboardInterrupt."""
    raise KeyboardInterrupt(signal.Signals(signum).name)


@contextmanager
def sigterm_as_keyboard_interrupt() -> Iterator[None]:
    """Within the block, SIGTERM raises KeyboardInterrupt as SIGINT does.

    Yields
    ------
    None
    """
    if threading.current_thread() is not threading.main_thread():
        yield  # only the main thread may install handlers; leave the defaults
        return
    previous = signal.signal(signal.SIGTERM, raise_keyboard_interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


@contextmanager
def interrupts_deferred() -> Iterator[None]:
    """Hold back SIGINT and SIGTERM during the block; raise KeyboardInterrupt after it.

    Used while results are written, so that an interrupt arriving then cannot
    leave results.csv written and summary.json missing.

    Yields
    ------
    None
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    pending: list[int] = []
    previous = {s: signal.signal(s, lambda signum, _f: pending.append(signum)) for s in HANDLED}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
    if pending:
        raise KeyboardInterrupt(signal.Signals(pending[0]).name)
