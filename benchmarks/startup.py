"""What a user waits for: whole ``fmu-ctrl`` processes, timed from outside.

Run from the repository root: ``python benchmarks/startup.py [--rounds N] [--before DIR]``.
Prints figures, asserts nothing.

Per round, each command once (alternating, so a machine slowing down for a while
slows all of them): ``fmu-ctrl --help``, ``fmu-ctrl validate scenarios/paper.json``
and ``fmu-ctrl simulate scenarios/paper.json --quiet --out TMP`` (figures
included).  For ``simulate`` it also prints the wall time minus the run's own wall
time (summary.json ``timing.wall_time_s``): start-up, summary and figures.  With
``--before DIR`` (a checkout of an older commit, e.g. from ``git archive``) the
same commands run from that tree too, in the same rounds.  Minimum over rounds.
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PAPER = ROOT / "scenarios" / "paper.json"


def timed(tree: Path, *args: str) -> float:
    """Wall seconds of ``python -m fmu_ctrl ARGS`` with `tree` first on the path."""
    env = {**os.environ, "PYTHONPATH": str(tree)}
    start = time.perf_counter()
    command = [sys.executable, "-m", "fmu_ctrl", *args]
    proc = subprocess.run(command, env=env, cwd=tree, stdout=subprocess.DEVNULL,
                          stderr=subprocess.PIPE, check=False)  # fmt: skip
    wall = time.perf_counter() - start
    if proc.returncode not in (0, 2) or b"Traceback" in proc.stderr:  # --help exits 0
        sys.exit(f"{tree}: fmu-ctrl {' '.join(args)} failed:\n{proc.stderr.decode()}")
    return wall


def simulate_times(tree: Path) -> tuple[float, float]:
    """Whole-process wall of the paper run, and that minus the run's own wall time."""
    with tempfile.TemporaryDirectory() as scratch:
        out = Path(scratch) / "paper"  # a new folder, as a first run would write
        wall = timed(tree, "simulate", str(PAPER), "--quiet", "--out", str(out))
        summary = json.loads((out / "summary.json").read_text())
    return wall, wall - summary["timing"]["wall_time_s"]


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--before", type=Path, help="an older checkout to compare with")
    args = parser.parse_args(argv)
    trees = {"now": ROOT} | ({"before": args.before.resolve()} if args.before else {})
    figures: dict[tuple[str, str], list[float]] = {}
    for _ in range(args.rounds):
        for label, tree in trees.items():
            figures.setdefault((label, "--help"), []).append(timed(tree, "--help"))
            figures.setdefault((label, "validate"), []).append(timed(tree, "validate", str(PAPER)))
            wall, rest = simulate_times(tree)
            figures.setdefault((label, "simulate"), []).append(wall)
            figures.setdefault((label, "simulate - run"), []).append(rest)
    print(f"{args.rounds} alternating rounds, load average {os.getloadavg()[0]:.1f}, "
          f"{os.cpu_count()} cores; minimum (median) wall seconds")  # fmt: skip
    for (label, command), values in figures.items():
        values.sort()
        print(f"  {label:6s} {command:15s} {values[0]:7.2f}  ({values[len(values) // 2]:.2f})")


if __name__ == "__main__":
    main()
