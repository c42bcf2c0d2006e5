"""Load a scenario file and validate it into frozen dataclasses.

A scenario is one JSON experiment: the plant FMU and how the controller's
signals map onto it, the reference trajectory, the controller, the
simulation settings and what to write.  ``docs/scenario-format.md`` documents
every field.  The file is read as strict JSON (:mod:`fmu_ctrl.scenario.strict_json`).
Validation has two layers: the JSON Schema shipped beside this
module (types, ranges, unknown keys), then the cross-field checks that a
schema cannot express (joint counts, a missing FMU file, the output interval).
Every failure raises :class:`~fmu_ctrl.exceptions.ScenarioError` naming the
file and the field.
"""

import json
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from functools import cache
from importlib import resources
from pathlib import Path
from types import MappingProxyType
from typing import Any

import jsonschema
import numpy as np

from fmu_ctrl.controllers.deployment import Deployment
from fmu_ctrl.controllers.noise import MeasurementNoise
from fmu_ctrl.controllers.nussbaum import NUSSBAUM_FUNCTIONS
from fmu_ctrl.controllers.nussbaum_pid import NussbaumPIDGains
from fmu_ctrl.controllers.reference import SinusoidReference
from fmu_ctrl.exceptions import ScenarioError
from fmu_ctrl.fmu.archive import ArchiveLimits
from fmu_ctrl.scenario.baseline_config import (
    SIGN_SWITCHING_PID,
    BaselineConfig,
    baseline_from_document,
    check_controller,
    controller_type,
)
from fmu_ctrl.scenario.deployment_config import deployment_from_document, deployment_problem
from fmu_ctrl.scenario.builtin_name import (
    BUILTIN_PLANT,
    builtin_model_named,
)
from fmu_ctrl.scenario.strict_json import canonical_sha256, json_path, read_scenario_document
from fmu_ctrl.scenario.switching_config import (
    SwitchingConfig,
    check_switching,
    switching_from_document,
)

#: ``output.tracking_tolerance`` unless given [rad]: the bound of ``tracks`` in summary.json.
DEFAULT_TRACKING_TOLERANCE = 0.1
MODEL_EXCHANGE, CO_SIMULATION = "model_exchange", "co_simulation"
#: How messages name a scenario given as a dict (:func:`scenario_from_dict`), and its default name.
DICT_SOURCE, DICT_NAME = "<dict>", "scenario"
#: The top-level key editors read to find a file's schema: accepted and ignored.
SCHEMA_KEY = "$schema"


@dataclass(frozen=True)
class Signal:
    """One FMU variable mapped onto a controller signal.

    Attributes
    ----------
    name : str
        FMI variable name.
    scale : float
        Unit or sign factor: FMU input = scale * u; q = scale * FMU output.
    """

    name: str
    scale: float = 1.0


@dataclass(frozen=True)
class VelocityEstimator:
    """How q_dot is obtained when the FMU gives positions only.

    Attributes
    ----------
    kind : str
        ``"backward_difference"`` (sampled mode only) or ``"filtered_derivative"``,
        the first-order filter ``omega s / (s + omega)``.
    cutoff_hz : float
        Cut-off of the filtered derivative, Hz (``omega = 2 pi cutoff_hz``).
    """

    kind: str
    cutoff_hz: float = math.inf


