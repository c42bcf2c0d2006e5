"""Units of a plant mapping: scale factors from declared units, hints, plausibility at start.

The controller computes in radians, rad/s and the command's own unit (N m
for the built-in arms).  A plant FMU declares each variable's ``unit``, and
its UnitDefinitions say how that unit converts to SI base units: a value v
is ``factor * v + offset`` in SI (FMI 2.0 section 2.2.2; values are always
exchanged in ``unit``, never in a display unit).  This module turns that into
the mapping's scale factors, says when a variable gives nothing to go on, and
checks the first measured angles, so that a mapping left at scale 1 on an
FMU that reports degrees is named before the run diverges.  Pure: it knows
the interface dataclasses, not FMI.
"""

import math
import re
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

from fmu_ctrl.exceptions import MappingWarning
from fmu_ctrl.fmu.mapping_hints import angle_name_hint
from fmu_ctrl.scenario.scenario import Signal

if TYPE_CHECKING:  # interface.py imports this module: no import back at run time
    from fmu_ctrl.fmu.interface import FmuUnit, FmuVariable

#: The SI base units of FMI 2.0's BaseUnit element, in its order.
SI_BASE_UNITS = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")
ANGLE = (("rad", 1),)
ANGULAR_RATE = (("s", -1), ("rad", 1))
TORQUE = (("kg", 1), ("m", 2), ("s", -2))
RAD_PER_DEG = math.pi / 180.0
#: "deg" as a word of a variable name: ``shoulder_deg``, ``arm.joint1.deg``, ``deg_per_s``.
DEGREE_NAME = re.compile(r"(?:^|[._])(deg(?:rees?)?)(?:$|[._])", re.IGNORECASE)
#: |q(0)| beyond this is far outside one turn either way (2 pi): a unit error, not a pose.
START_ANGLE_LIMIT = 4.0 * math.pi
#: A move of more than half a turn between the first two samples is a jump, not motion.
FIRST_STEP_JUMP = math.pi
#: Over the first second (FIRST_SECOND, s) a joint spanning more than a turn is a unit error.
FIRST_SECOND, FIRST_SECOND_RANGE = 1.0, 2.0 * math.pi


@dataclass(frozen=True)
class ScaleProposal:
    """A mapping's scale factor for one variable and why it may be wrong.

    Attributes
    ----------
    scale : float
        The factor to put in the scenario's plant block.
    note : str
        Empty when the declared unit settles the scale; else what to check.
    """

    scale: float
    note: str = ""


def degree_hint(variable: "FmuVariable") -> str:
    """Return a hint when a word of the name says degrees (``angle_deg``, ``angleDeg``), else ""."""
    match = DEGREE_NAME.search(variable.name)
    if match is None:
        return angle_name_hint(variable.name)  # camelCase words: ``axis[2].angleDeg``, ``qRad``
    return f"`{match.group(1)}` in the name: degrees? scale {RAD_PER_DEG:.6g}"


def measured_scale(
    variable: "FmuVariable", unit: "FmuUnit | None", quantity: tuple[tuple[str, int], ...]
) -> ScaleProposal:
    """Return the scale that turns an FMU output into rad (or rad/s): q = scale * output.

    Parameters
    ----------
    variable : FmuVariable
    unit : FmuUnit or None
        The definition of the variable's unit, if the FMU gives one.
    quantity : tuple
        :data:`ANGLE` or :data:`ANGULAR_RATE`: what the controller expects.

    Returns
    -------
    ScaleProposal
    """
    expected = "rad/s" if quantity == ANGULAR_RATE else "rad"
    if not variable.unit:
        hint = degree_hint(variable)
        return ScaleProposal(1.0, f"no unit declared; {hint or f'scale 1 assumes {expected}'}")
    if unit is None or unit.factor is None:
        return ScaleProposal(
            1.0, f"unit {variable.unit!r} has no BaseUnit: scale 1 assumes {expected}"
        )
    if unit.exponents != quantity:
        return ScaleProposal(1.0, f"unit {variable.unit!r} is not {expected}: check the mapping")
    if unit.offset != 0.0:
        return ScaleProposal(
            unit.factor, f"unit {variable.unit!r} has offset {unit.offset:g}, a scale cannot add it"
        )
    return ScaleProposal(unit.factor)


