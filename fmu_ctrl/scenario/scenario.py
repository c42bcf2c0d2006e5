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

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from fmu_ctrl.scenario.builtin_name import BUILTIN_DEFAULT_MODEL, BUILTIN_PLANT
from fmu_ctrl.scenario.checks import (
    scenario_schema,
    schema_error_sort_key,
    schema_error_to_scenario_error,
    validate_document,
)
from fmu_ctrl.scenario.config import (
    CO_SIMULATION,
    DEFAULT_TRACKING_TOLERANCE,
    DICT_NAME,
    DICT_SOURCE,
    MODEL_EXCHANGE,
    ControllerConfig,
    Limits,
    OutputConfig,
    PlantConfig,
    Scenario,
    Signal,
    SimulationConfig,
    VelocityEstimator,
)
from fmu_ctrl.scenario.conversion import (
    archive_limits,
    content_hash,
    resolve_relative,
    scenario_from_document,
)
from fmu_ctrl.scenario.strict_json import read_scenario_document

#: The scenario's one entry point: loading and checking here, the pieces from the
#: modules named in the docstring (imported from here by the rest of the package).
__all__ = [
    "BUILTIN_DEFAULT_MODEL", "BUILTIN_PLANT", "CO_SIMULATION", "DEFAULT_TRACKING_TOLERANCE",
    "MODEL_EXCHANGE", "ControllerConfig", "Limits", "OutputConfig", "PlantConfig", "Scenario",
    "Signal", "SimulationConfig", "VelocityEstimator", "archive_limits", "checked_scenario",
    "content_hash", "load_scenario", "resolve_relative", "scenario_from_dict",
    "scenario_from_document", "scenario_schema", "schema_error_sort_key",
    "schema_error_to_scenario_error", "validate_document",
]  # fmt: skip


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
        Not yet checked against what a run can afford (:func:`fmu_ctrl.sim.limits.ready_to_run`).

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
