"""Validating a scenario document: the JSON Schema, then the rules a schema cannot express.

:func:`validate_document` checks a parsed document against the schema shipped
beside this module (types, ranges, unknown keys; the first error by location,
as one :class:`~fmu_ctrl.exceptions.ScenarioError` naming the field) and then
the cross-field rules (joint counts, a missing FMU file, the output interval,
the sampled mode's settings, the controller's and the deployment layer's keys).
"""

import json
import re
from functools import cache
from importlib import resources
from pathlib import Path
from typing import Any

import jsonschema

from fmu_ctrl.controllers.nussbaum import NUSSBAUM_FUNCTIONS
from fmu_ctrl.exceptions import ScenarioError
from fmu_ctrl.scenario.baseline_config import SIGN_SWITCHING_PID, check_controller, controller_type
from fmu_ctrl.scenario.builtin_name import builtin_model_named
from fmu_ctrl.scenario.config import CO_SIMULATION, SimulationConfig
from fmu_ctrl.scenario.conversion import resolve_relative
from fmu_ctrl.scenario.deployment_config import deployment_problem
from fmu_ctrl.scenario.inputs_config import checked_table_inputs
from fmu_ctrl.scenario.strict_json import json_path
from fmu_ctrl.scenario.switching_config import check_switching


@cache
def scenario_schema() -> dict[str, Any]:
    """Return the JSON Schema of scenario files shipped with the package.

    Returns
    -------
    dict
    """
    text = resources.files("fmu_ctrl.scenario").joinpath("scenario.schema.json").read_text("utf-8")
    return json.loads(text)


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
    path = Path(source) if path is None else path
    check_cross_fields(checked_table_inputs(document, source, path), source, path)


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
