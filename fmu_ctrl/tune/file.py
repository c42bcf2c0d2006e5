"""Read a tuning file (``TUNE.json``, docs/tuning.md) into a checked :class:`TuneFile`.

The file is read with the scenario reader's strict JSON and checked against
``tune.schema.json``; its two scenario sets (``study`` and ``held_out``) are
sweeps, a file relative to the tuning file or an inline sweep object, read and
expanded by the sweep reader (so their errors are a sweep's); every parameter
is then tried at its bounds in every study scenario, so a path the scenarios
refuse or a bound outside a field's range is bad input before the first trial.
"""

import copy
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cache
from importlib import resources
from pathlib import Path
from typing import Any

import jsonschema

from fmu_ctrl.exceptions import ScenarioError
from fmu_ctrl.scenario.scenario import schema_error_sort_key, schema_error_to_scenario_error
from fmu_ctrl.scenario.strict_json import json_path, read_scenario_document
from fmu_ctrl.sweep.file import MAX_RUNS, Sweep, load_sweep, sweep_from_document

SAMPLERS = ("tpe", "cmaes", "random")
DEFAULT_PENALTY = 1000.0
#: What a oneOf error says, by the field it is at (the first part of its path).
ONE_OF_HINTS = {
    "parameters": "expected [low, high], {low, high, log, integer} or {choices: [...]}",
    "study": "expected a sweep file name or a sweep object",
    "held_out": "expected a sweep file name or a sweep object",
}


@dataclass(frozen=True)
class Parameter:
    """One tuned scenario path: a float or integer range (log scale or not), or choices."""

    path: str
    low: float | None = None
    high: float | None = None
    log: bool = False
    integer: bool = False
    choices: tuple[Any, ...] | None = None

    @property
    def categorical(self) -> bool:
        """Whether the parameter is a choice among values (CMA-ES cannot take one)."""
        return self.choices is not None

    def corners(self) -> tuple[Any, ...]:
        """Return the values a bounds check tries: both ends, or every choice."""
        if self.choices is not None:
            return self.choices
        if self.integer:
            return (int(self.low), int(self.high))
        return (float(self.low), float(self.high))


@dataclass(frozen=True)
class TuneFile:
    """A checked tuning file; ``study`` and ``held_out`` as given (expanded per trial)."""

    name: str
    path: Path
    source: str
    study: str | dict[str, Any]
    held_out: str | dict[str, Any]
    parameters: tuple[Parameter, ...]
    metric: str
    aggregate: str
    penalty: float
    constraints: dict[str, Any]
    sampler: str
    seed: int
    startup_trials: int | None
    trials: int
    batch: int
    storage: str

    def fingerprint(self) -> str:
        """Return what a resumed study must share with this file, as JSON.

        All but ``trials``, and the run ids (content hashes) of both scenario
        sets, so an edited sweep or scenario file the sets name counts too.
        """
        fields = {k: v for k, v in self.__dict__.items() if k not in ("trials", "path", "source")}
        fields["parameters"] = [p.__dict__ for p in self.parameters]
        for which in ("study", "held_out"):
            fields[which] = [run.run_id for run in scenario_set(self, which, {}).runs]
        return json.dumps(fields, sort_keys=True, default=str)


@cache
def tune_schema() -> dict[str, Any]:
    """Return the JSON Schema of tuning files shipped with the package."""
    text = resources.files("fmu_ctrl.tune").joinpath("tune.schema.json").read_text("utf-8")
    return json.loads(text)


def load_tune(path: str | Path) -> TuneFile:
    """Read, validate and check a tuning file.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    TuneFile

    Raises
    ------
    ScenarioError
        One line naming the tuning file (or the sweep or scenario file it names) and the field.
    """
    path = Path(path)
    source = str(path)
    document = read_scenario_document(path)
    errors = sorted(
        jsonschema.Draft202012Validator(tune_schema()).iter_errors(document),
        key=schema_error_sort_key,
    )
    if errors:
        raise schema_error(errors[0], source)
    sampler = document.get("sampler", {})
    tune = TuneFile(
        name=document.get("name", path.stem), path=path, source=source,
        study=document["study"], held_out=document["held_out"],
        parameters=tuple(parameter(p, spec, source) for p, spec in document["parameters"].items()),
        metric=document["objective"]["metric"],
        aggregate=document["objective"].get("aggregate", "max"),
        penalty=float(document["objective"].get("penalty", DEFAULT_PENALTY)),
        constraints={"status_ok": True, "tracks": True} | document.get("constraints", {}),
        sampler=sampler.get("type", "tpe"), seed=sampler.get("seed", 0),
        startup_trials=sampler.get("startup_trials"), trials=document["trials"],
        batch=document.get("batch", 4), storage=document.get("storage", "journal"),
    )  # fmt: skip
    check_sampler(tune)
    check_trials(tune, tune.trials, "trials")
    check_at_bounds(tune)
    return tune


