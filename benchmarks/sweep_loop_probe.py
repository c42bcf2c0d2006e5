"""Adds each run's own loop time to its journal record, in the workers of ``benchmarks/sweep.py``.

Preloaded by the sweep's forkserver (``fmu_ctrl.sweep.executor.WORKER_PRELOAD``)
when ``FMU_CTRL_SWEEP_PROBE`` is set, so every worker it forks has it: it
wraps ``fmu_ctrl.sweep.worker.result_row`` to add the result's ``wall_time``
(the simulation loop, as ``fmu-ctrl simulate`` reports it) to the row as
``loop_wall_time``.  The worker of either version of fmu-ctrl looks it up at
call time, so the same probe measures this checkout and the baseline.
``runs.csv`` takes named columns only: its bytes do not change.  Imported
without the variable, it does nothing. As a script: ``python
benchmarks/sweep_loop_probe.py runs.jsonl`` prints the mean loop time of a journal.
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


def main() -> None:
    """Print the mean loop time of the runs in a journal a probed sweep wrote (``runs.jsonl``)."""
    import json
    import statistics
    import sys

    records = [json.loads(line) for line in open(sys.argv[1], encoding="utf-8") if line.strip()]
    loops = [r["loop_wall_time"] for r in records if "loop_wall_time" in r]
    mean = f"{statistics.mean(loops) * 1e3:.1f} ms" if loops else "none"
    print(f"{len(loops)} of {len(records)} runs with a loop time; mean {mean}")


if __name__ == "__main__":
    main()
