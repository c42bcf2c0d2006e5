"""Nussbaum functions and the registry that names them.

A Nussbaum function N(zeta) swings between arbitrarily large positive and
negative averages as zeta grows, which is what lets one scalar gain find an
unknown control direction.  Each entry of :data:`NUSSBAUM_REGISTRY` holds
one function (of a scalar or an array), its float twin, its slope and its C
number; scenarios refer to them by name (:data:`NUSSBAUM_FUNCTIONS`).  Each array
form takes the Nussbaum argument zeta (array_like) and returns N(zeta) with its
shape (:data:`NussbaumFunction`).
The functions offered, their zeros and growth: docs/theory.md §2.5.

References
----------
.. [1] H. Rahimi Nohooji and H. Voos, "Nussbaum Function Based Approach for
   Tracking Control of Robot Manipulators," conference paper, University of
   Luxembourg (SnT), section II (Definition 1) and section III
   (the choice N(zeta) = zeta^2 cos(zeta)).
.. [2] R. D. Nussbaum, "Some remarks on a conjecture in parameter adaptive
   control," Systems & Control Letters, vol. 3, no. 5, pp. 243-246, 1983.
"""

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial

import numpy as np
from numpy.typing import ArrayLike, NDArray

NussbaumFunction = Callable[[ArrayLike], NDArray[np.float64] | float]
ScalarNussbaum = Callable[[float], float]


def zeta2_cos(zeta: ArrayLike) -> NDArray[np.float64] | float:
    """Return ``zeta**2 * cos(zeta)``, the paper's choice (N(0) = 0), shaped as `zeta`."""
    z = np.asarray(zeta, dtype=float)
    return z * z * np.cos(z)


def exp_cos(zeta: ArrayLike) -> NDArray[np.float64] | float:
    """Return ``exp(zeta**2 / 2) * (zeta**2 + 2) * sin(zeta)``, a faster-growing classic."""
    z = np.asarray(zeta, dtype=float)
    return np.exp(0.5 * z * z) * (z * z + 2.0) * np.sin(z)


def zeta_cos_sqrt(zeta: ArrayLike) -> NDArray[np.float64] | float:
    """Return ``zeta * cos(sqrt(|zeta|))``, a slowly switching Nussbaum function."""
    z = np.asarray(zeta, dtype=float)
    return z * np.cos(np.sqrt(np.abs(z)))


# Scalar twins for the controller's hot path: the same operations on Python floats
# (a numpy call on a 0-d array costs ~1 us).  math's cos, sin, exp and sqrt are
# correctly rounded or nearly so, as numpy's are; the tests hold each twin to its
# array form.  Named functions, not lambdas, so a controller pickles (isolation
# sends results, controller included, from a child process).


def zeta2_cos_scalar(zeta: float) -> float:
    """Return :func:`zeta2_cos` of one float."""
    return zeta * zeta * math.cos(zeta)


def exp_cos_scalar(zeta: float) -> float:
    """Return :func:`exp_cos` of one float."""
    return math.exp(0.5 * zeta * zeta) * (zeta * zeta + 2.0) * math.sin(zeta)


def zeta_cos_sqrt_scalar(zeta: float) -> float:
    """Return :func:`zeta_cos_sqrt` of one float."""
    return zeta * math.cos(math.sqrt(abs(zeta)))


# Their slopes dN/dzeta in closed form, for the Jacobian of continuous mode
# (fmu_ctrl/controllers/jacobian.py).


def zeta2_cos_slope(zeta: float) -> float:
    """Return dN/dzeta of ``zeta**2 cos(zeta)``."""
    return 2.0 * zeta * math.cos(zeta) - zeta * zeta * math.sin(zeta)


def exp_cos_slope(zeta: float) -> float:
    """Return dN/dzeta of ``exp(zeta**2 / 2) (zeta**2 + 2) sin(zeta)``."""
    z2 = zeta * zeta
    return math.exp(0.5 * z2) * ((z2 + 4.0) * zeta * math.sin(zeta) + (z2 + 2.0) * math.cos(zeta))


