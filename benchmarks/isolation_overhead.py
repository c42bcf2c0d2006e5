"""Cost of FMU isolation as a user waits for it: whole ``fmu-ctrl simulate`` processes.

Run from the repository root::

    python benchmarks/isolation_overhead.py [--rounds N] [--stop-time S] [--plant vendor|builtin]
    python benchmarks/isolation_overhead.py --startup [--rounds N]

Prints figures, asserts nothing.  The scenario is ``scenarios/vendor_arm.json``
(sampled, co-simulation at 0.2 ms) on a plant FMU *file*, as a vendor's would
be: ``vendor`` is the tests' pythonfmu arm (built here with pythonfmu),
``builtin`` the built-in two-link arm written out with ``fmu-ctrl build-plant``
(a cheap FMU, so the isolation's own cost is the largest share).  Figures off.

Each round runs the same command once ``--isolate`` and once ``--no-isolate``,
alternating, each a fresh process (``sys.executable -m fmu_ctrl``, so
``PYTHONPATH=OTHER_TREE`` measures another checkout).  For each it prints the
whole process's wall time (what a user waits for, start-up and writing
included), the run's own wall time (``summary.json`` ``timing``: in an
isolated run the child's loop, its start-up excluded) and the CPU time of the
process and its children (the least sensitive to the load), as minima over the
rounds, and the ratios isolated / in-process of each (of the minima, and the
median of each round's own ratio: the two runs of a round share the load).
``--startup`` times only the child's start-up (start to its first message),
forked and spawned (``fmu_ctrl.isolation.child.IsolatedChild``), in alternating rounds.
"""

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
VENDOR_SCENARIO = ROOT / "scenarios" / "vendor_arm.json"
VENDOR_SOURCE = ROOT / "tests" / "data" / "vendor" / "vendor_arm.py"


def plant_block(plant: str, folder: Path) -> dict:
    """Return the scenario's plant block for an FMU file built into `folder`."""
    doc = json.loads(VENDOR_SCENARIO.read_text())
    if plant == "vendor":
        build = [sys.executable, "-m", "pythonfmu", "build", "-f", str(VENDOR_SOURCE)]
        subprocess.run([*build, "-d", str(folder)], check=True, capture_output=True)
        return {**doc["plant"], "fmu": str(folder / "vendor_arm.fmu")}
    fmu = folder / "TwoLinkArm.fmu"
    subprocess.run([sys.executable, "-m", "fmu_ctrl", "build-plant", "-o", str(fmu)], check=True)
    return {"fmu": str(fmu), "interface": "co_simulation"}  # its default mapping


def write_scenario(plant: str, folder: Path) -> Path:
    """Write the benchmark's scenario (figures off) into `folder`; return its path."""
    doc = json.loads(VENDOR_SCENARIO.read_text())
    doc["plant"] = plant_block(plant, folder)
    doc["output"] = {"directory": str(folder / "out"), "figures": False}
    path = folder / "scenario.json"
    path.write_text(json.dumps(doc))
    return path


def children_cpu() -> float:
    """Return the CPU seconds of every finished child process so far (their children too)."""
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def timed_run(scenario: Path, stop_time: float, flag: str) -> tuple[float, float, float, str]:
    """Run one whole ``fmu-ctrl simulate``; return its wall time, the run's, its CPU, status."""
    command = [sys.executable, "-m", "fmu_ctrl", "simulate", str(scenario), "--quiet"]
    cpu, start = children_cpu(), time.perf_counter()
    subprocess.run([*command, "--stop-time", str(stop_time), flag], check=False)
    whole, cpu = time.perf_counter() - start, children_cpu() - cpu
    summary = json.loads((scenario.parent / "out" / "summary.json").read_text())
    return whole, summary["timing"]["wall_time_s"], cpu, summary["status"]


def startup_seconds(scenario: Path, method: str) -> float:
    """Return the seconds from starting an isolated child to its first message."""
    from fmu_ctrl.isolation.child import IsolatedChild
    from fmu_ctrl.scenario.scenario import load_scenario

    loaded = load_scenario(scenario)
    start = time.perf_counter()
    with IsolatedChild(loaded, method=method) as child:
        child.receiver.recv()  # ("started",): imports done, waiting for the go
        return time.perf_counter() - start


def print_startup(scenario: Path, rounds: int) -> None:
    """Print the child's start-up, forked and spawned, in alternating rounds."""
    seconds: dict[str, list[float]] = {"fork": [], "spawn": []}
    for _ in range(rounds):
        for method, measured in seconds.items():
            measured.append(startup_seconds(scenario, method))
    for method, measured in seconds.items():
        shown = ", ".join(f"{v:.3f}" for v in measured)
        print(f"  child start-up, {method:5s}: min {min(measured):.3f} s (all {shown})")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--stop-time", type=float, default=2.0)
    parser.add_argument("--plant", choices=["vendor", "builtin"], default="vendor")
    parser.add_argument(
        "--startup", action="store_true",
        help="only time the child's start-up (start to first message), forked and spawned",
    )  # fmt: skip
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="isolation-bench-") as folder:
        scenario = write_scenario(args.plant, Path(folder))
        if args.startup:
            print(f"load {os.getloadavg()[0]:.1f}")
            print_startup(scenario, args.rounds)
            return
        timed_run(scenario, args.stop_time, "--no-isolate")  # warm the file cache
        times: dict[str, list[tuple[float, float, float]]] = {"--isolate": [], "--no-isolate": []}
        statuses = set()
        for _ in range(args.rounds):
            for flag, measured in times.items():
                whole, loop, cpu, status = timed_run(scenario, args.stop_time, flag)
                measured.append((whole, loop, cpu))
                statuses.add(status)
    load = os.getloadavg()[0]
    ended = ", ".join(sorted(statuses))
    print(f"{args.plant} plant FMU file, sampled CS 0.2 ms, {args.stop_time:g} s, figures off; "
          f"{args.rounds} alternating rounds; load {load:.1f}; status {ended}")  # fmt: skip
    for flag, measured in times.items():
        wholes = ", ".join(f"{m[0]:.2f}" for m in measured)
        best = [min(m[index] for m in measured) for index in range(3)]
        print(f"  {flag:12s} whole process min {best[0]:6.2f} s (all {wholes}); "
              f"run (summary timing) min {best[1]:6.2f} s; CPU min {best[2]:6.2f} s")  # fmt: skip
    for index, what in enumerate(("whole process", "run (summary timing)", "CPU, all processes")):
        isolated = [m[index] for m in times["--isolate"]]
        in_process = [m[index] for m in times["--no-isolate"]]
        paired = statistics.median(i / n for i, n in zip(isolated, in_process, strict=True))
        print(f"  ratio isolated / --no-isolate, {what}: {min(isolated) / min(in_process):.2f} "
              f"of the minima, {paired:.2f} median of the rounds' own")  # fmt: skip


if __name__ == "__main__":
    main()
