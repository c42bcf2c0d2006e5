"""The effective inertia of a plant from its open-loop pulse responses (numpy only).

From rest at a pose q, a command u held from t = 0 accelerates the arm by
``q'' = M(q)^-1 (kappa u - G(q))``; friction and Coriolis terms vanish at rest.
A zero-command run from the same pose measures the gravity (and any bias)
acceleration ``a0 = -M^-1 G``; a pulse on input j minus the zero run measures
column j of the mobility ``A = M^-1 kappa`` (per unit of the mapped command).
Both come from a polynomial fit of q(t) - q(0) in t^2, t^3, t^4 over a short
window, whose t^2 coefficient is half the acceleration at t = 0: the cubic and
quartic terms absorb the velocity the run gains and the pose it drifts to.

The guard's inertia range is that of ``B = A^-1 = kappa^-1 M``: its singular
values, which are M's eigenvalues when kappa = +-I (M is symmetric positive
definite), and for an orthogonal kappa too.  The gravity torque in the
command's unit is ``-B a0``.
"""

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from fmu_ctrl.exceptions import SimulationError

#: Length of a pulse experiment, s: short, so that the pose barely moves.
WINDOW = 0.02
#: Fewest samples a fit may use (a coarse period lengthens the window instead).
MIN_SAMPLES = 8
#: Displacement a pulse aims at after WINDOW, rad: far above the integrators'
#: error, far below what makes Coriolis or gravity stiffness felt.
TARGET_DISPLACEMENT = 1.0e-4


def window_samples(period: float) -> int:
    """Return the number of samples of one pulse experiment at sample time `period`."""
    return max(MIN_SAMPLES, round(WINDOW / period))


def initial_acceleration(times: np.ndarray, displacement: np.ndarray) -> np.ndarray:
    """Return q''(0) from q(t) - q(0) sampled at `times` (fit in t^2, t^3, t^4).

    Parameters
    ----------
    times : ndarray, shape (k,)
        Sample times from 0, s.
    displacement : ndarray, shape (k, n)
        q(t) - q(0) (or a difference of two runs), rad.

    Returns
    -------
    ndarray, shape (n,)
    """
    scale = times[-1]
    tau = times / scale  # fit in t / T: a well-conditioned basis
    basis = np.stack([tau**2, tau**3, tau**4], axis=1)
    coefficients, *_ = np.linalg.lstsq(basis, displacement, rcond=None)
    return 2.0 * coefficients[0] / scale**2


@dataclass(frozen=True)
class PoseResponse:
    """What the experiments from one pose measured.

    Attributes
    ----------
    pose : tuple of float
        The pose set through ``plant.start_positions``, rad.
    measured : tuple of float
        q(0) as read through ``plant.positions``, rad.
    mobility : ndarray, shape (n, n)
        A = M^-1 kappa: acceleration per unit of each mapped command.
    gravity_acceleration : ndarray, shape (n,)
        q''(0) with zero command, rad/s^2.
    """

    pose: tuple[float, ...]
    measured: tuple[float, ...]
    mobility: np.ndarray
    gravity_acceleration: np.ndarray

    @property
    def inertia(self) -> np.ndarray:
        """Return B = A^-1 = kappa^-1 M, the effective inertia matrix in the command's unit."""
        return np.linalg.inv(self.mobility)

    @property
    def gravity_torque(self) -> np.ndarray:
        """Return the command that holds the arm at rest here: -B a0, in the command's unit."""
        return -self.inertia @ self.gravity_acceleration


def pose_response(
    pose: Sequence[float],
    times: np.ndarray,
    zero: np.ndarray,
    pulses: Sequence[np.ndarray],
    sizes: Sequence[float],
) -> PoseResponse:
    """Return the response at one pose from its zero run and one pulse run per input.

    Parameters
    ----------
    pose : sequence of float
    times : ndarray, shape (k,)
    zero : ndarray, shape (k, n)
        q of the zero-command run.
    pulses : sequence of ndarray, shape (k, n)
        q of the run with input j held at ``sizes[j]``, one per input.
    sizes : sequence of float
        Pulse sizes, in the command's unit.

    Raises
    ------
    SimulationError
        If a pulse moved nothing (A singular) or a response is not finite.
    """
    columns = [initial_acceleration(times, (run - zero) / size)
               for run, size in zip(pulses, sizes, strict=True)]  # fmt: skip
    mobility = np.stack(columns, axis=1)
    gravity = initial_acceleration(times, zero - zero[0])
    where = ", ".join(f"{q:.4g}" for q in pose)
    if not (np.all(np.isfinite(mobility)) and np.all(np.isfinite(gravity))):
        raise SimulationError(f"identify: the response from pose ({where}) is not finite")
    if not abs(np.linalg.det(mobility)) > 0.0 or np.linalg.cond(mobility) > 1.0e12:
        raise SimulationError(
            f"identify: the pulses from pose ({where}) do not move every joint independently "
            "(check plant.inputs: each input must drive the arm)"
        )
    return PoseResponse(tuple(pose), tuple(zero[0]), mobility, gravity)


def pulse_sizes(mobility: np.ndarray, window: float) -> list[float]:
    """Return per-input pulse sizes that move the arm by about TARGET_DISPLACEMENT.

    Parameters
    ----------
    mobility : ndarray, shape (n, n)
        A from a first probe.
    window : float
        Length of the pulse experiment, s.
    """
    reach = 0.5 * window**2 * np.max(np.abs(mobility), axis=0)
    return [TARGET_DISPLACEMENT / r for r in reach]


def inertia_range(responses: Sequence[PoseResponse]) -> tuple[float, float]:
    """Return (m-, m+): the extreme singular values of B over the measured poses."""
    values = np.concatenate([np.linalg.svd(r.inertia, compute_uv=False) for r in responses])
    return float(values.min()), float(values.max())


def pose_grid(joints: int, points: int) -> list[tuple[float, ...]]:
    """Return the poses of the experiment grid: `points` angles per joint over one turn.

    The angles are ``-pi + 2 pi k / points``: 0 is among them for an even count,
    and at 4 they are pi/2 apart.  Joint 1 takes them too although M never
    depends on it (the base joint of a serial arm): gravity does.
    """
    axis = [-math.pi + 2.0 * math.pi * k / points for k in range(points)]
    mesh = np.meshgrid(*([axis] * joints), indexing="ij")
    return [tuple(float(v) for v in row) for row in np.stack([m.ravel() for m in mesh], axis=1)]
