"""Which control directions kappa a controller covers, as pure numpy.

The plant is driven through ``tau = kappa u``.  Each controller here applies
``u = K D Psi`` for a diagonal sign matrix D from a set it can reach (K > 0 a
scalar or a gain it adapts), so its loop sees ``kappa D``; the linked PID's
analysis needs the symmetric part of ``kappa D`` to be positive definite.  A
controller covers kappa when some D it can reach does that:

* ``nussbaum_pid`` (the paper's law, one Nussbaum gain N(zeta) for the whole
  vector): D = +I or -I, so kappa's symmetric part must be definite
  (positive or negative);
* ``known_sign_pid``: the one D its signs were told (``controller.direction``);
* ``sign_switching_pid`` (a sign searched per joint): any diagonal D.  A
  positive definite matrix has a positive diagonal, and the diagonal of
  ``kappa D`` is ``kappa_ii d_i``, so the only D that can work is
  ``diag(sign kappa_ii)``: one test, not a search over the 2^n patterns.  It
  covers every diagonal kappa with nonzero entries, every definite kappa, and
  every kappa whose symmetric part, with its diagonal made positive, is
  diagonally dominant (for instance kappa diagonally dominant by rows and by
  columns, of any signs);
* ``computed_torque`` is given kappa and inverts it: every invertible kappa.

Nothing here reads a scenario: the design review
(:mod:`fmu_ctrl.review.gains_request`) hands in kappa, the controller type and the
told signs.
"""

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from fmu_ctrl.exceptions import InputError

NUSSBAUM_PID, KNOWN_SIGN_PID = "nussbaum_pid", "known_sign_pid"
SIGN_SWITCHING_PID, COMPUTED_TORQUE = "sign_switching_pid", "computed_torque"

#: What each controller type covers, in words (the review prints it).
COVERED_SETS = {
    NUSSBAUM_PID: "kappa whose symmetric part is definite (positive or negative): "
    "one Nussbaum gain turns every joint's sign at once",
    KNOWN_SIGN_PID: "kappa for which the symmetric part of kappa D is positive definite, "
    "D = diag(the signs it was told)",
    SIGN_SWITCHING_PID: "kappa for which some diagonal sign matrix D makes the symmetric part "
    "of kappa D positive definite (every diagonal sign pattern with positive magnitudes, "
    "every definite kappa, kappa diagonally dominant by rows and columns of any signs)",
    COMPUTED_TORQUE: "every invertible kappa, given to it (it inverts kappa)",
}

#: Smallest |det kappa| computed torque accepts (as the scenario's check does).
SINGULAR = 1e-12


class Coverage(NamedTuple):
    """Whether a controller covers a kappa, and why (one line)."""

    covered: bool
    reason: str


def covered(
    kappa: Sequence[Sequence[float]] | np.ndarray,
    controller_type: str,
    direction: int | Sequence[int] | None = None,
    name: str = "kappa",
) -> Coverage:
    """Return whether `controller_type` covers the control direction `kappa`.

    Parameters
    ----------
    kappa : (n, n) array_like
        The plant's ``tau = kappa u``.
    controller_type : str
        ``nussbaum_pid``, ``known_sign_pid``, ``sign_switching_pid`` or
        ``computed_torque``.
    direction : int or sequence of int, optional
        The known-sign PID's told signs: one for every joint or one per joint
        (required for ``known_sign_pid``, ignored otherwise).
    name : str, optional
        What the reason calls kappa (the review says ``plant.kappa``).

    Returns
    -------
    Coverage
        ``(covered, reason)``; the reason starts ``<name> = <kappa>``
        (:func:`matrix_text`) and, when it is not covered, says what would.

    Raises
    ------
    InputError
        For an unknown controller type, a non-square kappa, or told signs that
        are missing or do not fit kappa.
    """
    matrix = np.asarray(kappa, dtype=float)
    if matrix.ndim != 2 or matrix.shape[0] != matrix.shape[1] or matrix.size == 0:
        raise InputError(f"kappa must be a square matrix, got shape {matrix.shape}")
    named = f"{name} = {matrix_text(matrix)}"
    if controller_type == NUSSBAUM_PID:
        return nussbaum_coverage(matrix, named)
    if controller_type == KNOWN_SIGN_PID:
        return known_sign_coverage(matrix, told_signs(direction, len(matrix)), named)
    if controller_type == SIGN_SWITCHING_PID:
        return sign_switching_coverage(matrix, named)
    if controller_type == COMPUTED_TORQUE:
        invertible = abs(float(np.linalg.det(matrix))) >= SINGULAR
        state = "is invertible" if invertible else "is singular: computed torque cannot invert it"
        return Coverage(invertible, f"{named} {state}")
    raise InputError(f"no direction coverage for controller.type {controller_type!r}")


