"""Flush what native code printed before a process ends without Python's teardown.

A forked process that leaves through ``os._exit`` skips the C library's
``exit`` processing, so text an FMU wrote with ``printf`` into a buffered
stream would be lost.  Standard library only (ctypes).
"""

import ctypes
import sys


def flush_c_streams() -> None:
    """Flush Python's and the C library's stdio buffers (what an FMU printed)."""
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError, AttributeError):  # closed, by the FMU or by Python
            pass
    try:
        ctypes.CDLL(None).fflush(None)
    except (OSError, AttributeError):  # no such symbol here (Windows): spawned children exit
        pass