@dataclass(frozen=True)
class PlantConfig:
    """Which FMU is the plant and how the controller's signals map onto it.

    Attributes
    ----------
    fmu : str
        An absolute FMU path, or ``"builtin:<Model>"`` for a model built from plant_fmu/.
    parameters : Mapping[str, float]
        Start values to set, by FMI variable name (kappa already expanded).
    inputs, positions : tuple of Signal
        FMU variables receiving u and giving q; one per joint.
    velocities : tuple of Signal
        FMU variables giving q_dot; empty when a velocity estimator is used.
    torques : tuple of Signal
        FMU variables giving the applied torque, recorded if present; may be empty.
    recorded : tuple of str
        Further FMU variables recorded by name (``output.plant_variables``), unscaled.
    interface : str or None
        ``"model_exchange"``, ``"co_simulation"``, or None to choose by mode.
    velocity_estimator : VelocityEstimator or None
        Set when q_dot comes from the positions.
    measurement_noise : MeasurementNoise or None
        Noise added to the measured q (sampled mode).
    fmi_version : int
        FMI version of the built-in plant, 2 or 3 (``plant.fmi_version``); 2 for an FMU file,
        whose version its model description gives.
    compile_sources : bool
        Compile a source-only FMU at load time (``plant.compile_sources``, ``--compile-sources``).
    """

    fmu: str
    parameters: Mapping[str, float]
    inputs: tuple[Signal, ...]
    positions: tuple[Signal, ...]
    velocities: tuple[Signal, ...]
    torques: tuple[Signal, ...]
    interface: str | None = None
    velocity_estimator: VelocityEstimator | None = None
    measurement_noise: MeasurementNoise | None = None
    archive_limits: ArchiveLimits = field(default_factory=ArchiveLimits)
    recorded: tuple[str, ...] = ()  # output.plant_variables: read at every results row
    fmi_version: int = 2
    compile_sources: bool = False

    @property
    def builtin_model(self) -> str | None:
        """Model name of a built-in plant, or None for an FMU file."""
        return builtin_model_named(self.fmu)


@dataclass(frozen=True)
class ControllerConfig:
    """The controller: the Nussbaum PID's design, a baseline's or the sign-switching PID's."""

    gains: NussbaumPIDGains | None
    nussbaum: str = "zeta2_cos"
    rbf_nodes: int = 20
    rbf_span: tuple[float, float] = (-12.5, 12.5)
    rbf_width: float = 1.0
    initial_zeta: float = 0.0
    type: str = "nussbaum_pid"
    baseline: BaselineConfig | None = None
    deployment: Deployment | None = None  # controller.deployment; None = layer off
    switching: SwitchingConfig | None = None  # controller.type "sign_switching_pid"


@dataclass(frozen=True)
class Limits:
    """Bounds that end a run as diverged, and the wall-clock budget."""

    max_abs_q: float = 1.0e3
    max_abs_u: float = 1.0e5
    max_zeta: float = 1.0e3
    max_wall_time: float = 600.0
    # Resource bounds checked before the run (fmu_ctrl/sim/limits.py, fmu_ctrl/fmu/archive.py).
    max_memory_mib: float = 4096.0
    max_fmu_steps: float = 1.0e9
    max_fmu_unpacked_mib: float = 1024.0
    max_fmu_entries: float = 10000.0


@dataclass(frozen=True)
class SimulationConfig:
    """How the closed loop is integrated and sampled.

    In ``"sampled"`` mode the controller runs every `period` seconds (forward
    Euler on its states, zero-order hold on u) and the plant is advanced between
    samples: a model-exchange FMU by scipy's ``dopri5`` restarted at each sample
    (with `rtol`, `atol`), a co-simulation FMU by `substeps` calls of doStep.
    `one_sample_delay` applies the command computed at a sample one period
    later (zero before the first), as a controller whose computation takes a
    period does, and as a master that steps every FMU before it transfers
    outputs (libcosim) runs the loop.  `controller_implementation` picks the
    Python controller or its compiled twin (``"auto"``: compiled when a C
    compiler is available).
    """

    stop_time: float
    mode: str = "continuous"
    period: float | None = None
    substeps: int = 1
    solver: str = "LSODA"
    rtol: float = 1.0e-6
    atol: float = 1.0e-8
    max_step: float = math.inf
    output_interval: float = 0.01
    one_sample_delay: bool = False
    controller_implementation: str = "auto"
    limits: Limits = field(default_factory=Limits)


@dataclass(frozen=True)
class OutputConfig:
    """Where results go and which files are written."""

    directory: Path
    csv: bool = True
    summary: bool = True
    figures: bool = True
    figure_formats: tuple[str, ...] = ("png",)
    dpi: float = 110.0
    tracking_tolerance: float = DEFAULT_TRACKING_TOLERANCE  # rad, summary.json's verdict
    formats: tuple[str, ...] = ("csv",)  # output.formats: "csv" (results.csv), "mat" (results.mat)


