"""What `simulate` cannot go below with these libraries on this machine: prints figures.

Run from the repository root: ``python benchmarks/startup_floor.py [--rounds N]``.
Asserts nothing.

``fmu-ctrl simulate scenarios/paper.json`` minus its run is, at best, an
interpreter start, then two things at once on the two cores (this process
importing what the run needs: numpy, jsonschema, fmpy, scipy.integrate; the
figure worker importing matplotlib), then the seven figures drawn by two
processes.  Each is measured here without any of the project's own start-up
work (no scenario read, no FMU loaded):

- ``python -c pass``: an interpreter start;
- ``run imports``, ``figure imports``: each set of imports in a fresh
  interpreter alone, and ``both at once``: the two started together, wall
  until both are done;
- ``draw 7 on 2``: a warm worker (matplotlib loaded, every figure rehearsed)
  drawing and writing the paper run's seven PNG files the way the figure
  worker does (:func:`fmu_ctrl.outputs.figure_process.render`: this process and one
  forked helper sharing a queue).

``floor`` = interpreter start + both at once + draw 7 on 2, next to the
measured ``simulate - run`` (as in ``benchmarks/startup.py``) of the same
rounds.  Minimum (median) over alternating rounds.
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
RUN_IMPORTS = "import numpy, jsonschema, fmpy, scipy.integrate"
FIGURE_IMPORTS = "import matplotlib.figure, matplotlib.backends.backend_agg"
#: Rehearse, then time the worker's render of the run in RESULTS into a scratch folder.
DRAW = """
import os, sys, tempfile, time
from pathlib import Path
sys.path.insert(0, {benchmarks!r})
from figures import read_results
from fmu_ctrl.outputs import plots
from fmu_ctrl.outputs.figure_process import render
data = read_results(Path({results!r}))
sheet, labels = plots.Sheet(), plots.RunLabels("paper")
plots.rehearse(sheet, list(data.dtype.names), float(data["time"][-1]), labels, ("png",), 110.0,
               lambda: False)
files = plots.figure_files(data, labels, [], sheet=sheet)
with tempfile.TemporaryDirectory() as folder:
    start = time.perf_counter()
    render(files, Path(folder))
    os.write(2, repr(time.perf_counter() - start).encode())
"""


def wall(*commands: list[str]) -> float:
    """Wall seconds until every command, all started at once, has ended."""
    start = time.perf_counter()
    procs = [subprocess.Popen(c, stdout=subprocess.DEVNULL, cwd=ROOT) for c in commands]
    if any(p.wait() != 0 for p in procs):
        sys.exit(f"failed: {commands}")
    return time.perf_counter() - start


def draw_seconds(results: Path) -> float:
    """Seconds a warm worker takes to write the run's figures (itself and one helper)."""
    code = DRAW.format(benchmarks=str(ROOT / "benchmarks"), results=str(results))
    proc = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                          check=True)  # fmt: skip
    return float(proc.stderr.decode())


def simulate_minus_run(out: Path) -> float:
    """Whole-process wall of the paper run minus its own run time (summary ``timing``)."""
    command = [sys.executable, "-m", "fmu_ctrl", "simulate", str(PAPER), "--quiet", "--out",
               str(out)]  # fmt: skip
    whole = wall(command)
    return whole - json.loads((out / "summary.json").read_text())["timing"]["wall_time_s"]


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args(argv)
    python = [sys.executable, "-c"]
    figures: dict[str, list[float]] = {}
    with tempfile.TemporaryDirectory() as scratch:
        for k in range(args.rounds):
            out = Path(scratch) / f"paper{k}"
            measured = {
                "python -c pass": wall([*python, "pass"]),
                "run imports": wall([*python, RUN_IMPORTS]),
                "figure imports": wall([*python, FIGURE_IMPORTS]),
                "both at once": wall([*python, RUN_IMPORTS], [*python, FIGURE_IMPORTS]),
                "simulate - run": simulate_minus_run(out),
            }
            measured["draw 7 on 2"] = draw_seconds(out)
            measured["floor"] = sum(measured[k] for k in ("python -c pass", "both at once",
                                                          "draw 7 on 2"))  # fmt: skip
            for name, value in measured.items():
                figures.setdefault(name, []).append(value)
    print(f"{args.rounds} alternating rounds, load average {os.getloadavg()[0]:.1f}, "
          f"{os.cpu_count()} cores; minimum (median) wall seconds")  # fmt: skip
    for name, values in figures.items():
        values.sort()
        print(f"  {name:15s} {values[0]:6.2f}  ({values[len(values) // 2]:.2f})")


if __name__ == "__main__":
    main()
