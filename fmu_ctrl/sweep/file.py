"""Read a sweep file and expand it into the scenario documents of its runs.

A sweep is a base scenario plus axes, each a scenario path and its values:
explicit lists, ``linspace``/``logspace`` (a full grid over them), or
distributions sampled ``samples`` times by Monte Carlo or a Latin hypercube
(:class:`scipy.stats.qmc.LatinHypercube`).  ``docs/sweeps.md`` documents the
format.  The file is read with the scenario reader's strict JSON and checked
against ``sweep.schema.json``; every run's scenario is then validated like a
scenario file, so a bad sweep gets the same one-line errors as a bad scenario.
The axes and their values are :mod:`fmu_ctrl.sweep.axes`'s.
"""

import copy
import itertools
import json
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cache
from importlib import resources
from pathlib import Path
from typing import Any

import jsonschema
import numpy as np

from fmu_ctrl.exceptions import ScenarioError
from fmu_ctrl.files import file_sha256
from fmu_ctrl.scenario.builtin_name import builtin_model_named
from fmu_ctrl.scenario.inputs_config import absolute_table_files, is_table
from fmu_ctrl.scenario.overrides import apply_overrides, get_path, set_path
from fmu_ctrl.scenario.scenario import (
    DEFAULT_TRACKING_TOLERANCE,
    content_hash,
    resolve_relative,
    scenario_from_document,
    schema_error_sort_key,
    schema_error_to_scenario_error,
    validate_document,
)
from fmu_ctrl.scenario.strict_json import read_scenario_document
from fmu_ctrl.sweep.axes import (
    Axis,
    axis_from_document,
    check_finite,
    grid_length,
    grid_values,
    sampled_value,
    unit_samples,
)

DEFAULT_METRIC = "max_abs_e_last_quarter"
RUN_ID_LENGTH = 16  # hex digits of the scenario's content hash
#: Most runs one sweep file may expand to: checked before any run is built
#: (1e8 runs took hours of expansion before a word was printed).
MAX_RUNS = 100_000


@dataclass(frozen=True)
class SweepRun:
    """One run: its id, what the axes set (as labels) and its scenario document."""

    run_id: str
    labels: dict[str, Any]
    document: dict[str, Any]


@dataclass(frozen=True)
class Sweep:
    """A validated, expanded sweep file."""

    name: str
    source: str
    axes: tuple[Axis, ...]
    runs: tuple[SweepRun, ...]
    sampling: str | None
    metric: str
    tracking_tolerance: float
    run_outputs: dict[str, bool]

    @property
    def columns(self) -> list[str]:
        """The axis columns of ``runs.csv``, in axis order (``sample`` last if sampled)."""
        names = [axis.name for axis in self.axes]
        return names + ["sample"] if self.sampling else names


@cache
def sweep_schema() -> dict[str, Any]:
    """Return the JSON Schema of sweep files shipped with the package."""
    text = resources.files("fmu_ctrl.sweep").joinpath("sweep.schema.json").read_text("utf-8")
    return json.loads(text)


def load_sweep(
    path: str | Path, overrides: Mapping[str, Any] | None = None, where: str = "overrides"
) -> Sweep:
    """Read, validate and expand a sweep file.

    Parameters
    ----------
    path : str or Path
    overrides : mapping of str to Any, optional
        Scenario paths set in the base scenario after the file's ``set``
        (``fmu-ctrl sweep --set``, the API's ``overrides=``).
    where : str
        How messages name the overrides (``"--set"``, ``"overrides"``).

    Returns
    -------
    Sweep

    Raises
    ------
    ScenarioError
        Naming the sweep file (or its base scenario) and the field.
    """
    path = Path(path)
    return sweep_from_document(read_scenario_document(path), path, str(path), overrides, where)


