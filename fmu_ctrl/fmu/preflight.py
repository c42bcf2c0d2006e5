"""Preflight: find the plant FMU, check its archive, read what it offers, once.

:func:`resolve_fmu` is the one place a plant FMU is looked at before it is
loaded: the archive is checked (:func:`fmu_ctrl.fmu.archive.check_fmu_archive`:
fmpy must never open, parse or extract an unsafe zip), the model description
parsed and the file hashed once, and the :class:`ResolvedFmu` is handed on to
the runtime wrapper (:mod:`fmu_ctrl.fmu.plant`) and to the isolation parent.  The
same functions serve ``fmu-ctrl inspect`` (:func:`read_interface`) and the
mapping checks (:func:`variable_by_name`; the interface from
:meth:`fmu_ctrl.fmu.identity.FmuIdentity.interface_for`).
"""

import difflib
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path

from fmpy import read_model_description
from fmpy.model_description import ModelDescription, ScalarVariable, Unit

from fmu_ctrl.exceptions import FmuError
from fmu_ctrl.files import file_sha256
from fmu_ctrl.fmu.archive import ArchiveFacts, check_fmu_archive
from fmu_ctrl.fmu.identity import FmuIdentity, offered_interfaces
from fmu_ctrl.fmu.interface import FmuInterface, FmuUnit, FmuVariable
from fmu_ctrl.fmu.units import ANGLE, SI_BASE_UNITS, TORQUE
from fmu_ctrl.scenario.scenario import CO_SIMULATION, MODEL_EXCHANGE, PlantConfig, Signal


def plant_fmu_path(config: PlantConfig) -> Path:
    """Return the FMU file a plant configuration names, building the built-in one.

    Parameters
    ----------
    config : PlantConfig
        The scenario's plant block.

    Returns
    -------
    Path
    """
    model = config.builtin_model
    if model is not None:
        from fmu_ctrl.builtin.build import BUILTIN_MODELS, builtin_plant_fmu

        if model not in BUILTIN_MODELS:
            raise FmuError(f"no built-in model {model!r} (built-in: {', '.join(BUILTIN_MODELS)})")
        return builtin_plant_fmu(model, config.fmi_version)
    return Path(config.fmu)


def model_description_of(path: Path) -> ModelDescription:
    """Read an FMU's model description, turning fmpy's failures into one-line errors.

    The archive is checked first (:func:`fmu_ctrl.fmu.archive.check_fmu_archive`):
    fmpy must never open, parse or extract an unsafe zip.

    Parameters
    ----------
    path : Path
        The FMU file, source-only or not.

    Returns
    -------
    fmpy.model_description.ModelDescription
    """
    check_fmu_archive(path, sources_will_do=True)  # a source-only FMU can be read
    return parsed_model_description(path)


def parsed_model_description(path: Path) -> ModelDescription:
    """Parse the model description of an FMU whose archive has been checked."""
    try:
        return read_model_description(str(path), validate=True)
    except Exception as exc:  # fmpy raises bare Exception and lxml/zipfile errors
        raise FmuError(f"{path}: not a usable FMU: {reason_on_one_line(exc)}") from None


#: Most of fmpy's problem lines kept in a one-line reason (the rest are counted).
MAX_PROBLEMS = 5


def reason_on_one_line(exc: Exception) -> str:
    """Return fmpy's message on one line: its heading and the problems it lists below it.

    fmpy's validation error is a heading ("Failed to validate
    modelDescription.xml:") with one problem per following line; the reason
    is in those lines.  Control characters are escaped (the text is the FMU's).
    """
    printable = "".join(c if c.isprintable() or c == "\n" else " " for c in str(exc))
    lines = [" ".join(line.split()) for line in printable.splitlines()]
    lines = [line for line in lines if line]
    if not lines:
        return type(exc).__name__
    head, problems = lines[0], [line.removeprefix("- ") for line in lines[1:]]
    shown = "; ".join(problems[:MAX_PROBLEMS])
    if len(problems) > MAX_PROBLEMS:
        shown += f"; and {len(problems) - MAX_PROBLEMS} more"
    return f"{head} {shown}" if shown else head


