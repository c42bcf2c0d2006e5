"""Runs one after the other in one sweep worker process, and the isolation children it started.

:func:`tasks_in_order` runs in a local sweep worker (a forkserver child, as
``fmu-ctrl sweep`` starts them: single-threaded, no FMU loaded), so the kept
isolation children (:mod:`fmu_ctrl.isolation.kept`) are forked as in a sweep.
"""

import os
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from fmu_ctrl.isolation.kept import process_children
from fmu_ctrl.sweep.executor import tether_to_parent, worker_context
from fmu_ctrl.sweep.worker import RunTask, run_task


def tasks_in_order(tasks: list[RunTask]) -> tuple[list[dict], int]:
    """Run `tasks` here in order; return their rows and how many isolation children started."""
    rows = [run_task(task).row for task in tasks]
    return rows, process_children().started


def in_one_worker(tasks: list[RunTask], temp_root: Path) -> tuple[list[dict], int]:
    """Return :func:`tasks_in_order` of `tasks`, run in a new local sweep worker process."""
    with ProcessPoolExecutor(1, mp_context=worker_context(), initializer=tether_to_parent,
                             initargs=(os.getpid(), str(temp_root))) as pool:  # fmt: skip
        return pool.submit(tasks_in_order, tasks).result()
