"""Read a sweep file and expand it into the scenario documents of its runs.

A sweep is a base scenario plus axes, each a scenario path and its values:
explicit lists, ``linspace``/``logspace`` (a full grid over them), or
distributions sampled ``samples`` times by Monte Carlo or a Latin hypercube
(:class:`scipy.stats.qmc.LatinHypercube`).  ``docs/sweeps.md`` documents the
format.  The file is read with the scenario reader's strict JSON and checked
against ``sweep.schema.json``; every run's scenario is then validated like a
scenario file, so a bad sweep gets the same one-line errors as a bad scenario.
"""

import copy
import itertools
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cache
from importlib import resources
from pathlib import Path
from typing import Any

import jsonschema
import numpy as np
from scipy.stats import ortho_group, qmc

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

GRID_KINDS = ("values", "linspace", "logspace")
SAMPLED_KINDS = ("uniform", "log_uniform", "relative", "random_kappa")
DEFAULT_METRIC = "max_abs_e_last_quarter"
#: The families of ``random_kappa``, each with its other keys (its range first).
KAPPA_FAMILIES = {"definite": ("eigenvalues", "skew"), "diagonal_signs": ("magnitudes",)}
DEFAULT_KAPPA_RANGE = [0.5, 2.0]  # eigenvalues or diagonal magnitudes
RUN_ID_LENGTH = 16  # hex digits of the scenario's content hash
#: Most runs one sweep file may expand to: checked before any run is built
#: (1e8 runs took hours of expansion before a word was printed).
MAX_RUNS = 100_000


@dataclass(frozen=True)
class Axis:
    """One axis of a sweep.

    Attributes
    ----------
    path : str
        Scenario path the axis sets, e.g. ``plant.parameters.m1``.
    also : tuple of str
        Further paths set to the same value (e.g. every joint's torque limit).
    name : str
        Column name in ``runs.csv`` (the path unless given).
    kind : str
        One of :data:`GRID_KINDS` or :data:`SAMPLED_KINDS`.
    spec : Any
        The axis's values (grid) or distribution (sampled).
    labels : tuple or None
        What ``runs.csv`` shows for each grid value (e.g. a number for a matrix).
    """

    path: str
    name: str
    kind: str
    spec: Any
    labels: tuple[Any, ...] | None = None
    also: tuple[str, ...] = ()

    @property
    def sampled(self) -> bool:
        """Whether the axis is a distribution rather than a list of values."""
        return self.kind in SAMPLED_KINDS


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


def axis_from_document(axis: dict[str, Any], index: int, source: str) -> Axis:
    """Return one axis, checking it has exactly one kind of values."""
    where = f"axes[{index}]"
    kinds = [k for k in GRID_KINDS + SAMPLED_KINDS if k in axis]
    if len(kinds) != 1:
        allowed = ", ".join(GRID_KINDS + SAMPLED_KINDS)
        raise ScenarioError(source, where, f"give exactly one of {allowed}")
    kind = kinds[0]
    labels = axis.get("labels")
    if labels is not None and kind != "values":
        raise ScenarioError(source, f"{where}.labels", "only with values")
    if labels is not None and len(labels) != len(axis["values"]):
        raise ScenarioError(source, f"{where}.labels", "must have one label per value")
    if kind == "uniform" and not axis["uniform"][0] < axis["uniform"][1]:
        raise ScenarioError(source, f"{where}.uniform", "must be [low, high], low < high")
    if kind == "random_kappa":
        check_random_kappa(axis["random_kappa"], source, f"{where}.random_kappa")
    paths = [axis["path"]] if isinstance(axis["path"], str) else axis["path"]
    return Axis(
        path=paths[0],
        also=tuple(paths[1:]),
        name=axis.get("name", paths[0]),
        kind=kind,
        spec=axis[kind],
        labels=tuple(labels) if labels is not None else None,
    )


def check_random_kappa(spec: dict[str, Any], source: str, where: str) -> None:
    """Check a ``random_kappa`` names one family and only that family's keys.

    Raises
    ------
    ScenarioError
        Naming the key.
    """
    families = [key for key in KAPPA_FAMILIES if key in spec]
    if len(families) != 1:
        raise ScenarioError(source, where, f"give exactly one of {', '.join(KAPPA_FAMILIES)}")
    family = families[0]
    for key in sorted(set(spec) - {family, *KAPPA_FAMILIES[family]}):
        raise ScenarioError(source, f"{where}.{key}", f"not a key of the {family} family")
    range_key = KAPPA_FAMILIES[family][0]
    low, high = spec.get(range_key, DEFAULT_KAPPA_RANGE)
    if not low <= high:
        raise ScenarioError(source, f"{where}.{range_key}", "must be [low, high]")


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


def grid_length(axis: Axis) -> int:
    """Return the number of values of a grid axis, without making them."""
    return len(axis.spec) if axis.kind == "values" else int(axis.spec["num"])


def grid_values(axis: Axis, source: str = "", where: str = "") -> list[Any]:
    """Return the values of a grid axis.

    Raises
    ------
    ScenarioError
        When ``linspace``/``logspace`` gives a value that is not a finite
        double (the range overflows, e.g. from -1e308 to 1e308).
    """
    if axis.kind == "values":
        return list(axis.spec)
    start, stop, num = axis.spec["start"], axis.spec["stop"], axis.spec["num"]
    space = np.linspace if axis.kind == "linspace" else np.geomspace
    with np.errstate(all="ignore"):  # an overflow is refused below, not warned about
        values = [float(v) for v in space(start, stop, num)]
    for value in values:
        check_finite(value, source, f"{where}.{axis.kind}")
    return values


