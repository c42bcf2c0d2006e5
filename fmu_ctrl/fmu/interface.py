"""What an FMU offers, as plain data, and its rendering for ``fmu-ctrl inspect``.

:func:`fmu_ctrl.fmu.preflight.read_interface` fills these dataclasses from the model
description (through fmpy); this module only formats them, so it imports
nothing of FMI.
"""

import json
import math
import re
from collections.abc import Callable
from dataclasses import dataclass

from fmu_ctrl.fmu import mapping_hints, units
from fmu_ctrl.outputs.echo import quote_text

#: The floating-point types: FMI 2.0's Real, FMI 3.0's Float64 and Float32.
REAL_TYPES = frozenset({"Real", "Float64", "Float32"})


@dataclass(frozen=True)
class FmuVariable:
    """One scalar variable of an FMU's model description."""

    name: str
    causality: str
    variability: str
    type: str
    unit: str
    start: str
    description: str


@dataclass(frozen=True)
class FmuUnit:
    """A unit of the model description's UnitDefinitions, as its BaseUnit says.

    A value v in this unit is ``factor * v + offset`` in the SI base units
    ``kg^kg m^m s^s ... rad^rad`` (FMI 2.0 section 2.2.2).  Variables are
    always exchanged in their ``unit``, never in a display unit.
    """

    name: str
    exponents: tuple[tuple[str, int], ...]  # (base unit, exponent), non-zero ones only
    factor: float | None = 1.0  # None: no BaseUnit, the conversion is unknown
    offset: float = 0.0


@dataclass(frozen=True)
class FmuInterface:
    """The interface of an FMU: what a scenario's plant block can map."""

    path: str
    fmi_version: str
    model_name: str
    guid: str
    generation_tool: str
    model_exchange: bool
    co_simulation: bool
    variables: tuple[FmuVariable, ...]
    states: tuple[str, ...]
    event_indicators: int
    units: tuple[FmuUnit, ...] = ()

    def unit_of(self, variable: FmuVariable) -> FmuUnit | None:
        """Return the definition of a variable's unit, None if it has none or it is undefined."""
        return next((u for u in self.units if u.name == variable.unit), None)

    def with_causality(self, causality: str) -> list[FmuVariable]:
        """Return the variables of one causality, in model-description order."""
        return [v for v in self.variables if v.causality == causality]


def variable_table(variables: list[FmuVariable]) -> list[str]:
    """Return aligned text lines: name, type, unit, start, description."""
    if not variables:
        return ["    (none)"]
    name_width = max(len(v.name) for v in variables)
    unit_width = max(len(v.unit or "-") for v in variables)
    start_width = max(len(v.start) for v in variables) + len("start ")
    return [
        f"    {v.name:<{name_width}}  {v.type:<7} {v.unit or '-':<{unit_width}}  "
        f"{('start ' + v.start) if v.start else '':<{start_width}}  {v.description}".rstrip()
        for v in variables
    ]


RATE_NAME = re.compile(r"(^|[._])(qd|w|omega|vel|velocity|rate|speed)", re.IGNORECASE)
ANGLE_NAME = re.compile(r"(^|[._])(q|angle|phi|theta|pos|position)", re.IGNORECASE)


def looks_like(
    variable: FmuVariable, name: re.Pattern[str], unit: FmuUnit | None, quantity: tuple
) -> bool:
    """Return whether a variable's name or its unit's SI dimensions suggest the signal."""
    return bool(name.search(variable.name)) or (unit is not None and unit.exponents == quantity)


@dataclass(frozen=True)
class ProposedMapping:
    """A ready-to-edit ``plant`` block and what to check in it before use."""

    block: dict
    notes: tuple[str, ...]