@dataclass(frozen=True)
class Scenario:
    """One validated experiment."""

    name: str
    source: str
    content_hash: str
    plant: PlantConfig
    reference: SinusoidReference
    controller: ControllerConfig
    simulation: SimulationConfig
    output: OutputConfig
    inertia_range: tuple[float, float] | None = None  # design.inertia_range, for check-gains

    @property
    def joints(self) -> int:
        """Number of joints n."""
        return self.reference.joints


@cache
def scenario_schema() -> dict[str, Any]:
    """Return the JSON Schema of scenario files shipped with the package.

    Returns
    -------
    dict
    """
    text = resources.files("fmu_ctrl.scenario").joinpath("scenario.schema.json").read_text("utf-8")
    return json.loads(text)


def load_scenario(path: str | Path, overrides: Mapping[str, Any] | None = None) -> Scenario:
    """Read, validate and convert the scenario file `path` (str or Path).

    Parameters
    ----------
    path : str or Path
        The scenario file; relative paths in it are relative to its folder.
    overrides : mapping of str to Any, optional
        Dotted path -> value, e.g. ``{"controller.gamma": 1.0, "plant.parameters.q0[1]": 0.5}``
        (the paths of a sweep file's ``set``), applied to the parsed file before it
        is validated (:mod:`fmu_ctrl.scenario.overrides`).

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError
        A missing, unreadable or invalid file, or a bad override, naming the field.
    """
    document = read_scenario_document(Path(path))
    return checked_scenario(overridden(document, overrides, str(path)), path)


def scenario_from_dict(
    document: Mapping[str, Any],
    base_dir: str | Path = ".",
    overrides: Mapping[str, Any] | None = None,
) -> Scenario:
    """Validate and convert a scenario given as a dict, as if read from a file in `base_dir`.

    Parameters
    ----------
    document : mapping
        The scenario, as its JSON file would parse (left unchanged).
    base_dir : str or Path
        The folder relative paths in it (``plant.fmu``) are relative to.
    overrides : mapping of str to Any, optional
        As for :func:`load_scenario`.

    Returns
    -------
    Scenario
        Named ``document["name"]``, else ``"scenario"``; messages name it ``<dict>``.

    Raises
    ------
    ScenarioError
        Naming the field.
    """
    from fmu_ctrl.scenario.overrides import json_value

    parsed = json_value(dict(document), DICT_SOURCE, "")
    path = Path(base_dir) / f"{DICT_NAME}.json"
    return checked_scenario(overridden(parsed, overrides, DICT_SOURCE), path, DICT_SOURCE)


def overridden(
    document: dict[str, Any], overrides: Mapping[str, Any] | None, source: str
) -> dict[str, Any]:
    """Return `document` with the API's `overrides` applied (itself when there are none)."""
    if not overrides:
        return document
    from fmu_ctrl.scenario.overrides import apply_overrides

    return apply_overrides(document, overrides, source, "overrides")


def checked_scenario(
    document: dict[str, Any], path: str | Path, source: str | None = None
) -> Scenario:
    """Validate and convert a document read from `path` (:func:`read_scenario_document`).

    Parameters
    ----------
    document : dict
        The parsed file.
    path : str or Path
        Where it was read: relative paths in it are relative to its folder.
    source : str, optional
        How messages name it (`path` unless given: ``<stdin>``, ``<dict>``).

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError
        The message names the field.
    """
    source = str(path) if source is None else source
    validate_document(document, source, Path(path))
    return scenario_from_document(document, Path(path), source)


def validate_document(document: dict[str, Any], source: str, path: Path | None = None) -> None:
    """Check a parsed document against the schema and the cross-field rules.

    Parameters
    ----------
    document : dict
        Parsed scenario.
    source : str
        File name for messages.
    path : Path, optional
        Where relative paths resolve from and the default name comes from (`source`).

    Raises
    ------
    ScenarioError
        On the first problem, in a deterministic order.
    """
    validator = jsonschema.Draft202012Validator(scenario_schema())
    errors = sorted(validator.iter_errors(document), key=schema_error_sort_key)
    if errors:
        raise schema_error_to_scenario_error(errors[0], source)
    check_cross_fields(document, source, Path(source) if path is None else path)


