"""The Nussbaum-function PID controller of the paper (section III), as pure math.

No FMU, no clock, no I/O: the controller maps measurements, references and its
own state to a command and to the time derivative of its state.  The master
integrates that derivative (continuous mode) or steps it (sampled mode).

Controller state ``xi = [integral of e (n), psi_hat (n_p), zeta (1)]``.
The equations as implemented, and the choices the paper leaves open, are in
``docs/theory.md`` §2 and §4.

References
----------
.. [1] H. Rahimi Nohooji and H. Voos, "Nussbaum Function Based Approach for
   Tracking Control of Robot Manipulators," conference paper, University of
   Luxembourg (SnT), section III: the control law, the linked
   gains and the adaptive laws for psi_hat and zeta; section IV: the gains and
   network of its simulation.
"""

import math
from dataclasses import dataclass
from operator import mul, sub

import numpy as np
from numpy.typing import NDArray

from fmu_ctrl.controllers.nussbaum import NussbaumFunction, scalar_nussbaum
from fmu_ctrl.controllers.rbf import RBFNetwork

Vector = NDArray[np.float64]
Floats = list[float]  # what the hot path computes on
#: A signal :meth:`NussbaumPID.terms` and its twins take: a vector or a list of floats.
Signal = Vector | Floats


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
    zeta_dead_zone : float, optional
        delta >= 0: zeta's drive ``|Psi|^2`` becomes ``max(0, |Psi|^2 - delta^2)``
        (docs/theory.md §2.8); 0, the default, is the paper's law exactly.
    """

    gamma: float
    k_delta: float
    alpha: float
    adaptation_gain: float
    sigma: float
    zeta_dead_zone: float = 0.0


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
        (k_Delta + kappa_Delta) |N(zeta)|, the loop gain of the design review
        (docs/theory.md §2.3, §5.2).
    psi_hat_norm : float
        Euclidean norm of the NN weights.
    state_derivative : ndarray
        d(xi)/dt.
    extra : tuple of float
        A controller's own results columns after the scalars (the sign-switching
        PID's directions and switch counts); empty for the Nussbaum PID.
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
    extra: tuple[float, ...] = ()


class NussbaumPID:
    """Nussbaum PID ``u = -(k_Delta + kappa_Delta) N(zeta) Psi`` with its adaptive laws.

    Parameters
    ----------
    joints : int
        Number of joints n.
    gains : NussbaumPIDGains
        Design parameters.
    nussbaum : callable
        N(zeta), e.g. :func:`fmu_ctrl.controllers.nussbaum.zeta2_cos`.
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
        self._scalar_nussbaum = scalar_nussbaum(nussbaum)
        self._dead_zone_sq = gains.zeta_dead_zone * gains.zeta_dead_zone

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

    def evaluate(
        self, xi: Floats, q: Floats, qd: Floats, q_ref: Floats, qd_ref: Floats
    ) -> tuple[Floats, Floats]:
        """Return the command u and d(xi)/dt on Python floats: the hot path of every mode.

        The equations of :meth:`command_and_derivative` (docs/theory.md §2) on
        lists: for a few joints and a few tens of nodes a numpy call (about a
        microsecond each) costs more than the arithmetic it does.

        Parameters
        ----------
        xi : list of float, length state_size
            Controller state.
        q, qd : list of float, length n
            Measured joint positions and velocities.
        q_ref, qd_ref : list of float, length n
            Desired joint positions and velocities.

        Returns
        -------
        u : list of float, length n
            Command to the plant.
        dxi : list of float, length state_size
            Time derivative of the controller state.
        """
        return self._evaluate(xi, q, qd, q_ref, qd_ref)[:2]

    def _evaluate(
        self, xi: Floats, q: Floats, qd: Floats, q_ref: Floats, qd_ref: Floats
    ) -> tuple[Floats, Floats, Floats, Floats, Floats, float, float]:
        """Return u, d(xi)/dt, e, e_dot, Psi, kappa_Delta and N(zeta) (see :meth:`evaluate`)."""
        g = self.gains
        n, zeta = self.joints, self._zeta
        two_gamma, gamma_sq = 2.0 * g.gamma, g.gamma * g.gamma
        # map over operator functions: no per-element bytecode, unlike a comprehension.
        e = list(map(sub, q_ref, q))
        e_dot = list(map(sub, qd_ref, qd))
        psi = [two_gamma * a + gamma_sq * b + c for a, b, c in zip(e, xi[:n], e_dot, strict=True)]
        phi = self.rbf.activations_floats(e + e_dot + list(q) + psi)
        psi_hat = xi[n:zeta]
        kappa_delta = -(g.alpha * sum(map(mul, psi_hat, phi)))
        gain = g.k_delta + kappa_delta
        psi_sq = sum(map(mul, psi, psi))
        dead_sq = self._dead_zone_sq
        # zeta's drive, the part of |Psi|^2 above the dead zone; max(excess, 0.0), not
        # max(0.0, excess): a NaN stays NaN.
        excess = max(psi_sq - dead_sq, 0.0) if dead_sq else psi_sq
        n_zeta = self._scalar_nussbaum(xi[zeta])
        factor = -gain * n_zeta
        drive, leak, rate = g.alpha * psi_sq, g.sigma, -g.adaptation_gain
        d_psi_hat = [rate * (drive * p + leak * w) for p, w in zip(phi, psi_hat, strict=True)]
        u = [factor * p for p in psi]
        return u, e + d_psi_hat + [gain * excess], e, e_dot, psi, kappa_delta, n_zeta

    def command_and_derivative(
        self, xi: Vector, q: Vector, qd: Vector, q_ref: Vector, qd_ref: Vector
    ) -> tuple[Vector, Vector]:
        """Return the command u and d(xi)/dt, vectorised: the reference form of :meth:`evaluate`.

        The equations written once more with numpy, as docs/theory.md §2
        states them; the tests hold :meth:`evaluate` to it and the pure-numpy
        benchmark loop uses it.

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
        dxi[self._zeta] = gain * zeta_drive(psi_sq, g.zeta_dead_zone)
        return u, dxi

    def terms(
        self, xi: Signal, q: Signal, qd: Signal, q_ref: Signal, qd_ref: Signal
    ) -> ControlTerms:
        """Return every term of one evaluation, for recording.

        The same computation as :meth:`evaluate`, so what is recorded is what
        the master applies.

        Parameters
        ----------
        xi, q, qd, q_ref, qd_ref : ndarray or list of float
            As for :meth:`evaluate`.

        Returns
        -------
        ControlTerms
        """
        g = self.gains
        xi, q, qd, q_ref, qd_ref = (as_floats(v) for v in (xi, q, qd, q_ref, qd_ref))
        u, dxi, e, e_dot, psi, kappa_delta, n_zeta = self._evaluate(xi, q, qd, q_ref, qd_ref)
        gain = g.k_delta + kappa_delta
        factor = -gain * n_zeta
        two_gamma_factor, gamma_sq_factor = factor * 2.0 * g.gamma, factor * g.gamma * g.gamma
        psi_hat = xi[self._weights]
        u_p = [two_gamma_factor * v for v in e]
        u_i = [gamma_sq_factor * v for v in xi[self._integral]]
        u_d = [factor * v for v in e_dot]
        # One array cut into views: a numpy call per term costs more than the terms (a row each
        # output sample).
        n = self.joints
        values = np.array(e + e_dot + psi + u + u_p + u_i + u_d + dxi)
        e_, e_dot_, psi_, u_, u_p_, u_i_, u_d_ = (values[k : k + n] for k in range(0, 7 * n, n))
        dxi_ = values[7 * n :]
        return ControlTerms(
            e=e_,
            e_dot=e_dot_,
            psi=psi_,
            u=u_,
            u_p=u_p_,
            u_i=u_i_,
            u_d=u_d_,
            kappa_delta=kappa_delta,
            zeta=xi[self._zeta],
            nussbaum=n_zeta,
            effective_gain=gain * abs(n_zeta),
            psi_hat_norm=math.sqrt(sum(map(mul, psi_hat, psi_hat))),
            state_derivative=dxi_,
        )


def zeta_drive(psi_sq: float, dead_zone: float) -> float:
    """Return zeta's drive ``max(0, |Psi|^2 - delta^2)`` of the ``zeta_dead_zone`` delta.

    The paper's ``|Psi|^2`` itself when delta is 0 (docs/theory.md §2.8).
    """
    return float(np.maximum(psi_sq - dead_zone * dead_zone, 0.0)) if dead_zone else psi_sq


def as_floats(values: Signal) -> Floats:
    """Return a vector as a new list, what :meth:`NussbaumPID.evaluate` takes."""
    return values.tolist() if isinstance(values, np.ndarray) else list(values)
