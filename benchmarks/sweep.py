"""Throughput and per-run overhead of ``fmu-ctrl sweep``, this checkout against a baseline one.

For each round, each checkout (this one, and ``--baseline`` if given: a
worktree of another commit, e.g. the merge base) and each worker count, one
whole sweep runs in a fresh process of its own (``--driver``: the checkout's
fmu_ctrl first on ``sys.path``), timed from ``run_sweep`` to the last output
written (worker start, every run, journal, ``runs.csv``, ``sweep.json``,
figures).  Rounds alternate the order of the checkouts, so a machine slowing
down for a while does not favour one.  Prints figures; asserts nothing.

Figures per sweep (W its wall time, n its runs, w its worker processes):

- runs/s = n / W, and the parallel efficiency W(1) / (2 W(2)) of the same
  checkout in the same round;
- **per-run overhead = W·w/n − mean in-loop time**: what a run costs on one
  core beyond its own loop, everything outside the loop amortized over the
  runs.  The in-loop time is each run's ``wall_time`` (the simulation loop, as
  ``fmu-ctrl simulate`` reports it), measured inside the sweep's own workers
  by ``benchmarks/sweep_loop_probe.py`` (for both checkouts);
- in the worker: the mean wall of a run from its task to its row, less the loop;
- CPU: the CPU time of the sweep's own processes (client, forkserver and
  workers) per run, less the loop's own CPU time (the probe's): the overhead
  without the other sessions' share of the cores, and of it the client's
  (all, and until the last row) and the forkserver's own (its imports);
- first row: from ``run_sweep`` to the first row (the forkserver's imports,
  the first worker's start and first run); outputs: ``runs.csv``, the figures
  and ``sweep.json``;
- whether ``runs.csv`` is byte-identical across checkouts and rounds.

Sweeps: ``mc240`` (default), a fixed Monte Carlo of 240 sampled 5 s runs at
1 kHz on the built-in arm with the deployment layer (``scenarios/deployed.json``;
κ drawn definite of either sign, ±30 % on the initial angles, seed 25), and
``a``, ``scenarios/sweeps/a_kappa_period.json`` as the file gives it (72 runs).

    git worktree add --detach /tmp/base $(git merge-base HEAD main)
    python benchmarks/sweep.py --baseline /tmp/base --rounds 3 [--sweep a --workers 2] [--cold]
    python benchmarks/sweep.py --baseline /tmp/base --sweep a --workers 2 --stop-time 20

``--cold`` adds this checkout with every run loading its FMU afresh
(``run_sweep(..., warm=False)``) as a third variant: the warm workers alone.
"""

import argparse
import hashlib
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SWEEP_A = ROOT / "scenarios" / "sweeps" / "a_kappa_period.json"
PROBE = "sweep_loop_probe"  # benchmarks/sweep_loop_probe.py
MC240 = {
    "name": "mc240",
    "base": str(ROOT / "scenarios" / "deployed.json"),
    "set": {"simulation.stop_time": 5.0},
    "axes": [
        {"path": "plant.kappa", "name": "kappa",
         "random_kappa": {"definite": "either", "eigenvalues": [0.5, 2.0], "skew": 0.3}},
        {"path": "plant.parameters.q0[1]", "name": "q0_1", "relative": 0.3},
        {"path": "plant.parameters.q0[2]", "name": "q0_2", "relative": 0.3},
    ],
    "sampling": "monte_carlo",
    "samples": 240,
    "seed": 25,
    "tracking_tolerance": 0.1,
}  # fmt: skip


def sweep_file(name: str, folder: Path, stop_time: float | None = None) -> Path:
    """Write the sweep `name` (``mc240`` or ``a``) into `folder`; return its path.

    `stop_time`: every run's ``simulation.stop_time`` instead (the sweep's ``set``).
    """
    if name == "a":
        document = json.loads(SWEEP_A.read_text())
        document["base"] = str(SWEEP_A.parent / document["base"])
    else:
        document = json.loads(json.dumps(MC240))
    if stop_time is not None and isinstance(document["set"].get("simulation"), dict):
        document["set"]["simulation"]["stop_time"] = stop_time  # sweep (a) sets the block
    elif stop_time is not None:
        document["set"]["simulation.stop_time"] = stop_time
    path = folder / f"{name}.json"
    path.write_text(json.dumps(document))
    return path


