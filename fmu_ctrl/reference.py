"""Desired joint trajectories q_d(t) with their first and second derivatives."""

from dataclasses import dataclass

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
        """Return q_d, dq_d/dt and d2q_d/dt2 at one time.

        Parameters
        ----------
        t : float
            Time in s.

        Returns
        -------
        tuple of ndarray, each shape (n,)
            Position, velocity and acceleration references.
        """
        w = self.angular_frequency
        arg = w * t + self.phase
        c, s = np.cos(arg), np.sin(arg)
        a = self.amplitude
        return self.offset + a * c, -a * w * s, -a * w * w * c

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
