"""The test suite's time: the inner loop against the full suite, in one invocation.

Run from the repository root: ``python benchmarks/suite_times.py`` (``--rounds N``
alternates the two commands N times, ``--workers`` is passed to the full suite's
``-n``, ``--store-durations`` to the full suite's run, and any further arguments
to both, e.g. a test folder).  It prints, for each command, the wall time, the
CPU time of the whole process tree (pytest, its xdist workers and every process
they started: the script is their subreaper, so even the pool workers of a
sweep, which nobody waits for, are counted), the tests that passed, and the
load average before and after; then the inner loop's share of the full suite,
wall and CPU.

The commands are the README's: the full suite ``pytest -n auto --dist loadfile``
(``make test``), and the inner loop ``pytest -m "not slow and not subprocess"``,
serial as a developer runs it.  Issue 20 asks the inner loop to take at most
20 % of the full suite's time; the ratio is measured here, in the same run,
because wall times on a shared machine are only comparable side by side.
"""

import argparse
import ctypes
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
#: prctl(2) option: orphaned descendants are re-parented to this process, which reaps them.
PR_SET_CHILD_SUBREAPER = 36
#: Seconds to wait for descendants still running after pytest ended (a leak is reported).
REAP_SECONDS = 30.0


def become_subreaper() -> bool:
    """Make this process the reaper of its orphaned descendants (Linux); return whether it is.

    The CPU time of a process reaches its parent's only when the parent waits
    for it: a sweep's pool workers are children of multiprocessing's
    forkserver, which nobody waits for, so without this their CPU is missing.
    """
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        return libc.prctl(PR_SET_CHILD_SUBREAPER, 1, 0, 0, 0) == 0
    except (OSError, AttributeError):
        return False


def reap_descendants() -> tuple[float, int]:
    """Wait for every descendant left; return their CPU seconds and how many still run."""
    cpu, end = 0.0, time.monotonic() + REAP_SECONDS
    while time.monotonic() < end:
        try:
            pid, _, usage = os.wait4(-1, os.WNOHANG)
        except ChildProcessError:
            return cpu, 0
        if pid == 0:
            time.sleep(0.1)
            continue
        cpu += usage.ru_utime + usage.ru_stime
    left = sum(1 for entry in Path("/proc").iterdir() if entry.name.isdigit()
               and f"PPid:\t{os.getpid()}\n" in (entry / "status").read_text())  # fmt: skip
    return cpu, left


def full_command(workers: str, extra: list[str]) -> list[str]:
    """Return the README's test command (``make test``) with `workers` xdist workers."""
    return [sys.executable, "-m", "pytest", "-n", workers, "--dist", "loadfile", "-q", *extra]


def inner_command(extra: list[str]) -> list[str]:
    """Return the README's inner loop: in-process tests under the slow threshold, serial."""
    return [sys.executable, "-m", "pytest", *INNER, "-q", *extra]


def timed_run(command: list[str]) -> dict[str, object]:
    """Run `command` in the repository; return wall and tree CPU seconds, counts, load."""
    load_before = os.getloadavg()
    start = time.perf_counter()
    proc = subprocess.Popen(command, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    output = proc.stdout.read().decode(errors="replace")
    _, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    wall = time.perf_counter() - start
    orphans, left = reap_descendants()
    return {
        "wall": wall,
        "cpu": usage.ru_utime + usage.ru_stime + orphans,
        "left": left,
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
    if run["left"]:
        print(f"       {run['left']} processes it started still run {REAP_SECONDS:g} s after it")
    if run["status"] != 0:
        print(f"       last line: {run['tail'][0]}")


def main(argv: list[str] | None = None) -> int:
    """Time the inner loop and the full suite in alternating rounds; print the ratio."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=1, help="alternating rounds (default 1)")
    parser.add_argument("--workers", default="auto", help="the full suite's -n (default auto)")
    parser.add_argument(
        "--store-durations", action="store_true", help="rewrite tests/data/durations.json "
        "from the (last) full-suite run",
    )  # fmt: skip
    parser.add_argument("pytest_args", nargs="*", help="more arguments of both pytest runs")
    args = parser.parse_args(argv)
    if not become_subreaper():
        print("not a subreaper (not Linux?): CPU misses processes whose parent did not wait")
    full_extra = [*args.pytest_args, *(["--store-durations"] if args.store_durations else [])]
    print(
        f"cores {os.cpu_count()}; full: {' '.join(full_command(args.workers, full_extra)[1:])}; "
        f"inner: {' '.join(inner_command(args.pytest_args)[1:])}"
    )
    runs: dict[str, list[dict[str, object]]] = {"inner": [], "full": []}
    for round_number in range(args.rounds):
        order = ["inner", "full"] if round_number % 2 == 0 else ["full", "inner"]
        for name in order:
            command = (
                inner_command(args.pytest_args)
                if name == "inner"
                else full_command(args.workers, full_extra)
            )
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
