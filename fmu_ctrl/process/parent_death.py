"""A process that ends when its parent ends, ``kill -9`` of the parent included.

Used by the isolated FMU child (:mod:`fmu_ctrl.isolation.child`) and by the
sweep's forkserver and workers (:mod:`fmu_ctrl.sweep.tether`,
:mod:`fmu_ctrl.sweep.executor`).  Standard library only, so that the forkserver
can import it first, before anything that takes time.
"""

import ctypes
import os
import signal
import sys
import threading
import time

#: prctl(2) option: the signal this process gets when its parent dies (Linux).
PR_SET_PDEATHSIG = 1


def die_with_parent(parent: int, signum: int = signal.SIGKILL) -> None:
    """Make this process end when `parent`, which must be its parent now, ends.

    On Linux ``prctl(PR_SET_PDEATHSIG, signum)`` (a process that must clean up
    first asks for SIGTERM and handles it), through the C library the
    interpreter is linked with (``CDLL(None)``: ``ctypes.util.find_library``
    would run ``ldconfig`` in a subprocess); elsewhere a thread that watches
    the parent's pid.  Exits at once if `parent` is gone already.
    """
    if sys.platform.startswith("linux"):
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signum, 0, 0, 0)
    else:
        threading.Thread(target=watch_parent, args=(parent,), daemon=True).start()
    if os.getppid() != parent:  # the parent died before the request took effect
        os._exit(1)


def watch_parent(parent: int) -> None:
    """Thread body where there is no PR_SET_PDEATHSIG: exit once the parent is gone."""
    while os.getppid() == parent:
        time.sleep(0.5)
    os._exit(1)


def has_ended(pid: int) -> bool:
    """Whether process `pid` has ended: gone, or a zombie (ended, not yet reaped by its parent).

    A process killed a moment ago is a zombie until its parent waits for it, and
    ``kill(pid, 0)`` still finds it; ``/proc/<pid>/stat`` tells (Linux).
    """
    try:
        with open(f"/proc/{pid}/stat", "rb") as stat:
            return stat.read().rsplit(b")", 1)[1].split()[0] == b"Z"
    except FileNotFoundError:
        return True
    except OSError:  # no procfs
        pass
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    except PermissionError:  # another user's process holds the pid now
        return True
    return False
