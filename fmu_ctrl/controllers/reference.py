"""Desired joint trajectories q_d(t) with their first and second derivatives.

Two kinds: per-joint cosines (:class:`SinusoidReference`) and a table of
samples through a cubic spline (:class:`TableReference`, read from a CSV file by
:mod:`fmu_ctrl.scenario.inputs_config`).
"""

import math
from bisect import bisect_right
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray


@dataclass(frozen=True)
class SinusoidReference:
    """Per-joint cosines ``q_d,i(t) = offset_i + amplitude_i cos(omega_i t + phase_i)``.

    q_d = [cos t, -cos t] is amplitude (1, -1), omega (1, 1), phase 0, offset 0.

    Parameters
    ----------
    amplitude, angular_frequency, phase, offset : ndarray, shape (n,)
        One entry per joint; `angular_frequency` in rad/s, `phase` in rad.
    """

    amplitude: NDArray[np.float64]
    angular_frequency: NDArray[np.float64]
    phase: NDArray[np.float64]
    offset: NDArray[np.float64]

    @property
    def joints(self) -> int:
        """Number of joints n."""
        return int(self.amplitude.size)

    def evaluate(
        self, t: float
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Return the references q_d, dq_d/dt and d2q_d/dt2 (shape (n,) each) at `t` in s."""
        w = self.angular_frequency
        arg = w * t + self.phase
        c, s = np.cos(arg), np.sin(arg)
        a = self.amplitude
        return self.offset + a * c, -a * w * s, -a * w * w * c

    @cached_property
    def _per_joint(self) -> tuple[tuple[float, float, float, float, float], ...]:
        """(omega, phase, offset, amplitude, -amplitude * omega) per joint, as floats."""
        a, w = self.amplitude.tolist(), self.angular_frequency.tolist()
        p, o = self.phase.tolist(), self.offset.tolist()
        return tuple((wi, pi, oi, ai, -ai * wi) for ai, wi, pi, oi in zip(a, w, p, o, strict=True))

    def evaluate_floats(self, t: float) -> tuple[list[float], list[float]]:
        """Return q_d and dq_d/dt at `t` in s as lists of n floats: the hot path of the master.

        The same operations as :meth:`evaluate`, on Python floats, without the
        acceleration; math's and numpy's cos and sin agree to the last bit or
        nearly (the tests hold the two forms to 1e-15).
        """
        q_ref, qd_ref = [], []
        for w, phase, offset, a, minus_aw in self._per_joint:
            arg = w * t + phase
            q_ref.append(offset + a * math.cos(arg))
            qd_ref.append(minus_aw * math.sin(arg))
        return q_ref, qd_ref

    def positions(self, t: ArrayLike) -> NDArray[np.float64]:
        """Return q_d at many times.

        Parameters
        ----------
        t : array_like, shape (k,)
            Times in s.

        Returns
        -------
        ndarray, shape (k, n)
        """
        t = np.asarray(t, dtype=float)[:, None]
        return self.offset + self.amplitude * np.cos(self.angular_frequency * t + self.phase)


#: The spline's end conditions (docs/theory.md §12): the third derivative is continuous
#: at the second and the last-but-one knot, so no end value of a derivative is assumed.
SPLINE_BOUNDARY = "not-a-knot"
#: Fewest rows of a table reference: a cubic with not-a-knot ends needs four points.
MIN_TABLE_ROWS = 4


@dataclass(frozen=True)
class TableReference:
    """q_d(t) through a table of samples: one C2 cubic spline per joint, not-a-knot ends.

    Built by scipy's ``CubicSpline(times, positions, bc_type="not-a-knot")``; qd_d and
    qdd_d are the spline's exact first and second derivatives (docs/theory.md §12).
    Between the rows the spline is C2, so the closed loop's right-hand side, which
    uses q_d and qd_d, is continuously differentiable in t.

    Parameters
    ----------
    times : ndarray, shape (k,)
        Strictly increasing sample times in s, k >= 4.
    samples : ndarray, shape (k, n)
        q_d at those times, one column per joint.
    """

    times: NDArray[np.float64]
    samples: NDArray[np.float64]

    @property
    def joints(self) -> int:
        """Number of joints n."""
        return int(self.samples.shape[1])

    @cached_property
    def spline(self) -> Any:
        """The scipy ``CubicSpline`` through the table (it extrapolates its end pieces)."""
        from scipy.interpolate import CubicSpline

        return CubicSpline(self.times, self.samples, axis=0, bc_type=SPLINE_BOUNDARY)

    @cached_property
    def _pieces(self) -> tuple[list[float], list[tuple[tuple[float, ...], ...]]]:
        """The knots, and per piece and joint the cubic's coefficients (highest power first)."""
        c = self.spline.c  # shape (4, k - 1, n)
        pieces = [tuple(tuple(c[:, j, i].tolist()) for i in range(self.joints))
                  for j in range(c.shape[1])]  # fmt: skip
        return self.spline.x.tolist(), pieces

    def coefficients(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Return the knots (k,) and the piecewise-polynomial coefficients (4, k - 1, n).

        On piece j, q_d,i(t) = sum_m c[m, j, i] (t - x[j])^(3 - m): scipy's ``PPoly`` layout.
        """
        return np.array(self.spline.x), np.array(self.spline.c)

    def evaluate(
        self, t: float
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Return q_d, dq_d/dt and d2q_d/dt2 at one time (each shape (n,))."""
        spline = self.spline
        return spline(t), spline(t, 1), spline(t, 2)

    def evaluate_floats(self, t: float) -> tuple[list[float], list[float]]:
        """Return q_d and dq_d/dt at one time as lists: the hot path of the master.

        The piece is found by bisection (the first or last piece outside the knots,
        as scipy extrapolates) and the cubic evaluated by Horner's rule on floats;
        equal to :meth:`evaluate` to rounding (the tests hold them to 1e-12).
        """
        knots, pieces = self._pieces
        j = min(max(bisect_right(knots, t) - 1, 0), len(pieces) - 1)
        dt = t - knots[j]
        q_ref, qd_ref = [], []
        for c3, c2, c1, c0 in pieces[j]:
            q_ref.append(((c3 * dt + c2) * dt + c1) * dt + c0)
            qd_ref.append((3.0 * c3 * dt + 2.0 * c2) * dt + c1)
        return q_ref, qd_ref

    def positions(self, t: ArrayLike) -> NDArray[np.float64]:
        """Return q_d at many times, shape (k, n)."""
        return np.asarray(self.spline(np.asarray(t, dtype=float)), dtype=float)


#: What a scenario's ``reference`` becomes.
Reference = SinusoidReference | TableReference
