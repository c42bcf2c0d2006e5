"""Partial derivatives of the Nussbaum PID's command and state derivative, in closed form.

The stiff solvers (LSODA, BDF, Radau) of continuous mode need the Jacobian of
the closed loop.  Left to themselves they difference the whole right-hand side
once per state, FMU included; the controller's part, most of the state, is
known in closed form.  This module differentiates the equations of
:meth:`fmu_ctrl.controllers.nussbaum_pid.NussbaumPID.command_and_derivative`
(docs/theory.md, the controller; the paper, section III)::

    e = q_d - q,  e_dot = qd_d - qd,  Psi = 2 gamma e + gamma^2 I + e_dot
    phi_j = exp(-||x - c_j 1||^2 / (2 w^2)),  x = [e, e_dot, q, Psi]
    G = k_Delta - alpha psi_hat . phi,  S = Psi . Psi
    u = -G N(zeta) Psi
    d/dt [I, psi_hat, zeta] = [e, -Gamma (alpha S phi + sigma psi_hat), G D]
    D = max(0, S - delta^2)   (D = S without a zeta dead zone delta)

with respect to q, qd and xi = [I, psi_hat, zeta].  D has a kink at
S = delta^2: dD/dS is 0 below it, 1 above, and 0 at the kink itself (the dead
zone's side, where zeta rests; docs/theory.md §2.8).  Pure math: numpy only.
"""

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from fmu_ctrl.controllers.nussbaum import SLOPES, NussbaumFunction, scalar_nussbaum
from fmu_ctrl.controllers.nussbaum_pid import NussbaumPID

Matrix = NDArray[np.float64]


def nussbaum_slope(function: NussbaumFunction) -> Callable[[float], float]:
    """Return dN/dzeta as a function of one float.

    The closed form for the registered functions; for any other, a central
    difference of the function itself (a Jacobian only steers the solver's
    Newton iteration, so its accuracy bounds the speed, never the result).
    """
    if function in SLOPES:
        return SLOPES[function]
    scalar = scalar_nussbaum(function)

    def central_difference(zeta: float) -> float:
        h = 1e-6 * max(1.0, abs(zeta))
        return (scalar(zeta + h) - scalar(zeta - h)) / (2.0 * h)

    return central_difference


@dataclass(frozen=True)
class ControllerJacobian:
    """Partial derivatives of u and d(xi)/dt at one point.

    Attributes
    ----------
    du_dq, du_dqd : ndarray, shape (n, n)
    du_dxi : ndarray, shape (n, state_size)
    dxi_dq, dxi_dqd : ndarray, shape (state_size, n)
    dxi_dxi : ndarray, shape (state_size, state_size)
    """

    du_dq: Matrix
    du_dqd: Matrix
    du_dxi: Matrix
    dxi_dq: Matrix
    dxi_dqd: Matrix
    dxi_dxi: Matrix


