"""A disturbance torque tau_d(t) from a table, added at the plant input.

The table's values are joined by straight lines (as FMPy interpolates an input
file), and a time given twice is a step: before it the first row's value, from
it on the second's (right-continuous).  tau_d needs no derivative, so no spline
is fitted: a step stays a step and a ramp is not overshot.  Where it enters the
loop (after the mapping's scale, in the FMU input's unit) is
:mod:`fmu_ctrl.sim.disturbance`'s; docs/theory.md §12 says why.
"""

from bisect import bisect_right
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import NDArray

#: Fewest rows of a disturbance table: two make a line.
MIN_DISTURBANCE_ROWS = 2


@dataclass(frozen=True)
class TableDisturbance:
    """Piecewise-linear tau_d(t) per joint through a table, steps at repeated times.

    Parameters
    ----------
    times : ndarray, shape (k,)
        Non-decreasing times in s (a time at most twice: a step), k >= 2.
    values : ndarray, shape (k, n)
        tau_d at those times, one column per joint, in the FMU input's unit.
    """

    times: NDArray[np.float64]
    values: NDArray[np.float64]

    @property
    def joints(self) -> int:
        """Number of joints n."""
        return int(self.values.shape[1])

    @cached_property
    def _rows(self) -> tuple[list[float], list[list[float]]]:
        """The times and the rows as Python floats (the hot path works on lists)."""
        return self.times.tolist(), self.values.tolist()

    def at(self, t: float) -> list[float]:
        """Return tau_d at `t` in s, n floats; the end rows' values outside the table."""
        times, rows = self._rows
        j = bisect_right(times, t)  # rows [0, j) are at or before t: the step's later row wins
        if j == 0:
            return list(rows[0])
        if j == len(times):
            return list(rows[-1])
        t0, t1 = times[j - 1], times[j]
        w = (t - t0) / (t1 - t0)  # t0 < t1: a repeated time is never the interval's left end
        return [a + w * (b - a) for a, b in zip(rows[j - 1], rows[j], strict=True)]

    def flat(self) -> tuple[list[float], list[float]]:
        """Return the times and the values row by row, as the loop in C takes them."""
        return self.times.tolist(), self.values.ravel().tolist()

    def values_at(self, t: NDArray[np.float64]) -> NDArray[np.float64]:
        """Return tau_d at many times, shape (len(t), n)."""
        return np.array([self.at(float(s)) for s in np.asarray(t, dtype=float)])
