"""What ``fmu-ctrl identify`` prints and writes: the findings, the checks, a design block."""

import json
import math

from fmu_ctrl.identify.checks import Check
from fmu_ctrl.identify.run import Identification

SIGNIFICANT = 4  # digits of the written range, rounded outwards


def rounded_outwards(low: float, high: float) -> tuple[float, float]:
    """Return (low, high) at SIGNIFICANT digits, low rounded down and high up (never narrower)."""

    def rounded(value: float, direction: int) -> float:
        exponent = math.floor(math.log10(abs(value))) - SIGNIFICANT + 1
        step = 10.0**exponent
        units = math.floor(value / step) if direction < 0 else math.ceil(value / step)
        return float(f"{units * step:.{SIGNIFICANT}g}")

    return rounded(low, -1), rounded(high, 1)


def design_block(found: Identification) -> dict:
    """Return the ``design`` block to paste into the scenario."""
    low, high = rounded_outwards(*found.inertia_range)
    return {"design": {"inertia_range": [low, high]}}


def report_lines(source: str, found: Identification, checks: list[Check]) -> list[str]:
    """Return the text report: the experiments, the range, the checks, the design block."""
    bench, (low, high) = found.bench, found.inertia_range
    poses = len(found.responses)
    lines = [
        f"identify      {source}",
        f"plant         {bench.fmu.path.name}, sample time {bench.period:g} s",
        f"experiments   {found.experiments} fresh instances: {poses} poses x "
        f"({bench.joints} pulses + a zero run), a probe, a 1 s release",
        "pulses        "
        + ", ".join(f"{u:.4g}" for u in found.pulse_sizes)
        + " (the mapped command's unit)",
        f"inertia range m- = {low:.6g}, m+ = {high:.6g} "
        "(singular values of kappa^-1 M over the poses)",
        "checks of the mapping:",
    ]
    lines += [f"  {c.verdict:<7} {c.name}: {c.text}" for c in checks]
    lines.append("design block for the scenario:")
    lines.append(json.dumps(design_block(found)))
    return lines
