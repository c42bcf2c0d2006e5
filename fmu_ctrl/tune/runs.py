"""Run groups of scenario runs on the sweep's workers and return their rows, group by group.

A trial is a group: the study's scenarios with the trial's gains.  Every run
of a batch of trials goes to the executor at once (local worker processes or
a Dask cluster, :mod:`fmu_ctrl.sweep.executor`), each run the sweep's
:func:`~fmu_ctrl.sweep.worker.run_task` (same validation, isolation, limits
and row); rows come back in any order and are put back in scenario order, so
the result does not depend on which worker finished first.
"""

from collections.abc import Sequence
from dataclasses import replace
from typing import Any

from fmu_ctrl.exceptions import SimulationError
from fmu_ctrl.sweep.file import Sweep
from fmu_ctrl.sweep.run import run_tasks
from fmu_ctrl.sweep.worker import UNFINISHED


def group_rows(
    groups: Sequence[tuple[str, Sweep]],
    executor: Any,
    isolate: bool | None,
    timeout: float,
) -> dict[str, list[dict[str, Any]]]:
    """Return each group's rows in its sweep's run order.

    Parameters
    ----------
    groups : sequence of (key, Sweep)
        A key naming the group (``trial-12``, ``default-held_out``) and its runs.
    executor : LocalExecutor or DaskExecutor
    isolate : bool or None
        As ``fmu-ctrl sweep --isolate``; None: FMU files isolated.
    timeout : float
        Watchdog of an isolated run [s].

    Returns
    -------
    dict of str to list of dict
        Per key, one row per run: ``status``, ``tracks``, ``time_to_track``, ``iae``,
        ``max_abs_u``, ... (:func:`fmu_ctrl.sweep.worker.result_row`).

    Raises
    ------
    KeyboardInterrupt
        On Ctrl-C (or a run the worker reports interrupted), after cancelling the rest.
    SimulationError
        A Dask cluster that lost its workers (or went quiet) with runs left.
    """
    tasks, place = [], {}
    for key, sweep in groups:
        for index, task in enumerate(run_tasks(sweep, set(), isolate, timeout)):
            # One id per run of the batch (two trials may share gains, hence run ids).
            unique = replace(task, run_id=f"{key}-{index:03d}-{task.run_id}", keep_result=False)
            tasks.append(unique)
            place[unique.run_id] = (key, index)
    rows: dict[str, list[Any]] = {key: [None] * len(sweep.runs) for key, sweep in groups}
    try:
        for outcome in executor.outcomes(tasks):
            if outcome.row["status"] in UNFINISHED:
                raise KeyboardInterrupt
            key, index = place[outcome.run_id]
            rows[key][index] = outcome.row
        if getattr(executor, "stopped", None) is not None:  # a Dask cluster lost its workers
            raise SimulationError(executor.stopped)
    except KeyboardInterrupt:
        executor.cancel()
        raise
    return rows