def schema_error_sort_key(error: jsonschema.ValidationError) -> tuple[str, str]:
    """Order schema errors by location so the first reported is always the same."""
    return (json_path(error.absolute_path), error.validator)


def schema_error_to_scenario_error(error: jsonschema.ValidationError, source: str) -> ScenarioError:
    """Turn a jsonschema error into a one-line ScenarioError naming the field."""
    where = json_path(error.absolute_path)
    if error.validator == "additionalProperties":
        allowed = set(error.schema.get("properties", {}))
        unknown = sorted(set(error.instance) - allowed)
        key = f"{where}.{unknown[0]}" if where else unknown[0]
        return ScenarioError(source, key, f"unknown key (allowed: {', '.join(sorted(allowed))})")
    if error.validator == "required":
        missing = [k for k in error.validator_value if k not in error.instance]
        key = f"{where}.{missing[0]}" if where else missing[0]
        return ScenarioError(source, key, "required key is missing")
    if error.validator == "pattern" and where == "name":  # the name becomes a folder
        return ScenarioError(
            source, where,
            f"{error.instance!r} is not a usable run name (letters, digits, _ . -, not only dots)",
        )  # fmt: skip
    if error.validator == "oneOf" and isinstance(error.instance, dict) and error.context:
        # A {"name", "scale"} object: report what is wrong inside it, not "no branch matched".
        branches = error.validator_value
        inner = [
            e for e in error.context if branches[e.relative_schema_path[0]].get("type") == "object"
        ]
        if inner:
            first = sorted(inner, key=schema_error_sort_key)[0]
            return schema_error_to_scenario_error(first, source)
    if error.validator == "oneOf":
        return ScenarioError(
            source, where, 'expected a variable name or {"name": ..., "scale": ...}'
        )
    if error.validator == "type":
        return ScenarioError(
            source, where, f"expected {error.validator_value}, got {json.dumps(error.instance)}"
        )
    return ScenarioError(source, where, error.message)


#: A run's name becomes a folder name: letters, digits, ``_.-``, not only dots (``..``).
RUN_NAME = re.compile(r"\A(?!\.+\Z)[A-Za-z0-9_.-]+\Z")


def check_cross_fields(document: dict[str, Any], source: str, path: Path) -> None:
    """Apply the rules the schema cannot express (`path`: where the document was read)."""
    if "name" not in document and not RUN_NAME.match(path.stem):
        raise ScenarioError(
            source, "name", f"the file name gives no usable run name ({path.stem!r}): "
            "set name (letters, digits, _ . -, not only dots)",
        )  # fmt: skip
    joints = len(document["reference"]["joints"])
    plant = document["plant"]
    kappa = plant.get("kappa")
    if kappa is not None and (len(kappa) != joints or any(len(row) != joints for row in kappa)):
        raise ScenarioError(source, "plant.kappa", f"must be {joints}x{joints} (one row per joint)")
    for key in ("inputs", "positions", "velocities", "torques"):
        names = plant.get(key)
        if names is not None and len(names) != joints:
            raise ScenarioError(
                source, f"plant.{key}", f"has {len(names)} names, the reference has {joints} joints"
            )
    check_plant_modes(document, source)
    check_controller(document, source)
    if controller_type(document) == SIGN_SWITCHING_PID:
        check_switching(document, source)
    check_deployment(document, source)
    name = document["controller"].get("nussbaum", "zeta2_cos")
    if name not in NUSSBAUM_FUNCTIONS:
        raise ScenarioError(
            source,
            "controller.nussbaum",
            f"unknown Nussbaum function {name!r} (known: {', '.join(NUSSBAUM_FUNCTIONS)})",
        )
    span = document["controller"].get("rbf", {}).get("center_span")
    if span is not None and not span[0] < span[1]:
        raise ScenarioError(source, "controller.rbf.center_span", "must be [low, high], low < high")
    simulation = document["simulation"]
    interval = simulation.get("output_interval", SimulationConfig.output_interval)
    if interval > simulation["stop_time"]:
        raise ScenarioError(
            source, "simulation.output_interval", "is longer than simulation.stop_time"
        )
    inertia = document.get("design", {}).get("inertia_range")
    if inertia is not None and not inertia[0] <= inertia[1]:
        raise ScenarioError(
            source, "design.inertia_range", "must be [m_min, m_max], m_min <= m_max"
        )
    fmu = plant["fmu"]
    model = builtin_model_named(fmu)
    if model == "":
        raise ScenarioError(source, "plant.fmu", "name the model: builtin:<Model>")
    is_builtin = model is not None
    if not is_builtin and not resolve_relative(path, fmu).is_file():
        raise ScenarioError(source, "plant.fmu", f"no such FMU file: {fmu}")
    if not is_builtin and "fmi_version" in plant:
        raise ScenarioError(
            source, "plant.fmi_version", "is for the built-in plant; an FMU file's FMI version "
            "is the one its modelDescription.xml declares",
        )  # fmt: skip


