"""Microseconds per 5 kHz co-simulation step of the tests' pythonfmu vendor arm.

Builds ``tests/data/vendor/vendor_arm.py`` with pythonfmu into a temporary folder and
times set u, doStep(0.2 ms), get q through fmpy's FMU2Slave, in rounds.  A
figure to read, not a test: a 20 s run at 5 kHz is 100 000 such steps.

    python benchmarks/vendor_step.py [--steps 5000] [--rounds 3]
"""

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

ROOT = Path(__file__).resolve().parent.parent
SOURCE = ROOT / "tests" / "data" / "vendor" / "vendor_arm.py"
INPUTS = ["arm.joint1.torque_cmd", "arm.joint2.torque_cmd"]
ANGLES = ["arm.joint1.angle_deg", "arm.joint2.angle_deg"]


def build(folder: Path) -> Path:
    """Build the vendor FMU with pythonfmu; return its path."""
    command = [sys.executable, "-m", "pythonfmu", "build", "-f", str(SOURCE), "-d", str(folder)]
    subprocess.run(command, check=True, capture_output=True, text=True)
    return next(folder.glob("*.fmu"))


def seconds_per_step(fmu: Path, steps: int) -> float:
    """Return the mean wall time of one set/doStep/get cycle."""
    md = read_model_description(str(fmu))
    refs = {v.name: v.valueReference for v in md.modelVariables}
    unzipped = extract(str(fmu))
    slave = FMU2Slave(
        guid=md.guid, unzipDirectory=unzipped,
        modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bench",
    )  # fmt: skip
    slave.instantiate()
    try:
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        inputs, outputs = [refs[n] for n in INPUTS], [refs[n] for n in ANGLES]
        h, t = 2e-4, 0.0
        start = time.perf_counter()
        for _ in range(steps):
            slave.setReal(inputs, [1.0, -1.0])
            slave.doStep(currentCommunicationPoint=t, communicationStepSize=h)
            slave.getReal(outputs)
            t += h
        elapsed = time.perf_counter() - start
        slave.terminate()
    finally:
        slave.freeInstance()
    return elapsed / steps


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=5000)
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        fmu = build(Path(folder))
        times = [seconds_per_step(fmu, args.steps) for _ in range(args.rounds)]
    print(f"vendor arm (pythonfmu), set/doStep/get at 5 kHz: "
          f"min {min(times) * 1e6:.1f} us per step over {args.rounds} rounds")  # fmt: skip


if __name__ == "__main__":
    main()
