"""The progress bars on stderr: one tqdm set-up for ``simulate`` (time) and ``sweep`` (runs).

A bar is drawn only on a terminal and never when quiet, so logs and pipes get
no control characters; tqdm is imported when a bar is made, not at start-up.
"""

import sys
from typing import Any


class TerminalBar:
    """A tqdm bar on stderr, off when `quiet` or stderr is not a terminal; a context manager.

    Parameters
    ----------
    quiet : bool
        Disable the bar.
    **options
        tqdm's options (``total``, ``unit``, ``desc``, ``bar_format``, ``initial``).
    """

    def __init__(self, quiet: bool, **options: Any) -> None:
        from tqdm import tqdm

        self._bar = tqdm(file=sys.stderr, disable=quiet or not sys.stderr.isatty(), **options)

    def __enter__(self) -> "TerminalBar":
        return self

    def __exit__(self, *exc: object) -> None:
        self._bar.close()


class TimeBar(TerminalBar):
    """``simulate``'s bar over simulated time; call it with each new time.

    Parameters
    ----------
    stop_time : float
        Simulated time at 100 %.
    quiet : bool
        Disable the bar.
    """

    def __init__(self, stop_time: float, quiet: bool) -> None:
        super().__init__(
            quiet, total=stop_time, unit="s", desc="simulating",
            bar_format="{desc}: {percentage:3.0f}%|{bar}| t = {n:.2f}/{total:g} s [{elapsed}]",
        )  # fmt: skip
        self._shown = 0.0

    def __call__(self, t: float) -> None:
        """Advance the bar to simulated time `t`."""
        if t > self._shown:
            self._bar.update(t - self._shown)
            self._shown = t


class RunsBar(TerminalBar):
    """``sweep``'s bar over runs: done of total, failed, time left.

    Parameters
    ----------
    total, resumed : int
        Runs of the sweep; runs already finished (a resume starts there).
    quiet : bool
        Disable the bar.
    """

    def __init__(self, total: int, resumed: int, quiet: bool) -> None:
        super().__init__(
            quiet, total=total, initial=resumed, unit="run", desc="sweep",
            bar_format="{desc}: {n}/{total} runs |{bar}| {postfix} [{elapsed}<{remaining}]",
        )  # fmt: skip
        self._bar.set_postfix_str("0 failed")

    def update(self, failed: int) -> None:
        """Show one more finished run, `failed` of them failed so far."""
        self._bar.set_postfix_str(f"{failed} failed", refresh=False)
        self._bar.update(1)
