"""Baseline controllers to compare the Nussbaum PID against, as pure math.

Both have the Nussbaum PID's interface (:class:`fmu_ctrl.controllers.nussbaum_pid.NussbaumPID`):
``initial_state``, ``state_size``, ``evaluate`` (the hot path, lists of floats)
and ``terms`` (every recorded term), so the master's loops run them
unchanged.  The last state entry is zeta, as in the Nussbaum PID (the loops'
zeta limit reads it); for the baselines it stays 0.  ``docs/baselines.md``
gives the equations.

* :class:`KnownSignPID` - the paper's linked-gain PID with a fixed gain K and
  the control direction given, one sign for every joint or one per joint:
  ``u_i = d_i K Psi_i``, with ``Psi = 2 gamma e + gamma^2 int e + e_dot``.
  With one sign d it is the Nussbaum PID with N(zeta) frozen at -d and no
  network: what one would use if the sign of kappa were known.
* :class:`ComputedTorque` - computed-torque control on a nominal model of a
  planar n-link arm, kappa known: ``u = kappa^-1 (M(q) (qdd_d + k_d e_dot +
  k_p e) + C(q, qd) qd + G(q) + b qd)``: the upper bound when the model is known.
"""

import math
from collections.abc import Sequence
from dataclasses import dataclass
from operator import sub

import numpy as np
from numpy.typing import NDArray

from fmu_ctrl.controllers.nussbaum_pid import ControlTerms, Floats, Signal, Vector, as_floats
from fmu_ctrl.exceptions import InputError


class KnownSignPID:
    """Linked-gain PID ``u_i = d_i K Psi_i`` with the control directions d_i known.

    Parameters
    ----------
    joints : int
        n.
    gamma, gain : float
        The linking parameter gamma > 0 and the fixed gain K > 0: k_p = 2 gamma K,
        k_i = gamma^2 K, k_d = K.
    direction : int or sequence of int
        +1 or -1 on every joint (+1 for a kappa with positive definite symmetric
        part, -1 for negative definite), or one sign per joint (n entries).

    Raises
    ------
    InputError
        If a sign is not +1 or -1, or the list does not have n entries.
    """

    def __init__(
        self, joints: int, gamma: float, gain: float, direction: int | Sequence[int]
    ) -> None:
        self.joints = joints
        self.gamma = float(gamma)
        self.gain = float(gain)
        self.directions = joint_signs(direction, joints)
        #: The one sign when every joint has it, else the per-joint tuple.
        self.direction = uniform_sign(self.directions)

    @property
    def state_size(self) -> int:
        """Length of the state: the integral of e (n), then zeta (always 0)."""
        return self.joints + 1

    def initial_state(self) -> Vector:
        """Return the state at t = 0: all zero."""
        return np.zeros(self.state_size)

    def evaluate(
        self, xi: Floats, q: Floats, qd: Floats, q_ref: Floats, qd_ref: Floats
    ) -> tuple[Floats, Floats]:
        """Return the command u and d(state)/dt (see :meth:`NussbaumPID.evaluate`)."""
        u, dxi, _, _, _ = self._evaluate(xi, q, qd, q_ref, qd_ref)
        return u, dxi

    def _evaluate(
        self, xi: Floats, q: Floats, qd: Floats, q_ref: Floats, qd_ref: Floats
    ) -> tuple[Floats, Floats, Floats, Floats, Floats]:
        """Return u, d(state)/dt, e, e_dot and Psi."""
        two_gamma, gamma_sq = 2.0 * self.gamma, self.gamma * self.gamma
        e = list(map(sub, q_ref, q))
        e_dot = list(map(sub, qd_ref, qd))
        n = self.joints
        psi = [two_gamma * a + gamma_sq * b + c for a, b, c in zip(e, xi[:n], e_dot, strict=True)]
        factors = [d * self.gain for d in self.directions]
        u = [f * p for f, p in zip(factors, psi, strict=True)]
        return u, e + [0.0], e, e_dot, psi

    def terms(
        self, xi: Signal, q: Signal, qd: Signal, q_ref: Signal, qd_ref: Signal
    ) -> ControlTerms:
        """Return every term of one evaluation, for recording.

        N is the fixed -d; with per-joint signs, -d_1 (the first joint's sign:
        one scalar column cannot hold them all).
        """
        xi, q, qd, q_ref, qd_ref = (as_floats(v) for v in (xi, q, qd, q_ref, qd_ref))
        u, dxi, e, e_dot, psi = self._evaluate(xi, q, qd, q_ref, qd_ref)
        factor = np.array(self.directions, dtype=float) * self.gain
        return ControlTerms(
            e=np.array(e),
            e_dot=np.array(e_dot),
            psi=np.array(psi),
            u=np.array(u),
            u_p=factor * 2.0 * self.gamma * np.array(e),
            u_i=factor * self.gamma * self.gamma * np.array(xi[: self.joints]),
            u_d=factor * np.array(e_dot),
            kappa_delta=0.0,
            zeta=0.0,
            nussbaum=-float(self.directions[0]),
            effective_gain=self.gain,
            psi_hat_norm=0.0,
            state_derivative=np.array(dxi),
        )


