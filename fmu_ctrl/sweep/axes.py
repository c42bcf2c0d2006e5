"""A sweep's axes and their values: grids, and distributions sampled once per run.

An axis is a scenario path and either its values (a list, ``linspace``,
``logspace``: the grid) or a distribution (``uniform``, ``log_uniform``,
``relative``, ``random_kappa``) drawn from a unit sample of the sweep's Monte
Carlo or Latin hypercube (:mod:`fmu_ctrl.sweep.file` expands the runs).
``docs/sweeps.md`` documents the keys.
"""

import itertools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from fmu_ctrl.exceptions import ScenarioError

GRID_KINDS = ("values", "linspace", "logspace")
SAMPLED_KINDS = ("uniform", "log_uniform", "relative", "random_kappa")
#: The families of ``random_kappa``, each with its other keys (its range first).
KAPPA_FAMILIES = {"definite": ("eigenvalues", "skew"), "diagonal_signs": ("magnitudes",)}
DEFAULT_KAPPA_RANGE = [0.5, 2.0]  # eigenvalues or diagonal magnitudes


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
        # Imported here: scipy.stats takes a second to import and most sweeps never need it.
        from scipy.stats import qmc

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
    from scipy.stats import ortho_group  # as qmc: only a random-kappa axis needs it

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