def drive(path: Path, workers: int, out: Path, limit: int | None, cold: bool) -> dict:
    """Run one whole sweep here (the checkout on ``sys.path``) and return its figures.

    `cold`: every run loads its FMU afresh (``run_sweep(..., warm=False)``, this checkout).
    """
    from fmu_ctrl.sweep import executor
    from fmu_ctrl.sweep import run as sweep_run
    from fmu_ctrl.sweep.file import load_sweep

    executor.WORKER_PRELOAD.append(PROBE)  # before the forkserver starts
    sweep = load_sweep(path)
    if limit is not None:
        from dataclasses import replace

        sweep = replace(sweep, runs=sweep.runs[:limit])
    arrivals = noting_arrivals(sweep_run)
    options = {"warm": False} if cold else {}
    cpu, started = os.times(), time.perf_counter()
    records, progress = sweep_run.run_sweep(sweep, out, executor.LocalExecutor(workers),
                                            quiet=True, **options)  # fmt: skip
    ran, running = time.perf_counter(), cpu_since(cpu)
    sweep_run.write_sweep_outputs(records, sweep, progress, out, {"kind": "benchmark"})
    wall, parent = time.perf_counter() - started, cpu_since(cpu)
    server, workers_cpu = forkserver_cpu()
    return {
        "wall": wall, "runs": len(records), "workers": workers,
        "loop": mean_of(records, "loop_wall_time"), "loop_cpu": mean_of(records, "loop_cpu_time"),
        "in_worker": statistics.mean(progress.run_wall_times),
        "first_row": arrivals[0] - started, "outputs": wall - (ran - started),
        "parent_cpu": parent, "parent_cpu_runs": running, "server_cpu": server,
        "worker_cpu": None if server is None else server + workers_cpu,
        "csv": hashlib.sha256((out / "runs.csv").read_bytes()).hexdigest()[:16],
        "statuses": sorted({str(r["status"]) for r in records.values()}),
    }  # fmt: skip


def noting_arrivals(sweep_run) -> list[float]:
    """Note the time each row reaches the client (``keep_outcome``, in either checkout)."""
    arrivals: list[float] = []
    keep = sweep_run.keep_outcome

    def noted(*args, **kwargs):
        arrivals.append(time.perf_counter())
        return keep(*args, **kwargs)

    sweep_run.keep_outcome = noted
    return arrivals


def mean_of(records: dict, key: str) -> float | None:
    """Return the mean of a probed figure over the runs (None unless every run has it)."""
    values = [r[key] for r in records.values() if key in r]
    return statistics.mean(values) if values and len(values) == len(records) else None


def cpu_since(before: os.times_result) -> float:
    """Return this process's CPU time (user and system) since `before` [s]."""
    now = os.times()
    return now.user - before.user + now.system - before.system


def forkserver_cpu() -> tuple[float, float] | tuple[None, None]:
    """Return the CPU time of the forkserver and of the workers it reaped [s] (Linux /proc).

    The workers have ended (the sweep's executor stops them); the server
    reaps each when it ends, which adds its time to the server's children's.
    The server's own time is its preload's imports.
    """
    from multiprocessing import forkserver

    pid = getattr(forkserver._forkserver, "_forkserver_pid", None)  # noqa: SLF001
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rpartition(")")[2].split()
    except (OSError, TypeError):
        return None, None
    ticks = os.sysconf("SC_CLK_TCK")
    own, children = (sum(int(v) for v in fields[i : i + 2]) / ticks for i in (11, 13))
    return own, children  # utime + stime, cutime + cstime