def sweep_from_document(
    document: dict[str, Any],
    path: Path,
    source: str,
    overrides: Mapping[str, Any] | None = None,
    where: str = "overrides",
) -> Sweep:
    """Validate and expand a parsed sweep file read from `path` (named `source` in messages).

    A relative ``base`` is relative to `path`'s folder; the sweep is named
    ``name``, else `path`'s stem.  `overrides` and `where` are as for :func:`load_sweep`.
    """
    errors = sorted(
        jsonschema.Draft202012Validator(sweep_schema()).iter_errors(document),
        key=schema_error_sort_key,
    )
    if errors:
        raise schema_error_to_scenario_error(errors[0], source)
    base = base_document(document["base"], path)
    axes = tuple(axis_from_document(a, k, source) for k, a in enumerate(document["axes"]))
    sampling = check_sampling(document, axes, source)
    for key, value in document.get("set", {}).items():
        set_path(base, key, value, source, f"set.{key}")
    if overrides:
        base = apply_overrides(base, overrides, source, where)
    runs = expand_runs(base, axes, document, sampling, source)
    return Sweep(
        name=document.get("name", path.stem),
        source=source,
        axes=axes,
        runs=runs,
        sampling=sampling,
        metric=document.get("metric", DEFAULT_METRIC),
        tracking_tolerance=sweep_tolerance(document, base),
        run_outputs={"csv": False, "summary": False, "figures": False}
        | document.get("run_outputs", {}),
    )


def sweep_tolerance(document: dict[str, Any], base: dict[str, Any]) -> float:
    """Return the tolerance of ``tracks`` for every run [rad].

    The sweep's ``tracking_tolerance``, else the base scenario's
    ``output.tracking_tolerance`` (after ``set``), else the scenario default: one
    value for the whole sweep, so its runs are judged alike.
    """
    output = base.get("output")
    own = output.get("tracking_tolerance") if isinstance(output, dict) else None
    fallback = own if isinstance(own, int | float) else DEFAULT_TRACKING_TOLERANCE
    return float(document.get("tracking_tolerance", fallback))


def base_document(base: str | dict[str, Any], sweep_path: Path) -> dict[str, Any]:
    """Return the base scenario document with its FMU path made absolute.

    A base file is read strictly and validated as a scenario (its errors name
    it); an inline base is validated per run, with the sweep file named.
    """
    if isinstance(base, str):
        base_path = resolve_relative(sweep_path, base)
        document = read_scenario_document(base_path)
        validate_document(document, str(base_path))
    else:
        base_path, document = sweep_path, copy.deepcopy(base)
    plant = document.get("plant")
    if isinstance(plant, dict) and isinstance(plant.get("fmu"), str):
        fmu = plant["fmu"]
        if builtin_model_named(fmu) is None:
            plant["fmu"] = str(resolve_relative(base_path, fmu))
    absolute_table_files(document, base_path)  # reference.file, disturbance.file
    return document


def check_sampling(document: dict[str, Any], axes: tuple[Axis, ...], source: str) -> str | None:
    """Return the sampling method when an axis is a distribution, checking ``samples``."""
    names = [axis.name for axis in axes]
    for k, name in enumerate(names):
        if name in names[:k] or name in ("sample", "run_id"):
            raise ScenarioError(source, f"axes[{k}].name", f"column {name!r} is taken")
    if not any(axis.sampled for axis in axes):
        for key in ("sampling", "samples"):
            if key in document:
                raise ScenarioError(
                    source, key, "only with a sampled axis (uniform, relative, ...)"
                )
        return None
    if "samples" not in document:
        raise ScenarioError(source, "samples", "required key is missing (an axis is sampled)")
    return document.get("sampling", "monte_carlo")