def command_scale(variable: "FmuVariable", unit: "FmuUnit | None") -> ScaleProposal:
    """Return the scale that turns the command u into the FMU input: input = scale * u.

    The built-in arms take u in N m; an input declared in another torque unit
    (``kN.m``: factor 1000) gets the scale that keeps u in N m.
    """
    if not variable.unit:
        return ScaleProposal(1.0, "no unit declared: u is passed on as it is")
    if unit is None or unit.factor is None:
        return ScaleProposal(
            1.0, f"unit {variable.unit!r} has no BaseUnit: u is passed on as it is"
        )
    if unit.exponents != TORQUE:
        return ScaleProposal(1.0, f"unit {variable.unit!r} is not a torque: u is in it as it is")
    return ScaleProposal(1.0 / unit.factor)


def command_unit_label(units: Sequence[str], scales: Sequence[float]) -> str:
    """Return the unit of u as the mapping gives it, for axis labels.

    With input = scale * u, u counts in steps of ``scale`` input units:
    ``"N.m"`` at scale 1, ``"0.001 kN.m"`` at scale 0.001.

    Parameters
    ----------
    units : sequence of str
        Declared unit of each mapped input (``""`` when none).
    scales : sequence of float
        The mapping's scale of each input.

    Returns
    -------
    str
    """
    labels = []
    for unit, scale in zip(units, scales, strict=True):
        name = unit or "FMU input, no unit declared"
        labels.append(name if abs(scale) == 1.0 else f"{abs(scale):g} {name}")
    distinct = list(dict.fromkeys(labels))
    return distinct[0] if len(distinct) == 1 else ", ".join(distinct)


def start_warnings(q0: Sequence[float], positions: Sequence[Signal]) -> list[str]:
    """Return a warning for each measured q_i(0) far outside one turn, naming its mapping.

    Parameters
    ----------
    q0 : sequence of float
        The first measured positions, already scaled (rad).
    positions : sequence of Signal
        The scenario's ``plant.positions`` mapping.

    Returns
    -------
    list of str
        Empty when every angle is plausible.
    """
    warnings = []
    for i, (q, signal) in enumerate(zip(q0, positions, strict=True)):
        if not abs(q) > START_ANGLE_LIMIT:
            continue
        raw = q / signal.scale
        guess = ""
        if abs(raw * RAD_PER_DEG) <= START_ANGLE_LIMIT and signal.scale == 1.0:
            guess = f"; if the FMU reports degrees, use scale {RAD_PER_DEG:.6g}"
        warnings.append(
            f"plant.positions[{i}] ({signal.name!r}, scale {signal.scale:g}): "
            f"q{i + 1}(0) = {q:.4g} rad is far outside ±2π{guess}"
        )
    return warnings


def first_step_warnings(
    q0: Sequence[float],
    q1: Sequence[float],
    dt: float,
    positions: Sequence[Signal],
    settled: Sequence[bool] = (),
) -> list[str]:
    """Return a warning for each joint that jumps more than half a turn in the first sample.

    Parameters
    ----------
    q0, q1 : sequence of float
        Positions at the first two samples (rad).
    dt : float
        Time between them, s.
    positions : sequence of Signal
        The scenario's ``plant.positions`` mapping.
    settled : sequence of bool, optional
        Per joint, whether the FMU's declared unit fixes the scale
        (:func:`fmu_ctrl.fmu.preflight.positions_settled_by_units`): such a joint's
        motion is the arm's, not a unit error, and is not warned about.

    Returns
    -------
    list of str
    """
    return [
        f"plant.positions[{i}] ({signal.name!r}, scale {signal.scale:g}): q{i + 1} jumped "
        f"{b - a:+.4g} rad in the first {dt:g} s; check the mapping's scale and sign"
        for i, (a, b, signal) in enumerate(zip(q0, q1, positions, strict=True))
        if abs(b - a) > FIRST_STEP_JUMP and not is_settled(settled, i)
    ]


def is_settled(settled: Sequence[bool], joint: int) -> bool:
    """Return whether `joint`'s scale is fixed by a declared unit (no flags: none is)."""
    return joint < len(settled) and settled[joint]