def run_driver(checkout: Path, path: Path, workers: int, out: Path, limit: int | None,
               cold: bool = False) -> dict:  # fmt: skip
    """Run :func:`drive` in a fresh process on `checkout`'s fmu_ctrl; return its figures."""
    # The forkserver ignores the client's sys.path (Python 3.11): the probe's folder goes
    # on PYTHONPATH too, after the checkout.
    path_list = os.pathsep.join([str(checkout), str(Path(__file__).resolve().parent)])
    env = {**os.environ, "PYTHONPATH": path_list, "FMU_CTRL_SWEEP_PROBE": "1"}
    command = [sys.executable, __file__, "--driver", str(path), "--workers", str(workers),
               "--out", str(out)] + (["--limit", str(limit)] if limit else [])  # fmt: skip
    command += ["--cold"] if cold else []
    # Not from a checkout's folder: the forkserver's `python -c` puts its working folder first.
    done = subprocess.run(command, env=env, capture_output=True, text=True, check=False,
                          cwd=out.parent)  # fmt: skip
    if done.returncode != 0:
        raise SystemExit(f"driver on {checkout} failed:\n{done.stderr[-3000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def overhead_ms(figures: dict) -> float | None:
    """Return W·w/n − mean in-loop time [ms]."""
    if figures["loop"] is None:
        return None
    return (figures["wall"] * figures["workers"] / figures["runs"] - figures["loop"]) * 1e3


def cpu_overhead_ms(figures: dict) -> float | None:
    """Return the CPU time of the whole sweep per run less the loop's own CPU time [ms].

    The sweep's processes only (client, forkserver, workers): what the other
    sessions on the machine take is not in it, unlike W.
    """
    if figures.get("worker_cpu") is None or figures.get("loop_cpu") is None:
        return None
    total = figures["parent_cpu"] + figures["worker_cpu"]
    return (total / figures["runs"] - figures["loop_cpu"]) * 1e3


def line(label: str, f: dict) -> str:
    """Return one sweep's figures as a line."""
    over = overhead_ms(f)
    inside = (f["in_worker"] - f["loop"]) * 1e3 if f["loop"] is not None else float("nan")
    nan = float("nan")
    cpu = cpu_overhead_ms(f)
    client, client_runs = (f[k] / f["runs"] * 1e3 for k in ("parent_cpu", "parent_cpu_runs"))
    server = f["server_cpu"] / f["runs"] * 1e3 if f.get("server_cpu") is not None else nan
    return (f"  {label:28s} W {f['wall']:7.2f} s  {f['runs'] / f['wall']:6.2f} runs/s  "
            f"loop {f['loop'] * 1e3 if f['loop'] else nan:7.1f} ms  overhead "
            f"{over if over is not None else nan:+7.1f} ms/run (in the worker "
            f"{inside:+6.1f}; CPU {cpu if cpu is not None else nan:+6.1f}, of it the client "
            f"{client:4.1f}, {client_runs:4.1f} until the last row, the forkserver {server:4.1f})  "
            f"first row {f['first_row']:5.2f} s  "
            f"outputs {f['outputs']:4.2f} s  csv {f['csv']}  "
            f"{','.join(f['statuses'])}")  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sweep", choices=("mc240", "a"), default="mc240")
    parser.add_argument("--baseline", type=Path, help="a checkout of another commit")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--limit", type=int, help="only the first runs of the sweep")
    parser.add_argument("--stop-time", type=float, help="every run's stop time instead [s]")
    parser.add_argument(
        "--cold",
        action="store_true",
        help="also this checkout with warm=False (every run loads its FMU)",
    )
    parser.add_argument("--driver", type=Path, help=argparse.SUPPRESS)
    parser.add_argument("--out", type=Path, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.driver is not None:
        print(json.dumps(drive(args.driver, args.workers[0], args.out, args.limit, args.cold)))
        return
    checkouts = {"this": ROOT} | ({"this-cold": ROOT} if args.cold else {})
    checkouts |= {"baseline": args.baseline} if args.baseline else {}
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        path = sweep_file(args.sweep, folder, args.stop_time)
        for name, checkout in checkouts.items():  # builds and caches, untimed
            run_driver(checkout, path, 1, folder / f"warmup-{name}", 2, name == "this-cold")
        results: dict[tuple[str, int], list[dict]] = {}
        for r in range(args.rounds):
            order = list(checkouts) if r % 2 == 0 else list(reversed(checkouts))
            for name in order:
                for w in args.workers:
                    out = folder / f"{r}-{name}-{w}"
                    f = run_driver(checkouts[name], path, w, out, args.limit, name == "this-cold")
                    results.setdefault((name, w), []).append(f)
                    print(f"round {r}:{line(f'{name}, {w} worker(s)', f)[1:]}  load "
                          f"{os.getloadavg()[0]:.1f}", flush=True)  # fmt: skip
    report(results, checkouts, args)


def report(results: dict, checkouts: dict, args: argparse.Namespace) -> None:
    """Print the medians over rounds and, per round, the ratios baseline / this."""
    load = os.getloadavg()
    print(f"sweep {args.sweep}, {args.rounds} rounds, load average {load[0]:.1f} "
          f"{load[1]:.1f} {load[2]:.1f} at the end")  # fmt: skip
    for (name, w), runs in results.items():
        wall = statistics.median(f["wall"] for f in runs)
        over = statistics.median(overhead_ms(f) for f in runs)
        cpus = [c for c in map(cpu_overhead_ms, runs) if c is not None]
        cpu = f", CPU {statistics.median(cpus):+.1f}" if cpus else ""
        print(f"  {name}, {w} worker(s): median W {wall:.2f} s, median overhead {over:+.1f} "
              f"ms/run{cpu}")  # fmt: skip
    for name in checkouts:
        if 1 in args.workers and 2 in args.workers:
            eff = [a["wall"] / (2 * b["wall"]) for a, b in
                   zip(results[(name, 1)], results[(name, 2)], strict=True)]  # fmt: skip
            print(f"  parallel efficiency, {name}: " + ", ".join(f"{e:.0%}" for e in eff))
    hashes = {f["csv"] for runs in results.values() for f in runs}
    print(f"  runs.csv identical across checkouts and rounds: {len(hashes) == 1}")
    for other in (name for name in checkouts if name != "this"):
        for w in args.workers:
            ratios = [b["wall"] / t["wall"] for t, b in
                      zip(results[("this", w)], results[(other, w)], strict=True)]  # fmt: skip
            print(
                f"  W {other} / this, {w} worker(s), per round: "
                + ", ".join(f"{x:.2f}" for x in ratios)
            )


if __name__ == "__main__":
    main()