def check_finite(value: Any, source: str, where: str) -> None:
    """Refuse an axis value (a number or a matrix) that is not finite (NaN, an overflow).

    Raises
    ------
    ScenarioError
        Naming the axis.
    """
    numbers = value if isinstance(value, list) else [value]
    for number in numbers:
        if isinstance(number, list):
            check_finite(number, source, where)
        elif isinstance(number, float) and not math.isfinite(number):
            raise ScenarioError(
                source, where, f"gives {number!r}, not a finite number (the range overflows "
                "a double)",
            )  # fmt: skip


def unit_samples(sampling: str, samples: int, dimensions: int, seed: int) -> np.ndarray:
    """Return `samples` points of the unit cube, shape (samples, dimensions)."""
    if sampling == "latin_hypercube":
        return qmc.LatinHypercube(d=dimensions, seed=np.random.default_rng(seed)).random(samples)
    return np.random.default_rng(seed).random((samples, dimensions))


def sampled_value(
    axis: Axis, u: float, base: Any, rng: np.random.Generator, where: tuple[str, str], sample: int
) -> Any:
    """Map a unit sample `u` to the axis's value (`base` is the base scenario's value there).

    `rng` is the sample's own generator and `sample` its index (a diagonal
    sign family cycles through its patterns by it).
    """
    with np.errstate(all="ignore"):  # an overflow is refused by the caller, not warned about
        return unchecked_sampled_value(axis, u, base, rng, where, sample)


def unchecked_sampled_value(
    axis: Axis, u: float, base: Any, rng: np.random.Generator, where: tuple[str, str], sample: int
) -> Any:
    """Return :func:`sampled_value` before its finiteness is checked."""
    spec = axis.spec
    if axis.kind == "uniform":
        return float(spec[0] + u * (spec[1] - spec[0]))
    if axis.kind == "log_uniform":
        return float(spec[0] * (spec[1] / spec[0]) ** u)
    if axis.kind == "relative":
        if not isinstance(base, int | float) or isinstance(base, bool):
            raise where_error(where, "relative needs a number in the base scenario at this path")
        return float(base * (1.0 + spec * (2.0 * u - 1.0)))
    if not (isinstance(base, list) and base and all(isinstance(r, list) for r in base)):
        raise where_error(where, "random_kappa needs a kappa matrix in the base scenario")
    if "diagonal_signs" in spec:
        signs = diagonal_sign_pattern(len(base), spec["diagonal_signs"], u, sample, where)
        return random_diagonal_kappa(signs, spec, rng)
    return random_kappa(len(base), spec, u, rng)


def where_error(where: tuple[str, str], reason: str) -> ScenarioError:
    """Return a ScenarioError for ``(source, field)``."""
    return ScenarioError(where[0], where[1], reason)


def random_kappa(n: int, spec: dict[str, Any], u: float, rng: np.random.Generator) -> list:
    """Return an n x n kappa whose symmetric part is definite with the asked sign.

    The symmetric part is ``Q diag(lambda) Q^T`` (Q a random rotation, lambda
    uniform in the eigenvalue range), times -1 for a negative definite one;
    a skew-symmetric part of entries up to ``skew`` is added, which leaves the
    symmetric part, and so the definiteness, unchanged.  For ``either``, the
    unit sample `u` chooses the sign.
    """
    low, high = spec.get("eigenvalues", DEFAULT_KAPPA_RANGE)
    definite = spec["definite"]
    sign = -1.0 if definite == "negative" or (definite == "either" and u < 0.5) else 1.0
    q = ortho_group.rvs(n, random_state=rng) if n > 1 else np.ones((1, 1))
    symmetric = q @ np.diag(rng.uniform(low, high, n)) @ q.T
    b = rng.uniform(-1.0, 1.0, (n, n)) * spec.get("skew", 0.0)
    kappa = sign * symmetric + (b - b.T) / 2.0
    return [[round(float(v), 12) for v in row] for row in kappa]


def sign_patterns(n: int, family: str) -> list[tuple[int, ...]]:
    """Return the diagonal sign patterns of a family, in a fixed order.

    All 2^n patterns for ``each`` and ``any``, in the order of
    ``itertools.product((1, -1), repeat=n)`` ((+, +), (+, -), (-, +), (-, -)
    for two joints); ``mixed`` leaves out the two with one sign on every joint.
    """
    patterns = list(itertools.product((1, -1), repeat=n))
    if family == "mixed":
        return [p for p in patterns if len(set(p)) == 2]
    return patterns


def diagonal_sign_pattern(
    n: int, family: str, u: float, sample: int, where: tuple[str, str]
) -> tuple[int, ...]:
    """Return the sign pattern of one sample of a diagonal-signs family.

    ``each`` and ``mixed`` cycle through their patterns by sample index, so
    every pattern appears equally often in each block of consecutive samples
    and a longer sweep's first samples are the same; ``any`` draws one from
    the unit sample `u` (uniform; one per stratum in a Latin hypercube).
    """
    patterns = sign_patterns(n, family)
    if not patterns:
        raise where_error(where, "random_kappa.diagonal_signs: mixed needs at least 2 joints")
    if family == "any":
        return patterns[min(int(u * len(patterns)), len(patterns) - 1)]
    return patterns[sample % len(patterns)]


def random_diagonal_kappa(
    signs: tuple[int, ...], spec: dict[str, Any], rng: np.random.Generator
) -> list:
    """Return the diagonal kappa ``diag(signs * m)``, m uniform in ``magnitudes``."""
    low, high = spec.get("magnitudes", DEFAULT_KAPPA_RANGE)
    magnitudes = rng.uniform(low, high, len(signs))
    diagonal = [sign * round(float(m), 12) for sign, m in zip(signs, magnitudes, strict=True)]
    return [[diagonal[i] if i == j else 0.0 for j in range(len(signs))] for i in range(len(signs))]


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
