"""Throughput of ``fmu-ctrl sweep``: runs per second with 1 and 2 local workers and a
Dask LocalCluster (2 worker processes), the parallel efficiency, and the sweep
machinery's overhead per run against the runs' own wall time in a plain simulate.

The runs are sweep (a) (``scenarios/sweeps/a_kappa_period.json``) as the file
gives them (20 s sampled runs), every ``--stride``-th run (default 5: 15 of
the 72, every controller, period and sign of kappa among them), so a round
takes minutes rather than an hour. Rounds alternate the order of the
variants, so a machine slowing down for a while does not favour one.
Prints figures; asserts nothing.

Overhead, as ``docs/sweeps.md`` defines it: with one local worker,

    overhead = (W / n - w) / w

where W is the wall time of the whole ``run_sweep`` + outputs (worker start,
every run, journal, ``runs.csv``, ``sweep.json``, figures), n the number of
runs and w the mean of the runs' own wall time as ``fmu-ctrl simulate``
reports it (``timing.wall_time_s``: the simulation loop), the runs simulated
one after the other in this process, next to W in the same round (the plain
runs are a variant in the alternation), so a round's ratio compares like
loads. One worker, so that W x workers / n is the cost of a run on one
core and the figure does not depend on how busy the second core is. Each
round prints its own overhead (the throughput figures are the best round).
The per-run part alone (a run's wall inside its worker,
from the task's scenario document to its row, against w) is printed too.

    python benchmarks/sweep.py [--stride 5] [--rounds 2] [--stop-time 20]
"""

import argparse
import json
import os
import statistics
import tempfile
import time
from dataclasses import replace
from pathlib import Path

from fmu_ctrl.scenario.scenario import scenario_from_document
from fmu_ctrl.sim.master import simulate
from fmu_ctrl.sweep.dask_cluster import DaskExecutor
from fmu_ctrl.sweep.executor import LocalExecutor
from fmu_ctrl.sweep.file import load_sweep
from fmu_ctrl.sweep.run import run_sweep, write_sweep_outputs

PLAIN = "plain simulate (the runs' own wall)"
ONE, DASK = "1 worker", "Dask LocalCluster (2 processes)"
ROOT = Path(__file__).resolve().parent.parent
SWEEP_A = ROOT / "scenarios" / "sweeps" / "a_kappa_period.json"


def benchmark_sweep(folder: Path, stop_time: float | None, stride: int):
    """Sweep (a), every `stride`-th run, with its stop time or `stop_time` [s]."""
    document = json.loads(SWEEP_A.read_text())
    document["base"] = str(SWEEP_A.parent / document["base"])
    if stop_time is not None:
        document["set"]["simulation"]["stop_time"] = stop_time
    path = folder / "a_benchmark.json"
    path.write_text(json.dumps(document))
    sweep = load_sweep(path)
    return replace(sweep, runs=sweep.runs[::stride])


def timed_sweep(sweep, folder: Path, executor) -> tuple[float, float]:
    """Return the wall time of one whole sweep (outputs included) and its mean run wall."""
    started = time.perf_counter()
    records, progress = run_sweep(sweep, folder, executor, quiet=True)
    write_sweep_outputs(records, sweep, progress, folder, {"kind": "benchmark"})
    return time.perf_counter() - started, statistics.mean(progress.run_wall_times)


def plain_walls(sweep) -> list[float]:
    """Return each run's own wall time in a plain simulate (as it reports it)."""
    walls = []
    for run in sweep.runs:
        scenario = scenario_from_document(run.document, Path("run.json"), "run")
        walls.append(simulate(scenario).wall_time)
    return walls


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--stride", type=int, default=5, help="every k-th run of sweep (a)")
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--stop-time", type=float, default=None, help="default: the file's")
    args = parser.parse_args()
    from distributed import LocalCluster

    with (
        tempfile.TemporaryDirectory() as tmp,
        LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
    ):
        folder = Path(tmp)
        sweep = benchmark_sweep(folder, args.stop_time, args.stride)
        n = len(sweep.runs)
        dask = DaskExecutor(cluster.scheduler_address)
        variants = {
            ONE: lambda: LocalExecutor(1),
            "2 workers": lambda: LocalExecutor(2),
            DASK: lambda: dask,
        }
        walls: dict[str, list[float]] = {name: [] for name in (PLAIN, *variants)}
        run_walls: list[float] = []
        for r in range(args.rounds):
            order = [PLAIN, *variants]
            for name in order if r % 2 == 0 else reversed(order):
                if name == PLAIN:
                    walls[PLAIN].append(sum(plain_walls(sweep)))
                else:
                    out = folder / f"{r}-{name[:1]}"
                    wall, run_wall = timed_sweep(sweep, out, variants[name]())
                    walls[name].append(wall)
                    run_walls += [run_wall] if name == ONE else []
                # As it goes: a round cut short on a loaded machine still says something.
                print(f"round {r}: {name}: {walls[name][-1]:.1f} s, load "
                      f"{os.getloadavg()[0]:.1f}", flush=True)  # fmt: skip
        dask.close()
    report(sweep, n, walls, run_walls, args)


def report(sweep, n, walls, run_walls, args) -> None:
    """Print the figures: throughput from the best round, overheads per round (same round)."""
    stop = sweep.runs[0].document["simulation"]["stop_time"]
    print(f"sweep (a), every {args.stride}th run: {n} runs of stop time {stop:g} s, "
          f"{args.rounds} rounds, load average {os.getloadavg()[0]:.1f} at the end")  # fmt: skip
    best = {name: min(v) for name, v in walls.items()}
    for name, wall in best.items():
        print(f"  {name:40s} {wall:8.2f} s   {n / wall:7.3f} runs/s   rounds: "
              + ", ".join(f"{w:.1f}" for w in walls[name]))  # fmt: skip
    one = best[ONE]
    for name in ("2 workers", DASK):
        print(f"  parallel efficiency {name:27s} {one / best[name] / 2:6.1%}  (speed-up / 2)")
    for r, (sweep_wall, plain_total, inside) in enumerate(
        zip(walls[ONE], walls[PLAIN], run_walls, strict=True)
    ):
        w = plain_total / n
        overhead = sweep_wall / n - w
        print(f"  round {r}: overhead per run, 1 worker, whole sweep {overhead / w:+.1%} "
              f"({overhead * 1000:+.0f} ms of {w:.2f} s); in the run itself "
              f"(document to row) {(inside - w) / w:+.1%}")  # fmt: skip


if __name__ == "__main__":
    main()
