"""Isolated sweep runs on an FMU file: a kept isolation child against a child per run.

The built-in arm copied to an FMU file (so each run is isolated, as a vendor
FMU's is), the mc240 Monte Carlo's first runs (``benchmarks/sweep.py``:
sampled 1 kHz, deployment layer) shortened to ``--stop`` seconds, run one
after the other in one local sweep worker process (a forkserver child, as
``fmu-ctrl sweep`` starts them), warm (``RunTask.warm``: the worker's kept
child, fmu_ctrl/isolation/kept.py) and cold (a new child per run), in
alternating rounds.  Prints per round the mean wall of a run in the worker
(task to row) and the mean loop time the child reports; asserts nothing.

    python benchmarks/sweep_isolated.py --runs 40 --rounds 3
"""

import argparse
import os
import shutil
import statistics
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import sweep as sweep_benchmark  # noqa: E402  (benchmarks/sweep.py: the mc240 sweep)


def timed_runs(tasks: list) -> tuple[list[float], list[float], list[dict]]:
    """Run `tasks` here in order; return each run's wall, its loop's wall and its row."""
    from fmu_ctrl.sweep.worker import run_task

    walls, loops, rows = [], [], []
    for task in tasks:
        started = time.perf_counter()
        row = run_task(task).row
        walls.append(time.perf_counter() - started)
        loops.append(row.pop("loop_wall_time", float("nan")))
        rows.append({**row, "status": str(row["status"])})
    return walls, loops, rows


def isolated_tasks(folder: Path, runs: int, stop: float) -> list:
    """Return the first `runs` tasks of mc240 on a copy of the built-in arm, isolated."""
    from fmu_ctrl.analysis.scenario_design import builtin_inertia_range
    from fmu_ctrl.builtin.build import builtin_plant_fmu
    from fmu_ctrl.files import file_sha256
    from fmu_ctrl.sweep.file import load_sweep
    from fmu_ctrl.sweep.run import run_tasks

    fmu = Path(shutil.copy(builtin_plant_fmu(), folder / "arm.fmu"))
    sweep = load_sweep(sweep_benchmark.sweep_file("mc240", folder))
    sha = file_sha256(fmu)
    tasks = []
    for task in run_tasks(sweep, set(), True, 60.0)[:runs]:
        document = {**task.document, "plant": {**task.document["plant"], "fmu": str(fmu)}}
        document["simulation"] = {**document["simulation"], "stop_time": stop}
        # An FMU file's inertia range is not known: the built-in arm's, as the gain guard needs.
        inertia = builtin_inertia_range(document["plant"]["parameters"])
        document["design"] = {"inertia_range": list(inertia)}
        tasks.append(replace(task, document=document, fmu_sha256=sha))
    return tasks


def in_worker(tasks: list, temp_root: Path) -> tuple[list[float], list[float], list[dict]]:
    """Return :func:`timed_runs` of `tasks` in a new local sweep worker process."""
    from fmu_ctrl.sweep.executor import tether_to_parent, worker_context

    with ProcessPoolExecutor(1, mp_context=worker_context(), initializer=tether_to_parent,
                             initargs=(os.getpid(), str(temp_root))) as pool:  # fmt: skip
        return pool.submit(timed_runs, tasks).result()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=40)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--stop", type=float, default=1.0, help="stop time of each run [s]")
    args = parser.parse_args()
    # The loop time in each row (sweep_loop_probe.py), in the forkserver too (its path).
    here = str(Path(__file__).resolve().parent)
    os.environ["FMU_CTRL_SWEEP_PROBE"] = "1"
    os.environ["PYTHONPATH"] = os.pathsep.join(filter(None, [here, os.environ.get("PYTHONPATH")]))
    from fmu_ctrl.sweep import executor

    executor.WORKER_PRELOAD.append(sweep_benchmark.PROBE)
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        tasks = isolated_tasks(folder, args.runs, args.stop)
        rows = {}
        for r in range(args.rounds):
            for warm in (True, False) if r % 2 == 0 else (False, True):
                (folder / f"{r}{warm}").mkdir()
                batch = [replace(task, warm=warm) for task in tasks]
                walls, loops, rows[warm] = in_worker(batch, folder / f"{r}{warm}")
                wall, loop = statistics.mean(walls[1:]), statistics.mean(loops[1:])
                print(f"round {r}: {'warm' if warm else 'cold'}  {len(walls)} runs  first "
                      f"{walls[0] * 1e3:6.1f} ms, then a run {wall * 1e3:6.1f} ms, its loop "
                      f"{loop * 1e3:6.1f} ms, outside the loop {(wall - loop) * 1e3:+6.1f} ms  "
                      f"load {os.getloadavg()[0]:.1f}", flush=True)  # fmt: skip
        statuses = ", ".join(sorted({row["status"] for row in rows[True]}))
        print(f"  rows identical warm and cold: {rows[True] == rows[False]} ({statuses})")


if __name__ == "__main__":
    main()
