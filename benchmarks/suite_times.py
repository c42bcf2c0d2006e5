"""The test suite's time: the inner loop against the full suite, in one invocation.

Run from the repository root: ``python benchmarks/suite_times.py`` (``--rounds N``
alternates the two commands N times, ``--workers`` is passed to the full suite's
``-n``).  It prints, for each command, the wall time, the CPU time of the whole
process tree (pytest, its xdist workers and every child they waited for), the
tests that passed, and the load average before and after; then the inner loop's
share of the full suite, wall and CPU.

The commands are the README's: the full suite ``pytest -n auto --dist loadfile``
(``make test``), and the inner loop ``pytest -m "not slow and not subprocess"``,
serial as a developer runs it.  Issue 20 asks the inner loop to take at most
20 % of the full suite's time; the ratio is measured here, in the same run,
because wall times on a shared machine are only comparable side by side.
"""

import argparse
import os
import re
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
INNER = ["-m", "not slow and not subprocess"]
#: The inner loop's share of the full suite's wall time that issue 20 allows.
INNER_SHARE = 0.20


def full_command(workers: str) -> list[str]:
    """Return the README's test command (``make test``) with `workers` xdist workers."""
    return [sys.executable, "-m", "pytest", "-n", workers, "--dist", "loadfile", "-q"]


def inner_command() -> list[str]:
    """Return the README's inner loop: in-process tests under the slow threshold, serial."""
    return [sys.executable, "-m", "pytest", *INNER, "-q"]


def timed_run(command: list[str]) -> dict[str, object]:
    """Run `command` in the repository; return wall and tree CPU seconds, counts, load."""
    load_before = os.getloadavg()
    start = time.perf_counter()
    proc = subprocess.Popen(command, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    output = proc.stdout.read().decode(errors="replace")
    _, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    wall = time.perf_counter() - start
    return {
        "wall": wall,
        "cpu": usage.ru_utime + usage.ru_stime,
        "status": proc.returncode,
        "counts": summary_counts(output),
        "load": (load_before, os.getloadavg()),
        "tail": output.strip().splitlines()[-1:] or [""],
    }


def summary_counts(output: str) -> str:
    """Return pytest's last summary line's counts (``1300 passed, 35 deselected``)."""
    found = re.findall(r"^=*\s*(\d+ \w+(?:, \d+ \w+)*)", output, flags=re.MULTILINE)
    return found[-1] if found else "no summary line"


def show(name: str, run: dict[str, object]) -> None:
    """Print one command's figures on one line."""
    (one, five, _), (after, _, _) = run["load"]
    print(
        f"{name:<6} wall {run['wall']:7.1f} s  cpu {run['cpu']:7.1f} s  exit {run['status']}  "
        f"{run['counts']}  (load 1/5 min before {one:.2f}/{five:.2f}, after {after:.2f})"
    )
    if run["status"] != 0:
        print(f"       last line: {run['tail'][0]}")


def main(argv: list[str] | None = None) -> int:
    """Time the inner loop and the full suite in alternating rounds; print the ratio."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=1, help="alternating rounds (default 1)")
    parser.add_argument("--workers", default="auto", help="the full suite's -n (default auto)")
    args = parser.parse_args(argv)
    print(
        f"cores {os.cpu_count()}; full: {' '.join(full_command(args.workers)[1:])}; "
        f"inner: {' '.join(inner_command()[1:])}"
    )
    runs: dict[str, list[dict[str, object]]] = {"inner": [], "full": []}
    for round_number in range(args.rounds):
        order = ["inner", "full"] if round_number % 2 == 0 else ["full", "inner"]
        for name in order:
            command = inner_command() if name == "inner" else full_command(args.workers)
            runs[name].append(timed_run(command))
            show(name, runs[name][-1])
    for kind in ("wall", "cpu"):
        inner = min(run[kind] for run in runs["inner"])
        full = min(run[kind] for run in runs["full"])
        print(
            f"inner / full, {kind} (best of {args.rounds}): {inner:.1f} / {full:.1f} s "
            f"= {inner / full:.1%}"
        )
    print(f"issue 20 allows the inner loop {INNER_SHARE:.0%} of the full suite's wall time")
    return 0


if __name__ == "__main__":
    sys.exit(main())
