"""Computed torque at 1 kHz on the built-in TwoLinkArm: the Python controller vs its C twin.

Run from the repository root: ``python benchmarks/computed_torque.py``
(``--repeat N`` rounds, ``--stop-time S`` simulated seconds per run).  Prints
figures, asserts nothing.  The paper scenario with ``computed_torque``
(k_p = 25, k_d = 10), sampled co-simulation at h = 1 ms, run with
``controller_implementation`` ``python`` and ``compiled`` (``ct_sampler.c``, the
loop in C), each once per round, in turns; the minimum over the rounds of the
run's own wall time (FMU loading excluded) per control step, the ratio, the
load average before and after (docs/performance.md).  The rows of the two are
compared too (largest difference of any column).
"""

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from run import PAPER, in_rounds, machine, run_time

from fmu_ctrl.scenario.scenario import Scenario, load_scenario

PERIOD = 1e-3  # 1 kHz


def computed_torque(folder: Path, stop_time: float, implementation: str) -> Scenario:
    """The paper scenario with the computed-torque baseline, sampled at 1 kHz (co-simulation)."""
    document = json.loads(PAPER.read_text())
    document["controller"] = {"type": "computed_torque", "kp": 25.0, "kd": 10.0}
    document["plant"]["interface"] = "co_simulation"
    document["simulation"] = {"mode": "sampled", "period": PERIOD, "stop_time": stop_time,
                              "output_interval": 0.01,
                              "controller_implementation": implementation}  # fmt: skip
    path = folder / f"computed_torque_{implementation}.json"
    path.write_text(json.dumps(document))
    return load_scenario(path)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5, help="rounds (default 5)")
    parser.add_argument("--stop-time", type=float, default=10.0, help="simulated s (default 10)")
    args = parser.parse_args(argv)
    steps = round(args.stop_time / PERIOD)
    print(machine())
    load_before = os.getloadavg()
    print(f"computed torque, sampled co-simulation at 1 kHz, {args.stop_time:g} s ({steps} "
          f"steps), TwoLinkArm; {args.repeat} rounds in turns, minimum per variant")  # fmt: skip
    started = time.perf_counter()
    with tempfile.TemporaryDirectory() as folder:
        variants = {key: computed_torque(Path(folder), args.stop_time, key)
                    for key in ("python", "compiled")}  # fmt: skip
    runs = in_rounds({key: (lambda s=s: run_time(s)) for key, s in variants.items()}, args.repeat)
    per_step = {key: seconds / steps * 1e6 for key, (seconds, _) in runs.items()}
    for key, us in per_step.items():
        ran = runs[key][1].controller_implementation
        print(f"   {key:10s} controller {us:8.2f} us per step (ran: {ran})")
    print(f"   Python / C: {per_step['python'] / per_step['compiled']:5.1f} x")
    python, compiled = (runs[key][1].data for key in ("python", "compiled"))
    worst = max(float(np.max(np.abs(python[name] - compiled[name])))
                for name in python.dtype.names)  # fmt: skip
    print(f"   largest difference of any results column, C vs Python: {worst:.3g}")
    load_after = os.getloadavg()
    print(
        f"   load average before {load_before[0]:.2f}, after {load_after[0]:.2f} (1 min); "
        f"benchmark wall time {time.perf_counter() - started:.1f} s"
    )


if __name__ == "__main__":
    main()
