"""Keep what an FMU starts inside the run: its descriptors, its daemons.

An FMU is native code and may fork, even start a daemon in a session of its
own (``setsid()``), which a kill of the run's process group does not reach.
Two mechanisms contain it here (Linux; elsewhere :func:`available` is False
and nothing is done):

- :func:`close_inherited_descriptors`: a process forked from fmu-ctrl holds
  copies of every descriptor fmu-ctrl had open, the pipe to the figure
  worker's stdin among them.  A daemon keeping such a pipe open kept the
  worker waiting for an end of file.  What the child does not need is closed.
- :func:`become_subreaper` (``prctl(PR_SET_CHILD_SUBREAPER)``) and
  :func:`end_descendants`: an orphaned process below a subreaper is
  re-parented to it instead of to init, so every process the FMU started,
  daemons in new sessions included, stays a child of the subreaper, which
  kills them all when the run ends.

Standard library only (ctypes for ``prctl``): the isolation child imports it
before anything that takes time.
"""

import ctypes
import os
import signal
import sys

#: prctl(2) option: orphaned descendants are re-parented to this process (Linux >= 3.4).
PR_SET_CHILD_SUBREAPER = 36
#: Rounds of killing and reaping before giving up on a process that keeps forking.
MAX_ROUNDS = 1000
#: Where a process lists its descriptors (Linux).
PROC_FDS = "/proc/self/fd"


def available() -> bool:
    """Whether this platform has what containment needs (Linux: prctl and /proc)."""
    return sys.platform.startswith("linux") and os.path.isdir(PROC_FDS)


def become_subreaper() -> bool:
    """Make this process the subreaper of its descendants; return whether the kernel agreed."""
    libc = ctypes.CDLL(None, use_errno=True)
    return libc.prctl(PR_SET_CHILD_SUBREAPER, 1, 0, 0, 0) == 0


def close_inherited_descriptors(keep: set[int]) -> None:
    """Close every descriptor of this process but standard input/output/error and `keep`.

    For a child forked (not executed) from fmu-ctrl: it shares the parent's
    open pipes, sockets and files, and so would any process the FMU starts.
    """
    keep = keep | {0, 1, 2}
    for name in os.listdir(PROC_FDS):  # the listing's own descriptor is gone by the loop
        fd = int(name)
        if fd not in keep:
            try:
                os.close(fd)
            except OSError:  # the listing's own descriptor, closed already
                pass


def children(pid: int) -> list[int]:
    """Return the pids of the live or unreaped children of process `pid` (from /proc)."""
    found = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat", "rb") as stat:
                fields = stat.read().rsplit(b")", 1)[1].split()
        except OSError:  # ended meanwhile
            continue
        if len(fields) > 1 and int(fields[1]) == pid:
            found.append(int(entry))
    return found


def end_descendants() -> None:
    """Kill and reap every descendant of this process (a subreaper: orphans are its children).

    Killing a child re-parents its own children here; each round kills the
    children found, waits for them, and looks again, until none is left
    (bounded by :data:`MAX_ROUNDS` against a process forking faster than it is
    killed).
    """
    me = os.getpid()
    for _ in range(MAX_ROUNDS):
        found = children(me)
        if not found:
            break
        for pid in found:
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        for pid in found:
            try:
                os.waitpid(pid, 0)
            except ChildProcessError:  # reaped already (or not ours after all)
                pass
