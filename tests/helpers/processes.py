"""Waiting for processes and finding them (Linux /proc), for the tests that signal or kill runs.

Every wait is for a condition with a deadline, never a fixed sleep: the deadline
only bounds a hang, so it is generous (a loaded 2-core machine is slow).
"""

import subprocess
import time
from collections.abc import Callable
from pathlib import Path

#: Seconds a condition may take before the test fails (a bound against a hang, not a timing).
DEADLINE = 120.0


def wait_until(
    condition: Callable[[], object],
    what: str,
    proc: subprocess.Popen | None = None,
    deadline: float = DEADLINE,
) -> None:
    """Poll `condition` until it holds; fail if `proc` ends first or `deadline` seconds pass."""
    end = time.monotonic() + deadline
    while not condition():
        if proc is not None:
            assert proc.poll() is None, f"ended before {what}: {proc.communicate()}"
        assert time.monotonic() < end, f"not {what} within {deadline:g} s"
        time.sleep(0.01)


def processes_marked(mark: str) -> list[int]:
    """Return the live processes whose environment carries `mark` (children included)."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            if mark.encode() in (entry / "environ").read_bytes():
                status = (entry / "status").read_text()
                if "\nState:\tZ" not in status:
                    found.append(int(entry.name))
        except OSError:
            continue
    return found


def process_table() -> dict[int, tuple[int, bytes]]:
    """Every process now: pid -> (parent pid, command line)."""
    found = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            parent = int((entry / "stat").read_text().rsplit(")", 1)[1].split()[1])
            found[int(entry.name)] = (parent, (entry / "cmdline").read_bytes())
        except (OSError, IndexError):  # gone meanwhile
            continue
    return found