def proposed_mapping(interface: FmuInterface) -> ProposedMapping:
    """Return a scenario ``plant`` block for this FMU and the notes on its scales.

    Inputs are the FMU's Real inputs; positions are outputs that look like
    angles, velocities outputs that look like rates (else a velocity estimator
    is proposed).  Scales come from each variable's declared unit
    (:mod:`fmu_ctrl.fmu.units`); a variable without a unit keeps scale 1 and gets
    a note (with a degrees hint when its name says so).
    """
    real_inputs = [v for v in interface.with_causality("input") if v.type in REAL_TYPES]
    outputs = [v for v in interface.with_causality("output") if v.type in REAL_TYPES]
    rates = [
        v for v in outputs if looks_like(v, RATE_NAME, interface.unit_of(v), units.ANGULAR_RATE)
    ]
    angles = [
        v
        for v in outputs
        if v not in rates and looks_like(v, ANGLE_NAME, interface.unit_of(v), units.ANGLE)
    ]
    notes: list[str] = []

    def signal(v: FmuVariable, propose: Callable[[], units.ScaleProposal]) -> dict | str:
        try:
            proposal = propose()
        except ZeroDivisionError:  # a BaseUnit factor of 0
            proposal = units.ScaleProposal(math.inf)
        if not math.isfinite(proposal.scale):  # JSON has no Infinity or NaN: never proposed
            notes.append(f"{v.name}: its unit's factor gives a scale of {proposal.scale!r}, "
                         "not a finite number: no scale proposed, set it by hand")  # fmt: skip
            return v.name
        if proposal.note:
            notes.append(f"{v.name}: {proposal.note}")
        return v.name if proposal.scale == 1.0 else {"name": v.name, "scale": proposal.scale}

    def measured(v: FmuVariable, quantity: tuple) -> dict | str:
        return signal(v, lambda: units.measured_scale(v, interface.unit_of(v), quantity))

    block: dict = {"fmu": interface.path}
    block["interface"] = "model_exchange" if interface.model_exchange else "co_simulation"
    block["inputs"] = [
        signal(v, lambda v=v: units.command_scale(v, interface.unit_of(v))) for v in real_inputs
    ]
    block["positions"] = [measured(v, units.ANGLE) for v in angles or outputs]
    if rates:
        block["velocities"] = [measured(v, units.ANGULAR_RATE) for v in rates]
    else:
        block["velocity_estimator"] = {"type": "backward_difference"}
    parameters = [v for v in interface.with_causality("parameter") if v.type in REAL_TYPES]
    block["parameters"] = {v.name: finite_start(v.start) for v in parameters}
    block["parameters"] = {k: v for k, v in block["parameters"].items() if v is not None}
    gears = mapping_hints.gear_parameters((v.name, v.start) for v in parameters)
    notes += [mapping_hints.gear_hint(gear) for gear in gears]
    return ProposedMapping(block, tuple(notes))


def finite_start(start: str) -> float | None:
    """Return a parameter's start value as a finite number, None without one (or ``inf``)."""
    try:
        value = float(start)
    except ValueError:
        return None
    return value if math.isfinite(value) else None


def plant_block(interface: FmuInterface) -> dict:
    """Return the proposed scenario ``plant`` block (see :func:`proposed_mapping`)."""
    return proposed_mapping(interface).block


def interface_report(interface: FmuInterface) -> str:
    """Return the text ``fmu-ctrl inspect`` prints."""
    offered = (
        ("model exchange", interface.model_exchange),
        ("co-simulation", interface.co_simulation),
    )
    kinds = [kind for kind, has in offered if has]
    lines = [
        f"FMU          {interface.path}",
        f"model        {interface.model_name}  (FMI {interface.fmi_version}, "
        f"{interface.generation_tool or 'unknown tool'})",
        f"guid         {interface.guid}",
        f"interfaces   {', '.join(kinds) or 'none'}",
        f"states       {len(interface.states)}: {', '.join(interface.states) or '-'}",
        f"event indicators  {interface.event_indicators}",
        "",
    ]
    for causality in ("input", "output", "parameter"):
        variables = interface.with_causality(causality)
        lines.append(f"{causality}s ({len(variables)}):")
        lines += variable_table(variables)
        lines.append("")
    proposal = proposed_mapping(interface)
    unitless = [v.name for v in interface.variables if v.type in REAL_TYPES and not v.unit
                and v.causality in ("input", "output")]  # fmt: skip
    if unitless:
        lines.append(f"no unit declared ({len(unitless)}): {', '.join(unitless)}")
        lines.append("")
    if proposal.notes:
        lines.append("check the scales of this plant block:")
        lines += [f"    {note}" for note in proposal.notes]
        lines.append("")
    lines.append("plant block for a scenario (edit names, scales and parameters):")
    # The FMU's own strings are escaped, so each stays on its line (the JSON escapes its own).
    lines = [quote_text(line) for line in lines]
    lines.append(json.dumps({"plant": proposal.block}, indent=2, allow_nan=False))
    return "\n".join(lines)
