"""Adds each run's own loop time to its journal record, in the workers of ``benchmarks/sweep.py``.

Preloaded by the sweep's forkserver (``fmu_ctrl.sweep.executor.WORKER_PRELOAD``)
when ``FMU_CTRL_SWEEP_PROBE`` is set, so every worker it forks has it: it
wraps ``fmu_ctrl.sweep.worker.result_row`` to add the result's ``wall_time``
(the simulation loop, as ``fmu-ctrl simulate`` reports it) to the row as
``loop_wall_time``.  The worker of either version of fmu-ctrl looks it up at
call time, so the same probe measures this checkout and the baseline.
``runs.csv`` takes named columns only: its bytes do not change.  Imported
without the variable, it does nothing.
"""

import os

ENV = "FMU_CTRL_SWEEP_PROBE"


def install() -> None:
    """Wrap ``result_row`` (once)."""
    from fmu_ctrl.sweep import worker

    result_row = worker.result_row
    if getattr(result_row, "probed", False):
        return

    def row_with_loop_time(result, scenario):
        return {**result_row(result, scenario), "loop_wall_time": result.wall_time}

    row_with_loop_time.probed = True
    worker.result_row = row_with_loop_time


if os.environ.get(ENV):
    install()
