"""Compare an older checkout with this one on the paper scenario: prints a table, asserts nothing.

``python benchmarks/before_after.py OLD_DIR [--rounds 2] [--repeat 3]``, where
OLD_DIR holds an older fmu_ctrl package (e.g. ``git archive COMMIT | tar -x -C
OLD_DIR``).  Each round measures the old code, then this one, each in its own
process with the benchmark's functions from this checkout; the table shows
the minimum over all rounds.  The old code must have what these functions
use: ``simulate``, ``ClosedLoop.derivative``, ``open_plant``.
"""

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
FIGURES = (
    ("integration", "continuous: integration alone (s)"),
    ("nfev", "continuous: RHS evaluations"),
    ("per_rhs_us", "continuous: integration per RHS evaluation (us)"),
    ("run", "continuous: the run with rows sampled (s)"),
    ("co_simulation_us", "sampled 5 kHz CS, per control step (us)"),
    ("model_exchange_us", "sampled 5 kHz ME, per control step (us)"),
)


def measure(repeat: int) -> dict[str, float]:
    """The figures for the fmu_ctrl this process imports."""
    import run as bench

    paper = bench.load_scenario(bench.PAPER)
    bench.simulate(bench.with_simulation(paper, stop_time=0.1))  # warm-up
    integration, _, (nfev, _) = bench.repeated(lambda: bench.integrate(paper), repeat)
    run, _, _ = bench.repeated(lambda: bench.run_time(paper), repeat)
    figures = {"integration": integration, "nfev": nfev, "run": run}
    figures["per_rhs_us"] = integration / nfev * 1e6
    for interface in ("co_simulation", "model_exchange"):
        scenario = bench.sampled(paper, interface, 2.0)
        figures[f"{interface}_us"] = bench.per_step(scenario, repeat)[0]
    return figures


def child(code: Path, repeat: int) -> dict[str, float]:
    """Measure in a fresh process with `code` first on the path."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(code), str(HERE)]))
    command = [sys.executable, __file__, "--measure", "--repeat", str(repeat)]
    out = subprocess.run(command, env=env, cwd=code, check=True, capture_output=True, text=True)
    return json.loads(out.stdout.splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("old", nargs="?", type=Path, help="folder with the older fmu_ctrl")
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--measure", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.measure:
        print(json.dumps(measure(args.repeat)))
        return
    if args.old is None:
        parser.error("OLD_DIR is required")
    sides: dict[str, list[dict[str, float]]] = {"before": [], "after": []}
    for _ in range(args.rounds):
        sides["before"].append(child(args.old.resolve(), args.repeat))
        sides["after"].append(child(HERE.parent, args.repeat))
    best = {side: {k: min(r[k] for r in runs) for k, _ in FIGURES} for side, runs in sides.items()}
    print(f"{'figure':50s} {'before':>10s} {'after':>10s} {'ratio':>7s}")
    for key, label in FIGURES:
        before, after = best["before"][key], best["after"][key]
        print(f"{label:50s} {before:10.4g} {after:10.4g} {before / after:6.2f}x")


if __name__ == "__main__":
    main()