@dataclass(frozen=True)
class ResolvedFmu:
    """A plant FMU found, its archive checked and its model description parsed: once.

    Attributes
    ----------
    path : Path
        The FMU file.
    archive : ArchiveFacts
        What the archive check found.
    description : ModelDescription
        The parsed (and validated) model description.
    identity : FmuIdentity
        What the summary records of it.
    libraries : dict of str to Path
        A source-only FMU's libraries, compiled from its sources
        (:mod:`fmu_ctrl.fmu.sources`), by model identifier; empty otherwise.
    """

    path: Path
    archive: ArchiveFacts
    description: ModelDescription
    identity: FmuIdentity
    libraries: dict[str, Path] = field(default_factory=dict)  # plain: pickled to a spawned child


def resolve_fmu(config: PlantConfig) -> ResolvedFmu:
    """Find the plant FMU a configuration names (building the built-in one), check and read it.

    Parameters
    ----------
    config : PlantConfig

    Returns
    -------
    ResolvedFmu

    Raises
    ------
    FmuError
        If the file is missing, unsafe, not an FMU or has no binary for this platform
        (and, with ``config.compile_sources``, no sources that compile).
    """
    path = plant_fmu_path(config)
    archive = check_fmu_archive(path, config.archive_limits, config.compile_sources)
    description = parsed_model_description(path)
    identity = identity_of(path, description)
    libraries: dict[str, Path] = {}
    if not archive.binaries:  # only with compile_sources: the archive check refuses otherwise
        from fmu_ctrl.fmu.sources import compiled_libraries

        libraries = compiled_libraries(path, description, identity.sha256)
    return ResolvedFmu(path, archive, description, identity, libraries)


def identity_of(path: Path, description: ModelDescription) -> FmuIdentity:
    """Return what a run keeps of the FMU: name, GUID, hash, version, interfaces, input units."""
    has = {MODEL_EXCHANGE: description.modelExchange, CO_SIMULATION: description.coSimulation}
    units = declared_units(description)
    inputs = tuple((v.name, units(v)) for v in description.modelVariables if v.causality == "input")
    digest = file_sha256(path)
    if digest is None:  # the archive check read it a moment ago
        raise FmuError(f"{path}: not a regular file that can be read")
    torques = {u.name for u in description.unitDefinitions if is_torque(unit_definition(u))}
    return FmuIdentity(
        str(path), description.modelName, description.guid, digest,
        fmi_version=description.fmiVersion, offered=offered_interfaces(has), input_units=inputs,
        torque_inputs=tuple(name for name, unit in inputs if unit and unit in torques),
    )  # fmt: skip


def is_torque(unit: FmuUnit) -> bool:
    """Whether a unit definition is a torque by its BaseUnit (with a factor to N.m)."""
    return unit.exponents == TORQUE and unit.factor is not None


def declared_units(description: ModelDescription) -> Callable[[ScalarVariable], str]:
    """Return variable -> its declared unit: its own, else its declared type's (``""``: none)."""
    units = {t.name: t.unit for t in description.typeDefinitions}

    def unit(v: ScalarVariable) -> str:
        return v.unit or (units.get(v.declaredType.name) if v.declaredType else None) or ""

    return unit


def positions_settled_by_units(
    description: ModelDescription, positions: Iterable[Signal]
) -> tuple[bool, ...]:
    """Return, per mapped position, whether the FMU's declared unit fixes its scale.

    A position is settled when its variable declares an angle unit (BaseUnit
    rad = 1, no offset) whose factor to rad is the mapping's scale: the
    plausibility checks of :mod:`fmu_ctrl.fmu.units`, which look for degrees
    read as radians, then have nothing to find.
    """
    unit = declared_units(description)
    definitions = {u.name: unit_definition(u) for u in description.unitDefinitions if u.name}
    variables = {v.name: v for v in description.modelVariables}

    def settled(signal: Signal) -> bool:
        variable = variables.get(signal.name)
        known = definitions.get(unit(variable)) if variable is not None else None
        return (known is not None and known.exponents == ANGLE and known.offset == 0.0
                and known.factor == signal.scale)  # fmt: skip

    return tuple(settled(s) for s in positions)