def expand_runs(
    base: dict[str, Any],
    axes: tuple[Axis, ...],
    document: dict[str, Any],
    sampling: str | None,
    source: str,
) -> tuple[SweepRun, ...]:
    """Return every run: the grid (first axis slowest) times the samples, duplicates once."""
    grid_axes = [a for a in axes if not a.sampled]
    sampled_axes = [a for a in axes if a.sampled]
    samples = document.get("samples", 1) if sampling else 1
    check_run_count(grid_axes, samples, source)
    values = [grid_values(a, source, f"axes[{axes.index(a)}]") for a in grid_axes]
    points = itertools.product(*(range(len(v)) for v in values))
    seed = document.get("seed", 0)
    units = unit_samples(sampling, samples, len(sampled_axes), seed) if sampling else None
    runs: dict[str, SweepRun] = {}
    for point in points:
        for s in range(samples):
            scenario = copy.deepcopy(base)
            labels: dict[str, Any] = {}
            for axis, axis_values, i in zip(grid_axes, values, point, strict=True):
                k = axes.index(axis)
                for path in (axis.path, *axis.also):
                    set_path(scenario, path, axis_values[i], source, f"axes[{k}].path")
                labels[axis.name] = axis.labels[i] if axis.labels else axis_values[i]
            for d, axis in enumerate(sampled_axes):
                k = axes.index(axis)
                where = (source, f"axes[{k}].path")
                current = get_path(scenario, axis.path, *where)
                rng = np.random.default_rng([seed, s, k])
                value = sampled_value(axis, float(units[s, d]), current, rng, where, s)
                check_finite(value, source, f"axes[{k}].{axis.kind}")
                for path in (axis.path, *axis.also):
                    set_path(scenario, path, value, *where)
                labels[axis.name] = value
            if sampling:
                labels["sample"] = s
            freeze_nominal_model(scenario, base)
            check_run(scenario, source, f"{source} (run {label_text(labels)})")
            run = SweepRun(run_id(scenario), labels, scenario)
            runs.setdefault(run.run_id, run)
    return tuple(runs.values())


def check_run_count(grid_axes: list[Axis], samples: int, source: str) -> None:
    """Refuse a sweep of more than :data:`MAX_RUNS` runs before one is built.

    Raises
    ------
    ScenarioError
        Naming the axes (``samples`` when the samples alone are too many).
    """
    count = samples
    for axis in grid_axes:
        count *= grid_length(axis)
    if count > MAX_RUNS:
        sizes = " x ".join(
            [str(grid_length(a)) for a in grid_axes] + [str(samples)] * (samples > 1)
        )
        raise ScenarioError(
            source, "axes", f"the sweep has {count:.4g} runs ({sizes}), more than {MAX_RUNS}, "
            "the most one sweep file may expand to (split it into several sweeps)",
        )  # fmt: skip


def check_run(document: dict[str, Any], sweep_source: str, source: str) -> None:
    """Check one run's scenario as ``fmu-ctrl validate`` checks a file: schema, rules, bounds.

    A run is named by its id when the base scenario has no ``name`` (the
    worker does the same), so the check uses a placeholder file name beside
    the sweep file `sweep_source`; messages name the run by `source`.

    Raises
    ------
    ScenarioError
        Naming the sweep file, the run and the field.
    """
    from fmu_ctrl.sim.limits import check_bounds

    placeholder = Path(sweep_source).parent / "run.json"
    validate_document(document, source, placeholder)
    check_bounds(scenario_from_document(document, placeholder, source))


def freeze_nominal_model(scenario: dict[str, Any], base: dict[str, Any]) -> None:
    """Give a computed-torque controller the base scenario's arm as its nominal model.

    The axes may change the plant's masses or lengths; the controller keeps
    the model it was designed with (unless the sweep sets it explicitly).
    """
    controller = scenario.get("controller")
    if isinstance(controller, dict) and controller.get("type") == "computed_torque":
        if "nominal_parameters" not in controller:
            nominal = base.get("plant", {}).get("parameters", {})
            controller["nominal_parameters"] = copy.deepcopy(nominal)


def label_text(labels: dict[str, Any]) -> str:
    """Return the labels of a run as ``a=1, b=2`` for messages."""
    return ", ".join(f"{k}={json.dumps(v)}" for k, v in labels.items())


def run_id(document: dict[str, Any]) -> str:
    """Return a run's id: the content hash of its scenario, the FMU named by its content.

    An FMU file is named by its sha256 rather than its path, so the same run
    has the same id on every machine and a changed FMU file is a new run.
    """
    plant = document.get("plant", {})
    fmu = plant.get("fmu") if isinstance(plant, dict) else None
    if isinstance(fmu, str) and builtin_model_named(fmu) is None:
        document = {**document, "plant": {**plant, "fmu": f"sha256:{file_sha256(Path(fmu))}"}}
    for key in ("reference", "disturbance"):  # a table file, too, is named by its content
        block = document.get(key)
        if is_table(block) and Path(str(block.get("file"))).is_file():
            digest = file_sha256(Path(block["file"]))
            document = {**document, key: {**block, "file": f"sha256:{digest}"}}
    return content_hash(document)[:RUN_ID_LENGTH]