def positive_definite_with(matrix: np.ndarray, signs: Sequence[int]) -> bool:
    """Return whether the symmetric part of ``matrix diag(signs)`` is positive definite."""
    product = matrix * np.asarray(signs, dtype=float)  # scales column j by signs[j]
    return bool(np.all(np.linalg.eigvalsh((product + product.T) / 2.0) > 0.0))


def nussbaum_coverage(matrix: np.ndarray, named: str) -> Coverage:
    """Return the coverage of the paper's law: D = +I or -I (`named` is ``kappa = ...``)."""
    for sign, which in ((1, "positive"), (-1, "negative")):
        if positive_definite_with(matrix, [sign] * len(matrix)):
            return Coverage(True, f"{named} has a {which} definite symmetric part")
    remedy = (
        'use controller.type "sign_switching_pid"'
        if sign_switching_coverage(matrix, named).covered
        else "no per-joint sign covers it either (no diagonal D makes kappa D's symmetric "
        "part positive definite)"
    )
    return Coverage(
        False, f"{named} has a symmetric part of mixed signs: one Nussbaum gain cannot cover it; "
        + remedy,
    )  # fmt: skip


def known_sign_coverage(matrix: np.ndarray, signs: tuple[int, ...], named: str) -> Coverage:
    """Return the coverage of the known-sign PID told `signs`."""
    told = signs_text(signs)
    if positive_definite_with(matrix, signs):
        return Coverage(True, f"{named} fits the told signs {told}")
    return Coverage(
        False,
        f"{named} does not fit the told signs {told}: the symmetric "
        "part of kappa D is not positive definite (a wrong sign diverges)",
    )


def sign_switching_coverage(matrix: np.ndarray, named: str) -> Coverage:
    """Return the coverage of a per-joint sign search: the one candidate D = diag(sign kappa_ii)."""
    signs = tuple(int(s) for s in np.sign(np.diag(matrix)))
    if 0 not in signs and positive_definite_with(matrix, signs):
        return Coverage(
            True, f"{named}: the signs {signs_text(signs)} make kappa D's symmetric "
            "part positive definite",
        )  # fmt: skip
    return Coverage(
        False,
        f"{named}: no diagonal sign matrix D makes the symmetric part of kappa D "
        "positive definite (the only candidate is D = diag(sign kappa_ii))",
    )


def told_signs(direction: int | Sequence[int] | None, joints: int) -> tuple[int, ...]:
    """Return the known-sign PID's told signs, one per joint.

    Raises
    ------
    InputError
        If none are given, or they are not +-1 and one or `joints` of them.
    """
    if direction is None:
        raise InputError("known_sign_pid: the coverage needs the signs it was told")
    signs = (direction,) * joints if np.ndim(direction) == 0 else tuple(direction)
    if len(signs) != joints or any(s not in (1, -1) for s in signs):
        raise InputError(f"known_sign_pid: direction {direction!r} does not fit {joints} joints")
    return tuple(int(s) for s in signs)


def matrix_text(matrix: np.ndarray) -> str:
    """Return kappa as ``diag(1, -1)`` when diagonal, else ``[[2, 0.3], [0.2, 1.5]]``."""
    if np.array_equal(matrix, np.diag(np.diag(matrix))):
        return f"diag({', '.join(f'{v:.6g}' for v in np.diag(matrix))})"
    rows = (", ".join(f"{v:.6g}" for v in row) for row in matrix)
    return "[" + ", ".join(f"[{row}]" for row in rows) + "]"


def signs_text(signs: Sequence[int]) -> str:
    """Return signs as ``D = diag(1, -1)``."""
    return f"D = diag({', '.join(str(int(s)) for s in signs)})"
