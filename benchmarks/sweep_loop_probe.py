"""Adds each run's own loop time to its journal record, in the workers of ``benchmarks/sweep.py``.

Preloaded by the sweep's forkserver (``fmu_ctrl.sweep.executor.WORKER_PRELOAD``)
when ``FMU_CTRL_SWEEP_PROBE`` is set, so every worker it forks has it: it
wraps ``fmu_ctrl.sweep.worker.result_row`` to add the result's ``wall_time``
(the simulation loop, as ``fmu-ctrl simulate`` reports it) to the row as
``loop_wall_time``, and the loops' ``end_of_run`` (the loop runs inside it)
to add the loop's CPU time (the worker thread's) as ``loop_cpu_time``.  The
worker of either version of fmu-ctrl looks them up at call time, so the same
probe measures this checkout and the baseline.
``runs.csv`` takes named columns only: its bytes do not change.  Imported
without the variable, it does nothing. As a script: ``python
benchmarks/sweep_loop_probe.py runs.jsonl`` prints the mean loop time of a journal.
"""

import os

ENV = "FMU_CTRL_SWEEP_PROBE"
#: The CPU time of the last loop in this process [s], taken by the next row.
LOOP_CPU: list[float] = []


#: The loops' modules that call ``end_of_run`` (the loop runs inside it), in either checkout.
LOOP_MODULES = ("fmu_ctrl.sim.sampled_compiled", "fmu_ctrl.sim.sampled",
                "fmu_ctrl.sim.continuous", "fmu_ctrl.sim.continuous_compiled")  # fmt: skip


def install() -> None:
    """Wrap ``result_row`` and the loops' ``end_of_run`` (once)."""
    import importlib

    from fmu_ctrl.sweep import worker

    result_row = worker.result_row
    if getattr(result_row, "probed", False):
        return

    def row_with_loop_time(result, scenario):
        loop = {"loop_wall_time": result.wall_time}
        if LOOP_CPU:  # the run's loop (a local worker runs one run at a time)
            loop["loop_cpu_time"] = LOOP_CPU.pop()
        return {**result_row(result, scenario), **loop}

    row_with_loop_time.probed = True
    worker.result_row = row_with_loop_time
    for name in LOOP_MODULES:
        try:
            module = importlib.import_module(name)
        except ImportError:
            continue
        if hasattr(module, "end_of_run"):
            module.end_of_run = with_loop_cpu_time(module.end_of_run)


def with_loop_cpu_time(end_of_run):
    """Return `end_of_run` that also notes the thread's CPU time of the loop on its result."""
    import time

    def timed(*args, **kwargs):
        started = time.thread_time()
        try:
            return end_of_run(*args, **kwargs)
        finally:  # the result is copied on its way to the row: noted aside
            LOOP_CPU[:] = [time.thread_time() - started]

    return timed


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
