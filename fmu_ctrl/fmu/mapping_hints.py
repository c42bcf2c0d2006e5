"""Hints a variable's name gives about the mapping: angle units and gear ratios.

Vendor FMUs name things in every style: ``shoulder_deg``, ``axis[2].angleDeg``,
``AxisAngleRad``, ``drive.gearRatio``, ``joint1.gear_ratio``.  A name is split
into words (at ``.``, ``_``, ``[``, ``]`` and camelCase humps) and the words are
matched, so ``angleDeg`` says degrees and ``degradation`` does not.  Pure: names
and start values in, text out; used by ``fmu-ctrl inspect`` and ``fmu-ctrl identify``.
"""

import math
import re
from collections.abc import Iterable
from dataclasses import dataclass

RAD_PER_DEG = math.pi / 180.0
#: Word boundaries: separators, and a lower-case letter or digit followed by an upper-case one.
WORD = re.compile(r"[A-Z]+(?![a-z])|[A-Z]?[a-z]+|[0-9]+")
DEGREE_WORDS = frozenset({"deg", "degs", "degree", "degrees"})
RADIAN_WORDS = frozenset({"rad", "rads", "radian", "radians"})
GEAR_WORDS = frozenset({"gear", "gearing", "ratio", "reduction", "transmission"})
#: A ratio this close to +-1 is no gear (direct drive, or a sign).
UNIT_RATIO = 1.0e-6


def name_words(name: str) -> list[str]:
    """Return the lower-case words of a variable name (``axis[2].angleDeg``: axis 2 angle deg)."""
    return [w.lower() for w in WORD.findall(name)]


def angle_unit_of_name(name: str) -> str:
    """Return ``"deg"`` or ``"rad"`` when a word of the name says so, else ``""``."""
    words = set(name_words(name))
    if words & DEGREE_WORDS:
        return "deg"
    if words & RADIAN_WORDS:
        return "rad"
    return ""


def angle_name_hint(name: str) -> str:
    """Return what the name says about an angle's unit, ``""`` when nothing."""
    unit = angle_unit_of_name(name)
    if unit == "deg":
        return f"the name says degrees: scale {RAD_PER_DEG:.6g}"
    if unit == "rad":
        return "the name says radians: scale 1"
    return ""


@dataclass(frozen=True)
class GearParameter:
    """A parameter whose name says it is a gear ratio, with its value."""

    name: str
    ratio: float


def gear_parameters(parameters: Iterable[tuple[str, str]]) -> list[GearParameter]:
    """Return the parameters named like a gear ratio whose value is not +-1.

    Parameters
    ----------
    parameters : iterable of (name, start)
        Parameter names and start values as text (unparsable starts are skipped).
    """
    found = []
    for name, start in parameters:
        if not set(name_words(name)) & GEAR_WORDS:
            continue
        try:
            ratio = float(start)
        except ValueError:
            continue
        if math.isfinite(ratio) and ratio != 0.0 and abs(abs(ratio) - 1.0) > UNIT_RATIO:
            found.append(GearParameter(name, ratio))
    return found


def gear_hint(gear: GearParameter) -> str:
    """Return the inspect hint for one gear parameter."""
    return (
        f"{gear.name} = {gear.ratio:g} looks like a gear ratio: if the inputs are motor "
        f"torques, a joint-torque command u needs scale {1.0 / gear.ratio:.6g} on them "
        "(and a motor-angle output scale 1/ratio)"
    )


def scale_includes_gear(scale: float, gear: GearParameter, tolerance: float = 0.02) -> bool:
    """Whether an input scale accounts for the gear: |scale| is 1/ratio or ratio (within 2 %)."""
    r = abs(gear.ratio)
    return any(abs(abs(scale) * f - 1.0) <= tolerance for f in (r, 1.0 / r))