def zeta_cos_sqrt_slope(zeta: float) -> float:
    """Return dN/dzeta of ``zeta cos(sqrt|zeta|)`` (1 at zeta = 0, where it is smooth)."""
    s = math.sqrt(abs(zeta))
    return math.cos(s) - 0.5 * s * math.sin(s)


@dataclass(frozen=True)
class Nussbaum:
    """One registered Nussbaum function: everything the project needs of it.

    Attributes
    ----------
    function : callable
        N(zeta) of arrays.
    scalar : callable
        The same operations on one Python float (the hot path's twin).
    slope : callable
        dN/dzeta of one float, in closed form.
    c_name : str
        The C constant numbering it (``nussbaum_pid.h``; the number is its place in
        :data:`NUSSBAUM_REGISTRY`, from 1, checked against C when the compiled
        controller is built: :func:`fmu_ctrl.compiled.layout.nussbaum_checks`).
        The C functions themselves are ``npid_nussbaum`` (``nussbaum_pid.c``) and
        ``nussbaum_slope`` (``npid_law.c``).
    """

    function: NussbaumFunction
    scalar: ScalarNussbaum
    slope: ScalarNussbaum
    c_name: str


#: The one registry: adding a Nussbaum function is one entry here (and its C twin).
NUSSBAUM_REGISTRY: dict[str, Nussbaum] = {
    "zeta2_cos": Nussbaum(zeta2_cos, zeta2_cos_scalar, zeta2_cos_slope, "NPID_ZETA2_COS"),
    "exp_cos": Nussbaum(exp_cos, exp_cos_scalar, exp_cos_slope, "NPID_EXP_COS"),
    "zeta_cos_sqrt": Nussbaum(
        zeta_cos_sqrt, zeta_cos_sqrt_scalar, zeta_cos_sqrt_slope, "NPID_ZETA_COS_SQRT"
    ),
}
#: Name -> N(zeta) of arrays (what scenarios name).
NUSSBAUM_FUNCTIONS: dict[str, NussbaumFunction] = {
    name: entry.function for name, entry in NUSSBAUM_REGISTRY.items()
}
SCALAR_TWINS: dict[NussbaumFunction, ScalarNussbaum] = {
    entry.function: entry.scalar for entry in NUSSBAUM_REGISTRY.values()
}
#: N(zeta) of arrays -> its closed-form slope.
SLOPES: dict[NussbaumFunction, ScalarNussbaum] = {
    entry.function: entry.slope for entry in NUSSBAUM_REGISTRY.values()
}


def through_array(function: NussbaumFunction, zeta: float) -> float:
    """Return ``float(function(zeta))``: N of one float for a function with no twin."""
    return float(function(zeta))


def scalar_nussbaum(function: NussbaumFunction) -> ScalarNussbaum:
    """Return N(zeta) as a function of one float, as fast as it can be without changing it.

    Parameters
    ----------
    function : callable
        A Nussbaum function of arrays, e.g. one of :data:`NUSSBAUM_FUNCTIONS`.

    Returns
    -------
    callable
        Its scalar twin when it has one, else `function` through a 0-d array.
    """
    return SCALAR_TWINS.get(function) or partial(through_array, function)


def nussbaum_function(name: str) -> NussbaumFunction:
    """Look a Nussbaum function up by its registry name.

    Parameters
    ----------
    name : str
        A key of :data:`NUSSBAUM_FUNCTIONS`.

    Returns
    -------
    callable
        The function N(zeta).

    Raises
    ------
    KeyError
        If no function has that name.
    """
    return NUSSBAUM_FUNCTIONS[name]


def count_sign_changes(values: ArrayLike) -> int:
    """Count the sign changes in a sampled signal, skipping exact zeros.

    Parameters
    ----------
    values : array_like
        Samples of N(zeta(t)) in time order.

    Returns
    -------
    int
        How many times consecutive non-zero samples differ in sign.
    """
    signs = np.sign(np.asarray(values, dtype=float))
    signs = signs[signs != 0]
    return int(np.count_nonzero(signs[1:] != signs[:-1]))