def check_plant_modes(document: dict[str, Any], source: str) -> None:
    """Check the interface, the velocity source and the sampling settings fit together."""
    plant, simulation = document["plant"], document["simulation"]
    mode = simulation.get("mode", "continuous")
    estimator = plant.get("velocity_estimator")
    if estimator is not None and "velocities" in plant:
        raise ScenarioError(
            source, "plant.velocity_estimator", "give either plant.velocities or an estimator"
        )
    if estimator is not None and estimator["type"] == "filtered_derivative":
        if "cutoff_hz" not in estimator:
            raise ScenarioError(
                source, "plant.velocity_estimator.cutoff_hz", "required key is missing"
            )
    if mode == "continuous":
        if "measurement_noise" in plant:
            raise ScenarioError(
                source, "plant.measurement_noise", 'needs simulation.mode "sampled"'
            )
        if plant.get("interface") == CO_SIMULATION:
            raise ScenarioError(
                source, "plant.interface", 'co_simulation needs simulation.mode "sampled"'
            )
        if estimator is not None and estimator["type"] == "backward_difference":
            raise ScenarioError(
                source, "plant.velocity_estimator.type", "backward_difference needs sampled mode"
            )
        for key in ("period", "substeps"):
            if key in simulation:
                raise ScenarioError(source, f"simulation.{key}", "only for sampled mode")
        return
    period = simulation.get("period")
    if period is None:
        raise ScenarioError(source, "simulation.period", "required key is missing")
    if period > simulation["stop_time"]:
        raise ScenarioError(source, "simulation.period", "is longer than simulation.stop_time")
    interval = simulation.get("output_interval", SimulationConfig.output_interval)
    ratio = interval / period
    if abs(ratio - round(ratio)) > 1e-9 * ratio:
        raise ScenarioError(
            source,
            "simulation.output_interval",
            f"must be a whole multiple of the period {period:g}",
        )


def check_deployment(document: dict[str, Any], source: str) -> None:
    """Check that a ``controller.deployment`` block fits the rest of the scenario."""
    block = document["controller"].get("deployment")
    if block is None:
        return
    if "zeta_dead_zone" in block and "zeta_dead_zone" in document["controller"]:
        raise ScenarioError(
            source, "controller.zeta_dead_zone", "is the same dead zone as "
            "controller.deployment.zeta_dead_zone: give one of the two",
        )  # fmt: skip
    fmu = document["plant"]["fmu"]
    builtin = builtin_model_named(fmu) is not None
    problem = deployment_problem(
        block,
        len(document["reference"]["joints"]),
        document["simulation"].get("mode", "continuous") == "sampled",
        builtin or "inertia_range" in document.get("design", {}),
    )
    if problem is not None:
        key, why = problem
        raise ScenarioError(source, ".".join(filter(None, ("controller.deployment", key))), why)


def resolve_relative(scenario_path: Path, name: str) -> Path:
    """Resolve a path written in a scenario relative to the scenario's folder."""
    path = Path(name).expanduser()
    return path if path.is_absolute() else (scenario_path.parent / path).resolve()


