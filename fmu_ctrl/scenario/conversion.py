"""Converting a validated scenario document into a :class:`~fmu_ctrl.scenario.config.Scenario`.

Defaults are filled here, relative paths resolved against the scenario's
folder, ``plant.kappa`` expanded into the built-in arm's ``kappa[i,j]``
parameters, and the content hash taken (:func:`content_hash`, key order and
spacing ignored).  The document was checked first (:mod:`fmu_ctrl.scenario.checks`).
"""

import math
from dataclasses import replace
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from fmu_ctrl.controllers.noise import MeasurementNoise
from fmu_ctrl.controllers.nussbaum_pid import NussbaumPIDGains
from fmu_ctrl.controllers.reference import Reference, SinusoidReference
from fmu_ctrl.fmu.archive import ArchiveLimits
from fmu_ctrl.scenario import config
from fmu_ctrl.scenario.baseline_config import (
    SIGN_SWITCHING_PID,
    baseline_from_document,
    controller_type,
)
from fmu_ctrl.scenario.builtin_name import BUILTIN_PLANT, builtin_model_named
from fmu_ctrl.scenario.config import DEFAULT_TRACKING_TOLERANCE, SCHEMA_KEY
from fmu_ctrl.scenario.deployment_config import deployment_from_document
from fmu_ctrl.scenario.inputs_config import (
    disturbance_table,
    is_table,
    reference_table,
    with_joints,
)
from fmu_ctrl.scenario.strict_json import canonical_sha256
from fmu_ctrl.scenario.switching_config import switching_from_document


def resolve_relative(scenario_path: Path, name: str) -> Path:
    """Resolve a path written in a scenario relative to the scenario's folder."""
    path = Path(name).expanduser()
    return path if path.is_absolute() else (scenario_path.parent / path).resolve()


def scenario_from_document(document: dict[str, Any], path: Path, source: str) -> config.Scenario:
    """Convert a validated document into a :class:`Scenario`."""
    name = document.get("name", path.stem)
    output = document.get("output", {})
    simulation = simulation_from_document(document["simulation"])
    reference = scenario_reference(document, source, path)
    counted = with_joints(document, reference.joints)  # n from a table's columns too
    plant = plant_from_document(document["plant"], reference.joints, path)
    limits = archive_limits(simulation.limits)
    recorded = tuple(output.get("plant_variables", ()))
    return config.Scenario(
        name=name,
        source=source,
        content_hash=content_hash(document),
        plant=replace(plant, archive_limits=limits, recorded=recorded),
        reference=reference,
        controller=dead_zone_in_layer(controller_from_document(counted)),
        simulation=simulation,
        output=config.OutputConfig(
            directory=Path(output.get("directory", f"results/{name}")),
            csv=output.get("csv", True),
            summary=output.get("summary", True),
            figures=output.get("figures", True),
            tracking_tolerance=float(output.get("tracking_tolerance", DEFAULT_TRACKING_TOLERANCE)),
            formats=tuple(output.get("formats", ("csv",))),
            **figure_options(output),
        ),
        inertia_range=design_inertia_range(document),
        disturbance=disturbance_table(document, source, path, reference.joints),
    )


def archive_limits(limits: config.Limits) -> ArchiveLimits:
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


def signals_from_document(entries: list[Any]) -> tuple[config.Signal, ...]:
    """Return signals from a list of names or ``{"name", "scale"}`` objects."""
    return tuple(
        config.Signal(e)
        if isinstance(e, str)
        else config.Signal(e["name"], float(e.get("scale", 1.0)))
        for e in entries
    )


def plant_from_document(plant: dict[str, Any], joints: int, path: Path) -> config.PlantConfig:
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
    return config.PlantConfig(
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
            config.VelocityEstimator(estimator["type"], float(estimator.get("cutoff_hz", math.inf)))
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
        start_positions=signals_from_document(plant.get("start_positions", [])),
    )


def scenario_reference(document: dict[str, Any], source: str, path: Path) -> Reference:
    """Build the reference: a table's (:mod:`.inputs_config`) or the sinusoid's."""
    if is_table(document["reference"]):
        return reference_table(document, source, path)
    return reference_from_document(document["reference"])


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


def controller_from_document(document: dict[str, Any]) -> config.ControllerConfig:
    """Build the controller configuration (a baseline's: see :mod:`.baseline_config`)."""
    controller = document["controller"]
    joints = len(document["reference"]["joints"])
    if controller_type(document) == SIGN_SWITCHING_PID:
        return config.ControllerConfig(
            gains=None,
            type=SIGN_SWITCHING_PID,
            switching=switching_from_document(controller),
            deployment=deployment_from_document(controller.get("deployment"), joints),
        )
    baseline = baseline_from_document(document)
    if baseline is not None:
        return config.ControllerConfig(gains=None, type=baseline.type, baseline=baseline)
    rbf = controller.get("rbf", {})
    defaults = config.ControllerConfig(gains=None)  # type: ignore[arg-type]
    return config.ControllerConfig(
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


def dead_zone_in_layer(controller: config.ControllerConfig) -> config.ControllerConfig:
    """Move ``controller.zeta_dead_zone`` to the deployment layer, when there is one.

    One dead zone (docs/theory.md §2.8), applied in one place: with the layer
    on, by the layer, after its anti-windup scaling of zeta's rate, as its own
    ``zeta_dead_zone`` is (check_deployment refuses both keys at once).
    """
    delta = controller.gains.zeta_dead_zone if controller.gains is not None else 0.0
    if controller.deployment is None or not delta:
        return controller
    return replace(
        controller,
        gains=replace(controller.gains, zeta_dead_zone=0.0),
        deployment=replace(controller.deployment, zeta_dead_zone=delta),
    )


NON_NUMERIC_SIMULATION_KEYS = ("one_sample_delay", "controller_implementation")


def simulation_from_document(simulation: dict[str, Any]) -> config.SimulationConfig:
    """Build the simulation configuration, filling defaults."""
    given = {
        k: (v if k in ("mode", "solver", "substeps", *NON_NUMERIC_SIMULATION_KEYS) else float(v))
        for k, v in simulation.items()
        if k != "limits"
    }
    limits = config.Limits(**{k: float(v) for k, v in simulation.get("limits", {}).items()})
    return config.SimulationConfig(**given, limits=limits)
