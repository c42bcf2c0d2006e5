"""Refuse non-finite numbers an FMU returns with status OK, naming the FMI variable.

A vendor FMU can hand back NaN or infinity and still say fmi2OK.  Integrated
on, such a value spreads through every state within a step and the run ends
as "diverged" with a misleading column name, or the solver crawls.  These
checks stop at the first such value and name the FMU variable.  They accuse
the FMU only when everything it was given (states, inputs) was finite: a
non-finite output computed from non-finite inputs is the loop's divergence,
not a fault of the FMU, and is left to the divergence limits.
"""

import math
from collections.abc import Sequence

import numpy as np

from fmu_ctrl.exceptions import SimulationError


def first_non_finite(values: np.ndarray | list[float]) -> int:
    """Return the index of the first non-finite entry, or -1 if all are finite.

    Parameters
    ----------
    values : ndarray or list of float
        A list (what the hot path hands over) is checked without numpy first.

    Returns
    -------
    int
    """
    # Any NaN or infinity makes a sum non-finite, and a sum of finite floats is
    # finite unless it overflows: then the exact check below decides.  Two numpy
    # calls would cost more than the right-hand side's arithmetic.
    if isinstance(values, list) and math.isfinite(sum(values)):
        return -1
    finite = np.isfinite(values)
    return -1 if finite.all() else int(np.argmin(finite))


def all_finite(*arrays: np.ndarray) -> bool:
    """Return whether every entry of every array is finite."""
    return all(first_non_finite(a) < 0 for a in arrays)


def refuse_non_finite(
    values: np.ndarray,
    names: Sequence[str],
    kind: str,
    fmu: str,
    t: float,
    given: Sequence[np.ndarray],
) -> None:
    """Raise if the FMU returned a non-finite value from finite arguments.

    Parameters
    ----------
    values : ndarray
        What the FMU returned, in the order of `names`.
    names : sequence of str
        FMI variable names of `values`.
    kind : str
        ``"output"`` or ``"derivative"``, for the message.
    fmu : str
        FMU file name, for the message.
    t : float
        Time the values belong to.
    given : sequence of ndarray
        What the FMU was given (states, inputs); the check is skipped if any
        of it is non-finite.

    Raises
    ------
    SimulationError
        ``"<fmu>: non-finite <kind> <name> = nan (status OK) at t = <t> s"``.
    """
    index = first_non_finite(values)
    if index < 0 or not all_finite(*given):
        return
    name = names[index] if index < len(names) else f"#{index + 1}"
    raise SimulationError(
        f"{fmu}: non-finite {kind} {name} = {float(values[index])!r} (status OK) at t = {t:.6g} s"
    )