def controller_jacobian(
    controller: NussbaumPID,
    xi: NDArray[np.float64],
    q: NDArray[np.float64],
    qd: NDArray[np.float64],
    q_ref: NDArray[np.float64],
    qd_ref: NDArray[np.float64],
) -> ControllerJacobian:
    """Return the partial derivatives of the controller's u and d(xi)/dt at one point.

    Parameters
    ----------
    controller : NussbaumPID
    xi, q, qd, q_ref, qd_ref : ndarray
        The state [I, psi_hat, zeta] and the measured and desired q, qd (n each), as for
        :meth:`NussbaumPID.evaluate`.
    """
    g, rbf = controller.gains, controller.rbf
    n, m = controller.joints, rbf.nodes
    size = n + m + 1
    e, e_dot = q_ref - q, qd_ref - qd
    integral, psi_hat, zeta = xi[:n], xi[n : n + m], float(xi[n + m])
    gamma_sq = g.gamma * g.gamma
    psi = 2.0 * g.gamma * e + gamma_sq * integral + e_dot
    x = np.concatenate((e, e_dot, q, psi))
    phi = rbf.activations(x)
    # d phi_j / dx = -phi_j (x - c_j) / w^2, one row per node, columns [e, e_dot, q, Psi].
    dphi_dx = (phi / -(rbf.width * rbf.width))[:, None] * (x[None, :] - rbf.centres[:, None])
    de, de_dot, dq, dpsi = (dphi_dx[:, k * n : (k + 1) * n] for k in range(4))
    # v = [q, qd, I]: x depends on them through e = q_d - q, e_dot = qd_d - qd and Psi,
    # with dPsi/dv = c_v * identity for c = (-2 gamma, -1, gamma^2).
    coefficient = np.repeat([-2.0 * g.gamma, -1.0, gamma_sq], n)
    dphi = np.hstack((dq - de + coefficient[0] * dpsi, -de_dot - dpsi, gamma_sq * dpsi))
    dpsi_dv = np.hstack((np.eye(n),) * 3) * coefficient  # (n, 3n)
    gain = g.k_delta - g.alpha * float(psi_hat @ phi)
    psi_sq = float(psi @ psi)
    n_zeta = scalar_nussbaum(controller.nussbaum)(zeta)
    slope = nussbaum_slope(controller.nussbaum)(zeta)
    dgain = -g.alpha * np.concatenate(
        (psi_hat @ dphi, phi, [0.0])
    )  # over [q, qd, I, psi_hat, zeta]
    dsq = np.zeros(3 * n + m + 1)
    dsq[: 3 * n] = 2.0 * psi[np.arange(3 * n) % n] * coefficient
    drive, ddrive = zeta_drive_and_slope(psi_sq, g.zeta_dead_zone, dsq)
    # One matrix: rows [u, d(xi)/dt], columns [q, qd, I, psi_hat, zeta].
    jac = np.zeros((n + size, 2 * n + size))
    jac[:n] = -n_zeta * np.outer(psi, dgain)
    jac[:n, : 3 * n] -= n_zeta * gain * dpsi_dv
    jac[:n, -1] = -gain * slope * psi
    jac[n : 2 * n, :n] = -np.eye(n)  # dI/dt = e
    rate = -g.adaptation_gain
    rows = slice(2 * n, 2 * n + m)
    jac[rows] = rate * g.alpha * np.outer(phi, dsq)
    jac[rows, : 3 * n] += rate * g.alpha * psi_sq * dphi
    jac[rows, 3 * n : 3 * n + m] += rate * g.sigma * np.eye(m)
    jac[-1] = drive * dgain + gain * ddrive
    return controller_blocks(jac, n)


def zeta_drive_and_slope(
    psi_sq: float, dead_zone: float, dsq: NDArray[np.float64]
) -> tuple[float, NDArray[np.float64]]:
    """Return zeta's drive D = max(0, S - delta^2) and its gradient from dS, the gradient of S.

    Without a dead zone D = S and the gradient is dS itself.  At the kink
    (S = delta^2 exactly) the derivative of the dead zone's side, 0, is taken.
    """
    if not dead_zone:
        return psi_sq, dsq
    excess = psi_sq - dead_zone * dead_zone
    return (excess, dsq) if excess > 0.0 else (0.0, np.zeros_like(dsq))


def controller_blocks(jac: Matrix, joints: int) -> ControllerJacobian:
    """Return the blocks of one matrix, rows [u, d(xi)/dt], columns [q, qd, xi] (views)."""
    n = joints
    return ControllerJacobian(
        du_dq=jac[:n, :n],
        du_dqd=jac[:n, n : 2 * n],
        du_dxi=jac[:n, 2 * n :],
        dxi_dq=jac[n:, :n],
        dxi_dqd=jac[n:, n : 2 * n],
        dxi_dxi=jac[n:, 2 * n :],
    )
