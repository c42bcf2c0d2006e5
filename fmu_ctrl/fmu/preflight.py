"""Preflight: find the plant FMU, check its archive, read what it offers, once.

:func:`resolve_fmu` is the one place a plant FMU is looked at before it is
loaded: the archive is checked (:func:`fmu_ctrl.fmu.archive.check_fmu_archive`:
fmpy must never open, parse or extract an unsafe zip), the model description
parsed and the file hashed once, and the :class:`ResolvedFmu` is handed on to
the runtime wrapper (:mod:`fmu_ctrl.fmu.plant`) and to the isolation parent.  The
same functions serve ``fmu-ctrl inspect`` (:func:`read_interface`) and the
mapping checks (:func:`chosen_interface`, :func:`variable_by_name`).
"""

import difflib
import hashlib
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

from fmpy import read_model_description
from fmpy.model_description import ModelDescription, ScalarVariable, Unit

from fmu_ctrl.exceptions import FmuError
from fmu_ctrl.fmu.archive import ArchiveFacts, check_fmu_archive
from fmu_ctrl.fmu.interface import FmuInterface, FmuUnit, FmuVariable
from fmu_ctrl.fmu.units import SI_BASE_UNITS, TORQUE, command_unit_label
from fmu_ctrl.scenario.scenario import CO_SIMULATION, MODEL_EXCHANGE, PlantConfig


@dataclass(frozen=True)
class FmuIdentity:
    """What identifies the plant a run used, for the summary."""

    path: str
    model_name: str
    guid: str
    sha256: str
    interface: str = ""  # the FMI interface driven; "" when not known (a crashed child)
    fmi_version: str = ""  # the model description's fmiVersion ("2.0", "3.0")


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


def file_sha256(path: Path) -> str:
    """Return the hex sha256 of a file."""
    digest = hashlib.sha256()
    with path.open("rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def model_description_of(path: Path) -> ModelDescription:
    """Read an FMU's model description, turning fmpy's failures into one-line errors.

    The archive is checked first (:func:`fmu_ctrl.fmu.archive.check_fmu_archive`):
    fmpy must never open, parse or extract an unsafe zip.

    Parameters
    ----------
    path : Path
        The FMU file.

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
    identity = FmuIdentity(
        str(path), description.modelName, description.guid, file_sha256(path),
        fmi_version=description.fmiVersion,
    )  # fmt: skip
    libraries: dict[str, Path] = {}
    if not archive.binaries:  # only with compile_sources: the archive check refuses otherwise
        from fmu_ctrl.fmu.sources import compiled_libraries

        libraries = compiled_libraries(path, description, identity.sha256)
    return ResolvedFmu(path, archive, description, identity, libraries)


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
    units = {t.name: t.unit for t in d.typeDefinitions}

    def variable(v: ScalarVariable) -> FmuVariable:
        unit = v.unit or (units.get(v.declaredType.name) if v.declaredType else None)
        start, text = v.start or "", v.description or ""
        return FmuVariable(v.name, v.causality, v.variability, v.type, unit or "", start, text)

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


def mapped_command_unit(path: Path, config: PlantConfig) -> str:
    """Return the unit of u the mapping gives it: the inputs' declared units and scales.

    Parameters
    ----------
    path : Path
        The plant FMU file.
    config : PlantConfig

    Returns
    -------
    str
        For axis labels, e.g. ``"N.m"``; see :func:`fmu_ctrl.fmu.units.command_unit_label`.
    """
    interface = read_interface(path)
    variables = {v.name: v for v in interface.variables}
    units, scales = [], []
    for signal in config.inputs:
        v = variables.get(signal.name)
        unit = interface.unit_of(v) if v is not None else None
        if unit is not None and unit.exponents == TORQUE and unit.factor is not None:
            # A torque input's mapping makes u a joint torque in N.m, whatever else the
            # scale does at the FMU (kN.m, a motor torque behind a gear N: 1/N).
            units.append("N.m")
            scales.append(1.0)
        else:
            units.append(v.unit if v is not None else "")
            scales.append(signal.scale)
    return command_unit_label(units, scales)


def chosen_interface(
    description: ModelDescription, config: PlantConfig, mode: str, path: Path
) -> str:
    """Return the FMI interface to use: the requested one, else the mode's natural one.

    Continuous mode integrates the FMU's states with the controller's, so it
    needs model exchange; sampled mode takes model exchange when the FMU has it,
    else co-simulation.
    """
    has = {MODEL_EXCHANGE: description.modelExchange, CO_SIMULATION: description.coSimulation}
    offered = [name for name, element in has.items() if element is not None]
    wanted = config.interface
    if wanted is None:
        wanted = (
            MODEL_EXCHANGE if mode == "continuous" or MODEL_EXCHANGE in offered else CO_SIMULATION
        )
    if wanted not in offered:
        raise FmuError(
            f"{path}: has no {wanted} interface (offers: {', '.join(offered) or 'none'})"
        )
    if mode == "continuous" and wanted != MODEL_EXCHANGE:
        raise FmuError(f"{path}: continuous mode needs the model_exchange interface")
    return wanted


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
    if variable is None and role.startswith("plant.parameters.kappa["):
        raise FmuError(
            f"{path}: plant.kappa: the FMU has no parameter {name!r}; plant.kappa is for FMUs "
            "that expose kappa[i,j] parameters (the built-in arms). A vendor FMU's control "
            "direction is exactly what the controller does not need to know: leave plant.kappa "
            "out (the FMU's own gain parameters, if any, go under plant.parameters)"
        )
    if variable is None:
        fitting = [n for n, v in variables.items() if v.causality in allowed]
        close = difflib.get_close_matches(name, fitting, n=4, cutoff=0.4)
        hint = f"; close: {', '.join(close)}" if close else ""
        if role.startswith("plant.velocities"):
            hint += "; for an FMU without velocity outputs give plant.velocity_estimator"
        raise FmuError(f"{path}: {role}: no variable {name!r}{hint}")
    if fmi2_type(variable) not in types:
        raise FmuError(f"{path}: {role}: {name!r} is {variable.type}, not {' or '.join(types)}")
    if variable.causality not in allowed:
        raise FmuError(
            f"{path}: {role}: {name!r} has causality {variable.causality}, "
            f"needs {' or '.join(allowed)}"
        )
    return variable