def read_interface(path: Path) -> FmuInterface:
    """Return what an FMU offers: interfaces, variables, states, event indicators.

    Parameters
    ----------
    path : Path
        The FMU file.

    Returns
    -------
    FmuInterface
    """
    d = model_description_of(path)
    unit = declared_units(d)

    def variable(v: ScalarVariable) -> FmuVariable:
        start, text = v.start or "", v.description or ""
        return FmuVariable(v.name, v.causality, v.variability, v.type, unit(v), start, text)

    return FmuInterface(
        path=str(path),
        fmi_version=d.fmiVersion,
        model_name=d.modelName,
        guid=d.guid,
        generation_tool=d.generationTool or "",
        model_exchange=d.modelExchange is not None,
        co_simulation=d.coSimulation is not None,
        variables=tuple(variable(v) for v in d.modelVariables),
        # Each Derivatives entry is der(x); its `derivative` attribute points at the state x.
        states=tuple(u.variable.derivative.name for u in d.derivatives if u.variable.derivative),
        event_indicators=d.numberOfEventIndicators or 0,
        units=tuple(unit_definition(u) for u in d.unitDefinitions if u.name),
    )


def unit_definition(unit: Unit) -> FmuUnit:
    """Return fmpy's Unit as plain data: its BaseUnit exponents, factor and offset."""
    base = unit.baseUnit
    if base is None:  # a unit without BaseUnit says nothing about its conversion
        return FmuUnit(unit.name, (), None)
    exponents = tuple((b, getattr(base, b)) for b in SI_BASE_UNITS if getattr(base, b))
    return FmuUnit(unit.name, exponents, float(base.factor), float(base.offset))


def missing_variable(
    name: str, variables: dict[str, ScalarVariable], allowed: tuple[str, ...], role: str, path: Path
) -> FmuError:
    """Return the error of a mapped variable the FMU does not have, with close candidates."""
    if role.startswith("plant.parameters.kappa["):
        return FmuError(
            f"{path}: plant.kappa: the FMU has no parameter {name!r}; plant.kappa is for FMUs "
            "that expose kappa[i,j] parameters (the built-in arms). A vendor FMU's control "
            "direction is exactly what the controller does not need to know: leave plant.kappa "
            "out (the FMU's own gain parameters, if any, go under plant.parameters)"
        )
    fitting = [n for n, v in variables.items() if v.causality in allowed]
    close = difflib.get_close_matches(name, fitting, n=4, cutoff=0.4)
    hint = f"; close: {', '.join(close)}" if close else ""
    if role.startswith("plant.velocities"):
        hint += "; for an FMU without velocity outputs give plant.velocity_estimator"
    return FmuError(f"{path}: {role}: no variable {name!r}{hint}")


#: FMI 3.0's variable types by the FMI 2.0 type a mapping role asks for.
FMI3_TYPES = {
    "Float64": "Real", "Float32": "Real", "Int8": "Integer", "UInt8": "Integer",
    "Int16": "Integer", "UInt16": "Integer", "Int32": "Integer", "UInt32": "Integer",
    "Int64": "Integer", "UInt64": "Integer",
}  # fmt: skip


def fmi2_type(variable: ScalarVariable) -> str:
    """Return a variable's type as FMI 2.0 names it: FMI 3.0's Float64 is Real, Int32 Integer."""
    return FMI3_TYPES.get(variable.type, variable.type)


def variable_by_name(
    description: ModelDescription,
    name: str,
    causalities: Iterable[str],
    role: str,
    path: Path,
    types: tuple[str, ...] = ("Real",),
) -> ScalarVariable:
    """Find a Real variable by name and check its causality.

    FMI 3.0's types count as FMI 2.0's (:func:`fmi2_type`): a role that takes a
    Real takes a Float64 or Float32.

    Parameters
    ----------
    description : ModelDescription
        The FMU's model description.
    name : str
        FMI variable name.
    causalities : iterable of str
        Causalities the role allows.
    role : str
        The scenario field that names it (``"plant.inputs[0]"``...), for messages.
    path : Path
        FMU file, for messages.
    types : tuple of str, optional
        FMI types the role allows.

    Returns
    -------
    ScalarVariable

    Raises
    ------
    FmuError
        If it is missing (with close candidates), not Real, or of the wrong causality.
    """
    allowed = tuple(causalities)
    variables = {v.name: v for v in description.modelVariables}
    variable = variables.get(name)
    if variable is None:
        raise missing_variable(name, variables, allowed, role, path)
    if fmi2_type(variable) not in types:
        raise FmuError(f"{path}: {role}: {name!r} is {variable.type}, not {' or '.join(types)}")
    if variable.causality not in allowed:
        raise FmuError(
            f"{path}: {role}: {name!r} has causality {variable.causality}, "
            f"needs {' or '.join(allowed)}"
        )
    return variable