def schema_error(error: jsonschema.ValidationError, source: str) -> ScenarioError:
    """Return a schema error as one line naming the field (tuning-file wording for oneOf)."""
    where = json_path(error.absolute_path)
    head = where.split(".")[0]
    if error.validator == "oneOf" and head in ONE_OF_HINTS:
        inner = [e for e in error.context or () if e.validator not in ("type", "oneOf", "required")]
        if head == "parameters" and isinstance(error.instance, dict) and inner:
            return schema_error(sorted(inner, key=schema_error_sort_key)[0], source)
        return ScenarioError(source, where, ONE_OF_HINTS[head])
    return schema_error_to_scenario_error(error, source)


def parameter(path: str, spec: Any, source: str) -> Parameter:
    """Return one parameter, checking its range (low < high, log scale above zero)."""
    where = f"parameters.{path}"
    if isinstance(spec, dict) and "choices" in spec:
        choices = spec["choices"]
        if len({json.dumps(c) for c in choices}) != len(choices):
            raise ScenarioError(source, f"{where}.choices", "a value is given twice")
        return Parameter(path, choices=tuple(choices))
    low, high = spec if isinstance(spec, list) else (spec["low"], spec["high"])
    log = isinstance(spec, dict) and spec.get("log", False)
    integer = isinstance(spec, dict) and spec.get("integer", False)
    if not low < high:
        raise ScenarioError(source, where, f"must be low < high, got [{low:g}, {high:g}]")
    if log and low <= 0:
        raise ScenarioError(source, where, "a log scale needs low > 0")
    if integer and not (float(low).is_integer() and float(high).is_integer()):
        raise ScenarioError(source, where, "an integer parameter needs integer bounds")
    if not all(math.isfinite(v) and abs(v) < 1e300 for v in (low, high)):
        raise ScenarioError(source, where, "bounds must be finite numbers below 1e300")
    return Parameter(path, float(low), float(high), bool(log), bool(integer))


def check_sampler(tune: TuneFile) -> None:
    """Refuse what the chosen sampler cannot take (CMA-ES: choices, a single parameter)."""
    if tune.sampler != "cmaes":
        return
    for p in tune.parameters:
        if p.categorical:
            raise ScenarioError(
                tune.source, f"parameters.{p.path}",
                "CMA-ES (sampler.type cmaes) takes no categorical parameter: use tpe or random",
            )  # fmt: skip
    if len(tune.parameters) < 2:
        raise ScenarioError(
            tune.source, "parameters",
            "CMA-ES (sampler.type cmaes) needs at least 2 parameters: use tpe or random",
        )  # fmt: skip


def check_trials(tune: TuneFile, trials: int, where: str) -> None:
    """Refuse a trial count that is not whole batches, or one that makes too many runs.

    Whole batches: a resumed study then asks the batches an uninterrupted one asks.
    """
    if trials % tune.batch:
        raise ScenarioError(
            tune.source, where,
            f"{trials} is not a multiple of batch ({tune.batch}): a study runs whole batches",
        )  # fmt: skip
    runs = len(scenario_set(tune, "study", {}).runs)
    if trials * runs > MAX_RUNS:
        raise ScenarioError(
            tune.source, where,
            f"{trials} trials x {runs} study scenarios is {trials * runs} runs, over {MAX_RUNS}",
        )  # fmt: skip


def check_at_bounds(tune: TuneFile) -> None:
    """Expand both scenario sets with every parameter at each of its ends (or choices).

    Raises
    ------
    ScenarioError
        Naming the parameter: it is an axis of a set, or a value at a bound is refused.
    """
    paths = {p.path for p in tune.parameters}
    for which in ("study", "held_out"):
        for axis in scenario_set(tune, which, {}).axes:
            for axis_path in sorted(paths & {axis.path, *axis.also}):
                raise ScenarioError(tune.source, f"parameters.{axis_path}",
                                    f"also an axis of {which}: the axis would win")  # fmt: skip
    for p in tune.parameters:
        for value in p.corners():
            try:
                scenario_set(tune, "study", {p.path: value})
            except ScenarioError as exc:
                raise ScenarioError(
                    tune.source, f"parameters.{p.path}", f"{json.dumps(value)} is refused: {exc}"
                ) from None


def scenario_set(tune: TuneFile, which: str, params: Mapping[str, Any]) -> Sweep:
    """Return the expanded study or held-out sweep with `params` set in its base scenario.

    Raises
    ------
    ScenarioError
        An inline sweep's error names the tuning file and ``study.`` or ``held_out.``
        before the field; a parameter's names ``parameters.PATH``.
    """
    given = getattr(tune, which)
    if isinstance(given, str):
        from fmu_ctrl.scenario.scenario import resolve_relative

        return load_sweep(resolve_relative(tune.path, given), params, f"{tune.source}: parameters")
    try:
        return sweep_from_document(copy.deepcopy(given), tune.path, tune.source, params,
                                   "parameters")  # fmt: skip
    except ScenarioError as exc:
        if exc.source != tune.source or exc.field.startswith("parameters"):
            raise
        field = f"{which}.{exc.field}" if exc.field else which
        raise ScenarioError(tune.source, field, exc.reason) from None