def scenario_from_document(document: dict[str, Any], path: Path, source: str) -> Scenario:
    """Convert a validated document into a :class:`Scenario`."""
    name = document.get("name", path.stem)
    output = document.get("output", {})
    simulation = simulation_from_document(document["simulation"])
    plant = plant_from_document(document["plant"], len(document["reference"]["joints"]), path)
    limits = archive_limits(simulation.limits)
    recorded = tuple(output.get("plant_variables", ()))
    return Scenario(
        name=name,
        source=source,
        content_hash=content_hash(document),
        plant=replace(plant, archive_limits=limits, recorded=recorded),
        reference=reference_from_document(document["reference"]),
        controller=dead_zone_in_layer(controller_from_document(document)),
        simulation=simulation,
        output=OutputConfig(
            directory=Path(output.get("directory", f"results/{name}")),
            csv=output.get("csv", True),
            summary=output.get("summary", True),
            figures=output.get("figures", True),
            tracking_tolerance=float(output.get("tracking_tolerance", DEFAULT_TRACKING_TOLERANCE)),
            formats=tuple(output.get("formats", ("csv",))),
            **figure_options(output),
        ),
        inertia_range=design_inertia_range(document),
    )


def archive_limits(limits: Limits) -> ArchiveLimits:
    """Return the FMU archive's size bounds from ``simulation.limits``."""
    return ArchiveLimits(limits.max_fmu_unpacked_mib, int(limits.max_fmu_entries))


def figure_options(output: dict[str, Any]) -> dict[str, Any]:
    """Return the OutputConfig fields of ``output.figure_format`` and ``output.dpi`` if given."""
    options: dict[str, Any] = {}
    formats = output.get("figure_format")
    if formats is not None:
        options["figure_formats"] = (formats,) if isinstance(formats, str) else tuple(formats)
    if "dpi" in output:
        options["dpi"] = float(output["dpi"])
    return options


def design_inertia_range(document: dict[str, Any]) -> tuple[float, float] | None:
    """Return ``design.inertia_range`` as a pair of floats, None when absent."""
    inertia = document.get("design", {}).get("inertia_range")
    return (float(inertia[0]), float(inertia[1])) if inertia is not None else None


def content_hash(document: dict[str, Any]) -> str:
    """Return the sha256 of the document's canonical JSON (key order and spacing ignored).

    A top-level ``"$schema"`` (the editor's pointer to the schema) is not content.
    """
    return canonical_sha256({k: v for k, v in document.items() if k != SCHEMA_KEY})


def joint_names(prefix: str, joints: int) -> list[str]:
    """Return FMI array-style names ``prefix[1] .. prefix[n]``."""
    return [f"{prefix}[{i}]" for i in range(1, joints + 1)]


def signals_from_document(entries: list[Any]) -> tuple[Signal, ...]:
    """Return signals from a list of names or ``{"name", "scale"}`` objects."""
    return tuple(
        Signal(e) if isinstance(e, str) else Signal(e["name"], float(e.get("scale", 1.0)))
        for e in entries
    )


def plant_from_document(plant: dict[str, Any], joints: int, path: Path) -> PlantConfig:
    """Build the plant configuration, expanding kappa into ``kappa[i,j]`` parameters."""
    parameters = {k: float(v) for k, v in plant.get("parameters", {}).items()}
    for i, row in enumerate(plant.get("kappa", [])):
        for j, value in enumerate(row):
            parameters[f"kappa[{i + 1},{j + 1}]"] = float(value)
    model = builtin_model_named(plant["fmu"])
    builtin = model is not None
    fmu = f"{BUILTIN_PLANT}:{model}" if builtin else plant["fmu"]
    estimator = plant.get("velocity_estimator")
    default_velocities = [] if estimator else joint_names("qd", joints)
    return PlantConfig(
        fmu=fmu if builtin else str(resolve_relative(path, fmu)),
        parameters=MappingProxyType(parameters),
        inputs=signals_from_document(plant.get("inputs", joint_names("u", joints))),
        positions=signals_from_document(plant.get("positions", joint_names("q", joints))),
        velocities=signals_from_document(plant.get("velocities", default_velocities)),
        torques=signals_from_document(
            plant.get("torques", joint_names("tau", joints) if builtin else [])
        ),
        interface=plant.get("interface"),
        velocity_estimator=(
            VelocityEstimator(estimator["type"], float(estimator.get("cutoff_hz", math.inf)))
            if estimator
            else None
        ),
        measurement_noise=(
            MeasurementNoise(float(noise["std"]), int(noise.get("seed", 0)))
            if (noise := plant.get("measurement_noise"))
            else None
        ),
        fmi_version=int(plant.get("fmi_version", 2)),
        compile_sources=bool(plant.get("compile_sources", False)),
    )


