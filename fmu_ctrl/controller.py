"""The Nussbaum-function PID controller of the paper (section III), as pure math.

No FMU, no clock, no I/O: the controller maps measurements, references and its
own state to a command and to the time derivative of its state.  The master
integrates that derivative (continuous mode) or steps it (sampled mode).

Controller state ``xi = [integral of e (n), psi_hat (n_p), zeta (1)]``.
"""

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from fmu_ctrl.nussbaum import NussbaumFunction
from fmu_ctrl.rbf import RBFNetwork

Vector = NDArray[np.float64]


@dataclass(frozen=True)
class NussbaumPIDGains:
    """Design parameters of the Nussbaum PID.

    Parameters
    ----------
    gamma : float
        Linking parameter (> 0): k_p = 2 gamma k_delta, k_i = gamma**2 k_delta.
    k_delta : float
        Constant derivative gain k_Delta.
    alpha : float
        Weight of the NN term in kappa_Delta and in the psi_hat law.
    adaptation_gain : float
        Gamma of the psi_hat law (scalar times identity).
    sigma : float
        sigma-modification leakage of psi_hat.
    """

    gamma: float
    k_delta: float
    alpha: float
    adaptation_gain: float
    sigma: float


@dataclass(frozen=True)
class ControlTerms:
    """Every intermediate term of one controller evaluation, for recording.

    Attributes
    ----------
    e, e_dot, psi : ndarray, shape (n,)
        Position error, velocity error and filtered PID error Psi.
    u, u_p, u_i, u_d : ndarray, shape (n,)
        Command and its proportional, integral and derivative parts.
    kappa_delta : float
        Time-varying gain kappa_Delta = -alpha psi_hat . phi(x).
    zeta, nussbaum : float
        Nussbaum argument and N(zeta).
    effective_gain : float
        (k_Delta + kappa_Delta) |N(zeta)|, the loop gain of DESIGN.md §5.
    psi_hat_norm : float
        Euclidean norm of the NN weights.
    state_derivative : ndarray
        d(xi)/dt.
    """

    e: Vector
    e_dot: Vector
    psi: Vector
    u: Vector
    u_p: Vector
    u_i: Vector
    u_d: Vector
    kappa_delta: float
    zeta: float
    nussbaum: float
    effective_gain: float
    psi_hat_norm: float
    state_derivative: Vector


class NussbaumPID:
    """Nussbaum PID ``u = -(k_Delta + kappa_Delta) N(zeta) Psi`` with its adaptive laws.

    Parameters
    ----------
    joints : int
        Number of joints n.
    gains : NussbaumPIDGains
        Design parameters.
    nussbaum : callable
        N(zeta), e.g. :func:`fmu_ctrl.nussbaum.zeta2_cos`.
    rbf : RBFNetwork
        The network phi(x) over x = [e, e_dot, q, Psi].
    initial_zeta : float, optional
        zeta(0); the paper starts at 0.
    """

    def __init__(
        self,
        joints: int,
        gains: NussbaumPIDGains,
        nussbaum: NussbaumFunction,
        rbf: RBFNetwork,
        initial_zeta: float = 0.0,
    ) -> None:
        self.joints = joints
        self.gains = gains
        self.nussbaum = nussbaum
        self.rbf = rbf
        self.initial_zeta = float(initial_zeta)
        n = joints
        # Views into xi and into d(xi)/dt, fixed once so the hot path only slices.
        self._integral = slice(0, n)
        self._weights = slice(n, n + rbf.nodes)
        self._zeta = n + rbf.nodes

    @property
    def state_size(self) -> int:
        """Length of the controller state xi: n + n_p + 1."""
        return self.joints + self.rbf.nodes + 1

    def initial_state(self) -> Vector:
        """Return xi(0): zero integral, zero weights, zeta(0).

        Returns
        -------
        ndarray, shape (state_size,)
        """
        xi = np.zeros(self.state_size)
        xi[self._zeta] = self.initial_zeta
        return xi

    def command_and_derivative(
        self, xi: Vector, q: Vector, qd: Vector, q_ref: Vector, qd_ref: Vector
    ) -> tuple[Vector, Vector]:
        """Return the command u and d(xi)/dt: the hot path of every mode.

        Parameters
        ----------
        xi : ndarray, shape (state_size,)
            Controller state.
        q, qd : ndarray, shape (n,)
            Measured joint positions and velocities.
        q_ref, qd_ref : ndarray, shape (n,)
            Desired joint positions and velocities.

        Returns
        -------
        u : ndarray, shape (n,)
            Command to the plant.
        dxi : ndarray, shape (state_size,)
            Time derivative of the controller state.
        """
        g = self.gains
        e = q_ref - q
        e_dot = qd_ref - qd
        psi_hat = xi[self._weights]
        psi = 2.0 * g.gamma * e + g.gamma * g.gamma * xi[self._integral] + e_dot
        phi = self.rbf.activations(np.concatenate((e, e_dot, q, psi)))
        gain = g.k_delta - g.alpha * (psi_hat @ phi)
        psi_sq = psi @ psi
        u = (-gain * float(self.nussbaum(xi[self._zeta]))) * psi
        dxi = np.empty_like(xi)
        dxi[self._integral] = e
        dxi[self._weights] = -g.adaptation_gain * (g.alpha * psi_sq * phi + g.sigma * psi_hat)
        dxi[self._zeta] = gain * psi_sq
        return u, dxi

    def terms(
        self, xi: Vector, q: Vector, qd: Vector, q_ref: Vector, qd_ref: Vector
    ) -> ControlTerms:
        """Return every term of one evaluation (slower than the hot path; for recording).

        Parameters
        ----------
        xi, q, qd, q_ref, qd_ref : ndarray
            As for :meth:`command_and_derivative`.

        Returns
        -------
        ControlTerms
        """
        g = self.gains
        e = q_ref - q
        e_dot = qd_ref - qd
        integral = xi[self._integral]
        psi_hat = xi[self._weights]
        zeta = float(xi[self._zeta])
        psi = 2.0 * g.gamma * e + g.gamma * g.gamma * integral + e_dot
        phi = self.rbf.activations(np.concatenate((e, e_dot, q, psi)))
        kappa_delta = float(-g.alpha * (psi_hat @ phi))
        gain = g.k_delta + kappa_delta
        n_zeta = float(self.nussbaum(zeta))
        factor = -gain * n_zeta
        _, dxi = self.command_and_derivative(xi, q, qd, q_ref, qd_ref)
        return ControlTerms(
            e=e,
            e_dot=e_dot,
            psi=psi,
            u=factor * psi,
            u_p=factor * 2.0 * g.gamma * e,
            u_i=factor * g.gamma * g.gamma * integral,
            u_d=factor * e_dot,
            kappa_delta=kappa_delta,
            zeta=zeta,
            nussbaum=n_zeta,
            effective_gain=gain * abs(n_zeta),
            psi_hat_norm=float(np.linalg.norm(psi_hat)),
            state_derivative=dxi,
        )