def joint_signs(direction: int | Sequence[int], joints: int) -> tuple[int, ...]:
    """Return one control sign per joint from one sign or a list of n signs.

    Raises
    ------
    InputError
        If a sign is not +1 or -1, or the list does not have `joints` entries.
    """
    signs = (direction,) * joints if np.ndim(direction) == 0 else tuple(direction)
    if len(signs) != joints:
        raise InputError(f"direction has {len(signs)} signs for {joints} joints")
    if any(d not in (1, -1) or isinstance(d, bool) for d in signs):
        raise InputError(f"direction: every sign must be 1 or -1, got {list(signs)}")
    return tuple(int(d) for d in signs)


def uniform_sign(signs: tuple[int, ...]) -> int | tuple[int, ...]:
    """Return the one sign shared by every joint, else the per-joint signs unchanged."""
    return signs[0] if len(set(signs)) == 1 else signs


@dataclass(frozen=True)
class PlanarArm:
    """Nominal model of a planar n-link arm in the vertical plane (the built-in arms).

    Angles from the horizontal, each relative to the previous link; ``I`` about
    the joint axis, as in ``plant_fmu``.

    Parameters
    ----------
    masses, lengths, centres, inertias, friction : tuple of float
        m_i [kg], l_i [m], lc_i [m], I_i [kg m^2], b_i [N m s/rad], per link.
    gravity : float
        g [m/s^2].
    """

    masses: tuple[float, ...]
    lengths: tuple[float, ...]
    centres: tuple[float, ...]
    inertias: tuple[float, ...]
    friction: tuple[float, ...]
    gravity: float

    def jacobians(self, q: NDArray[np.float64]) -> list[NDArray[np.float64]]:
        """Return the 2 x n Jacobian of each centre of mass (x, y) with respect to q."""
        n = len(self.masses)
        theta = np.cumsum(q)
        result = []
        for i in range(n):
            reach = [self.lengths[j] if j < i else self.centres[i] for j in range(i + 1)]
            jac = np.zeros((2, n))
            for k in range(i + 1):
                jac[0, k] = -sum(reach[j] * math.sin(theta[j]) for j in range(k, i + 1))
                jac[1, k] = sum(reach[j] * math.cos(theta[j]) for j in range(k, i + 1))
            result.append(jac)
        return result

    def mass_matrix(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        """Return M(q) = sum of m_i Jv_i^T Jv_i + Ic_i Jw_i^T Jw_i (Ic_i about the centre)."""
        n = len(self.masses)
        m = np.zeros((n, n))
        for i, jac in enumerate(self.jacobians(q)):
            rotation = np.zeros(n)
            rotation[: i + 1] = 1.0
            centre_inertia = self.inertias[i] - self.masses[i] * self.centres[i] ** 2
            m += self.masses[i] * jac.T @ jac + centre_inertia * np.outer(rotation, rotation)
        return m

    def gravity_torque(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        """Return G(q) = dV/dq with V = g sum m_i y_i."""
        jacs = self.jacobians(q)
        return self.gravity * sum(m * jac[1] for m, jac in zip(self.masses, jacs, strict=True))

    def mass_matrix_derivatives(self, q: NDArray[np.float64]) -> list[NDArray[np.float64]]:
        """Return dM/dq_k for k = 1..n in closed form (``controller_fmu/src/ct_sampler.c`` too).

        With theta_j = q_1 + ... + q_j, column c of dJv_i/dq_k is column max(c, k)
        of Jv_i turned by 90 degrees, ``(-J[1], J[0])``: d(sin theta_j)/dq_k =
        cos theta_j for k <= j.  Then dM/dq_k = sum_i m_i (dJ^T J + J^T dJ); the
        rotational part of M is constant.  Links i < k do not depend on q_k.
        """
        n = len(self.masses)
        result = [np.zeros((n, n)) for _ in range(n)]
        for i, jac in enumerate(self.jacobians(q)):
            for k in range(i + 1):
                later = np.maximum(np.arange(n), k)
                turned = np.stack([-jac[1, later], jac[0, later]])
                x = self.masses[i] * (turned.T @ jac)
                result[k] += x + x.T
        return result

    def coriolis_torque(self, q: NDArray[np.float64], qd: NDArray[np.float64]) -> NDArray:
        """Return C(q, qd) qd = dM/dt qd - 1/2 d(qd^T M qd)/dq, dM/dq in closed form."""
        dm = self.mass_matrix_derivatives(q)
        m_dot = sum(d * v for d, v in zip(dm, qd, strict=True))
        return m_dot @ qd - 0.5 * np.array([qd @ d @ qd for d in dm])


class ComputedTorque:
    """Computed-torque control on a nominal arm model, kappa known.

    Parameters
    ----------
    arm : PlanarArm
        The nominal model.
    kappa : ndarray, shape (n, n)
        Control direction matrix, tau = kappa u (must be invertible).
    kp, kd : float
        Gains of the error dynamics e_ddot + kd e_dot + kp e = 0.
    angular_frequency, offset : ndarray, shape (n,)
        Of the sinusoid reference: qdd_d = -omega^2 (q_d - offset).
    """

    def __init__(
        self,
        arm: PlanarArm,
        kappa: NDArray[np.float64],
        kp: float,
        kd: float,
        angular_frequency: NDArray[np.float64],
        offset: NDArray[np.float64],
    ) -> None:
        self.arm = arm
        self.joints = len(arm.masses)
        self.kappa_inverse = np.linalg.inv(np.asarray(kappa, dtype=float))
        self.kp, self.kd = float(kp), float(kd)
        self.omega_sq = np.asarray(angular_frequency, dtype=float) ** 2
        self.offset = np.asarray(offset, dtype=float)

    @property
    def state_size(self) -> int:
        """Length of the state: zeta only (always 0); the controller is static."""
        return 1

    def initial_state(self) -> Vector:
        """Return the state at t = 0."""
        return np.zeros(1)

    def evaluate(
        self, xi: Floats, q: Floats, qd: Floats, q_ref: Floats, qd_ref: Floats
    ) -> tuple[Floats, Floats]:
        """Return the command u and d(state)/dt (zero)."""
        return self._evaluate(q, qd, q_ref, qd_ref)[0].tolist(), [0.0]

    def _evaluate(
        self, q: Floats, qd: Floats, q_ref: Floats, qd_ref: Floats
    ) -> tuple[Vector, Vector, Vector, Vector, Vector]:
        """Return u, e, e_dot, the proportional and the derivative parts of u."""
        q_, qd_, q_ref_ = np.asarray(q), np.asarray(qd), np.asarray(q_ref)
        e, e_dot = q_ref_ - q_, np.asarray(qd_ref) - qd_
        qdd_ref = -self.omega_sq * (q_ref_ - self.offset)
        m = self.arm.mass_matrix(q_)
        bias = self.arm.coriolis_torque(q_, qd_) + self.arm.gravity_torque(q_)
        bias = bias + np.asarray(self.arm.friction) * qd_
        tau = m @ (qdd_ref + self.kd * e_dot + self.kp * e) + bias
        u_p = self.kappa_inverse @ (m @ (self.kp * e))
        u_d = self.kappa_inverse @ (m @ (self.kd * e_dot))
        return self.kappa_inverse @ tau, e, e_dot, u_p, u_d

    def terms(
        self, xi: Signal, q: Signal, qd: Signal, q_ref: Signal, qd_ref: Signal
    ) -> ControlTerms:
        """Return every term of one evaluation; Psi is the commanded error acceleration."""
        q, qd, q_ref, qd_ref = (as_floats(v) for v in (q, qd, q_ref, qd_ref))
        u, e, e_dot, u_p, u_d = self._evaluate(q, qd, q_ref, qd_ref)
        return ControlTerms(
            e=e,
            e_dot=e_dot,
            psi=self.kp * e + self.kd * e_dot,
            u=u,
            u_p=u_p,
            u_i=np.zeros(self.joints),
            u_d=u_d,
            kappa_delta=0.0,
            zeta=0.0,
            nussbaum=0.0,
            effective_gain=self.kd,
            psi_hat_norm=0.0,
            state_derivative=np.zeros(1),
        )