def reference_from_document(reference: dict[str, Any]) -> SinusoidReference:
    """Build the per-joint sinusoid reference."""
    joints = reference["joints"]

    def column(key: str) -> np.ndarray:
        return np.array([float(j.get(key, 0.0)) for j in joints])

    return SinusoidReference(
        amplitude=column("amplitude"),
        angular_frequency=column("angular_frequency"),
        phase=column("phase"),
        offset=column("offset"),
    )


def controller_from_document(document: dict[str, Any]) -> ControllerConfig:
    """Build the controller configuration (a baseline's: see :mod:`.baseline_config`)."""
    controller = document["controller"]
    joints = len(document["reference"]["joints"])
    if controller_type(document) == SIGN_SWITCHING_PID:
        return ControllerConfig(
            gains=None,
            type=SIGN_SWITCHING_PID,
            switching=switching_from_document(controller),
            deployment=deployment_from_document(controller.get("deployment"), joints),
        )
    baseline = baseline_from_document(document)
    if baseline is not None:
        return ControllerConfig(gains=None, type=baseline.type, baseline=baseline)
    rbf = controller.get("rbf", {})
    defaults = ControllerConfig(gains=None)  # type: ignore[arg-type]
    return ControllerConfig(
        gains=NussbaumPIDGains(
            gamma=float(controller["gamma"]),
            k_delta=float(controller["k_delta"]),
            alpha=float(controller["alpha"]),
            adaptation_gain=float(controller["adaptation_gain"]),
            sigma=float(controller["sigma"]),
            zeta_dead_zone=float(controller.get("zeta_dead_zone", 0.0)),
        ),
        nussbaum=controller.get("nussbaum", defaults.nussbaum),
        rbf_nodes=int(rbf.get("nodes", defaults.rbf_nodes)),
        rbf_span=tuple(float(v) for v in rbf.get("center_span", defaults.rbf_span)),
        rbf_width=float(rbf.get("width", defaults.rbf_width)),
        initial_zeta=float(controller.get("initial_zeta", defaults.initial_zeta)),
        deployment=deployment_from_document(controller.get("deployment"), joints),
    )


def dead_zone_in_layer(config: ControllerConfig) -> ControllerConfig:
    """Move ``controller.zeta_dead_zone`` to the deployment layer, when there is one.

    One dead zone (docs/theory.md §2.8), applied in one place: with the layer
    on, by the layer, after its anti-windup scaling of zeta's rate, as its own
    ``zeta_dead_zone`` is (check_deployment refuses both keys at once).
    """
    delta = config.gains.zeta_dead_zone if config.gains is not None else 0.0
    if config.deployment is None or not delta:
        return config
    return replace(
        config,
        gains=replace(config.gains, zeta_dead_zone=0.0),
        deployment=replace(config.deployment, zeta_dead_zone=delta),
    )


NON_NUMERIC_SIMULATION_KEYS = ("one_sample_delay", "controller_implementation")


def simulation_from_document(simulation: dict[str, Any]) -> SimulationConfig:
    """Build the simulation configuration, filling defaults."""
    given = {
        k: (v if k in ("mode", "solver", "substeps", *NON_NUMERIC_SIMULATION_KEYS) else float(v))
        for k, v in simulation.items()
        if k != "limits"
    }
    limits = Limits(**{k: float(v) for k, v in simulation.get("limits", {}).items()})
    return SimulationConfig(**given, limits=limits)