def warn_about_start(q0: Sequence[float], positions: Sequence[Signal]) -> list[str]:
    """Issue a :class:`~fmu_ctrl.exceptions.MappingWarning` for each implausible q_i(0).

    Returns
    -------
    list of str
        The warnings issued (see :func:`start_warnings`), for the run's summary.
    """
    texts = start_warnings(q0, positions)
    for text in texts:
        warnings.warn(text, MappingWarning, stacklevel=2)
    return texts


def first_second_warnings(
    low: Sequence[float],
    high: Sequence[float],
    span: float,
    positions: Sequence[Signal],
    settled: Sequence[bool] = (),
) -> list[str]:
    """Return a warning for each joint whose q spanned more than a turn in the first second.

    An arm that starts at 0 rad moves little at first, so q(0) and the first
    step look plausible even when degrees are read as radians; the whole
    first second does not: a 10 degree sag reads as 10 rad.

    Parameters
    ----------
    low, high : sequence of float
        Smallest and largest q_i over the recorded rows of the first second (rad).
    span : float
        The time those rows cover, s.
    positions : sequence of Signal
    settled : sequence of bool, optional
        As for :func:`first_step_warnings`: a joint whose declared unit fixes the
        scale is not warned about (a diverging run spans turns in rad too).
    """
    texts = []
    for i, (a, b, signal) in enumerate(zip(low, high, positions, strict=True)):
        if not b - a > FIRST_SECOND_RANGE or is_settled(settled, i):
            continue
        guess = ""
        if signal.scale == 1.0 and (b - a) * RAD_PER_DEG <= FIRST_SECOND_RANGE:
            guess = f"; if the FMU reports degrees, use scale {RAD_PER_DEG:.6g}"
        texts.append(
            f"plant.positions[{i}] ({signal.name!r}, scale {signal.scale:g}): q{i + 1} spanned "
            f"{b - a:.4g} rad (more than a turn) in the first {span:.3g} s{guess}"
        )
    return texts


class FirstStepCheck:
    """A results-row sink that warns if q jumps in the first row or spans a turn in 1 s.

    The jump is checked between the first two rows, the span over the first
    second's rows (:func:`first_second_warnings`); each warning is given once.

    Wraps the run's own row sink (if any), so the check sees the recorded
    rows and costs nothing per control step.

    Parameters
    ----------
    positions : sequence of Signal
        The scenario's ``plant.positions`` mapping.
    q_columns : slice
        Where q is in a row (``ColumnLayout.slices["q"]``).
    forward : callable, optional
        The sink to pass every row on to.
    settled : sequence of bool, optional
        Per joint, whether the FMU's declared unit fixes the scale: not checked.
    """

    def __init__(
        self,
        positions: Sequence[Signal],
        q_columns: slice,
        forward: Callable[[list[float]], None] | None = None,
        settled: Sequence[bool] = (),
    ) -> None:
        self.positions = positions
        self.settled = tuple(settled)
        self.q_columns = q_columns
        self.forward = forward
        self.first: list[float] | None = None
        self.done = False
        self.stepped = False  # the first step's jump is checked
        self.low: list[float] = []  # q's extremes over the first second's rows
        self.high: list[float] = []
        self.issued: list[str] = []  # the warnings given, for the run's summary

    def __call__(self, row: list[float]) -> None:
        """Take one row (``time`` first)."""
        if not self.done:
            self._check(row)
        if self.forward is not None:
            self.forward(row)

    def _check(self, row: list[float]) -> None:
        q = row[self.q_columns]
        if self.first is None:
            self.first, self.low, self.high = row, list(q), list(q)
            return
        if not self.stepped:
            self.stepped = True
            dt = row[0] - self.first[0]
            first = self.first[self.q_columns]
            self._warn(first_step_warnings(first, q, dt, self.positions, self.settled))
        self.low = [min(a, b) for a, b in zip(self.low, q, strict=True)]
        self.high = [max(a, b) for a, b in zip(self.high, q, strict=True)]
        span = row[0] - self.first[0]
        # Warned as soon as a joint has spanned a turn: a unit error diverges soon after.
        spanned = first_second_warnings(self.low, self.high, span, self.positions, self.settled)
        self.done = bool(spanned) or span >= FIRST_SECOND
        self._warn(spanned)

    def _warn(self, texts: list[str]) -> None:
        self.issued += texts
        for text in texts:
            warnings.warn(text, MappingWarning, stacklevel=3)
