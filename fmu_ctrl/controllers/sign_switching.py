"""The sign-switching PID: the linked-gain PID with each joint's control direction searched for.

Pure math, no FMU, no clock, no I/O.  One scalar Nussbaum gain flips the sign
of the whole command vector, so it cannot serve an arm with one motor wired
reversed (kappa = diag(1, -1)); and its search never rests while the arm
holds a load (docs/theory.md §11).  This controller keeps the known-sign PID's
structure and gain, and decides each joint's sign d_i by a monitoring rule:

    Psi_i   = 2 gamma e_i + gamma^2 int e_i + e_dot_i
    u_i     = d_i K Psi_i
    V_i     = Psi_i^2,   dVbar_i/dt = (V_i - Vbar_i) / tau     (Vbar_i(0) = V_i(0))
    switch  d_i -> -d_i  when  V_i >= c Vbar_i  and  V_i >= (eps rho^k_i)^2

A wrong sign makes joint i a positive-feedback loop: Psi_i grows
exponentially (at about K / m) or, at a torque limit, like a polynomial, and
either growth outruns its own lagged average by the ratio c within about
tau.  With the right sign Psi_i settles at the holding torque over K, which
changes on the time scale of the reference, far slower than tau.  At a
switch Vbar_i restarts at V_i and the floor eps rho^k_i grows, so a joint
switches finitely often however the constants were chosen.

State ``xi = [int e (n), Vbar (n), d (n), k (n), zeta (1)]``: d and k are
piecewise constant (zero derivative, changed only at a switch); the last
entry is the zeta slot every controller of the loops carries (always 0).
"""

from collections.abc import Callable
from dataclasses import dataclass
from operator import sub

import numpy as np

from fmu_ctrl.controllers.nussbaum_pid import ControlTerms, Floats, Signal, Vector, as_floats


@dataclass(frozen=True)
class SwitchingLogic:
    """When a joint's sign is switched (the monitoring rule of the module docstring).

    Attributes
    ----------
    ratio : float
        c > 1: V_i must reach c times its lagged average.
    time_constant : float
        tau > 0 of the lagged average, s.
    threshold : float
        eps > 0: |Psi_i| must also reach eps rho^k_i (k_i switches so far).
    threshold_growth : float
        rho >= 1, the floor's growth per switch.
    """

    ratio: float = 1.5
    time_constant: float = 0.02
    threshold: float = 0.05
    threshold_growth: float = 2.0


class SignSwitchingPID:
    """Linked-gain PID ``u_i = d_i K Psi_i`` with each sign d_i found by switching.

    Parameters
    ----------
    joints : int
        Number of joints n.
    gamma : float
        Linking parameter (> 0): k_p = 2 gamma K, k_i = gamma^2 K, k_d = K.
    gain : float
        K > 0.
    logic : SwitchingLogic
        The monitoring rule.
    initial_direction : sequence of int, optional
        d(0) per joint (+1 each by default): a guess, not knowledge.
    """

    def __init__(
        self,
        joints: int,
        gamma: float,
        gain: float,
        logic: SwitchingLogic,
        initial_direction: tuple[int, ...] | None = None,
    ) -> None:
        self.joints = joints
        self.gamma = float(gamma)
        self.gain = float(gain)
        self.logic = logic
        self.initial_direction = tuple(initial_direction or (1,) * joints)
        n = joints
        self.average = slice(n, 2 * n)
        self.direction = slice(2 * n, 3 * n)
        self.switches = slice(3 * n, 4 * n)

    @property
    def state_size(self) -> int:
        """Length of the state: int e, Vbar, d, k (n each) and the zeta slot."""
        return 4 * self.joints + 1

    def initial_state(self) -> Vector:
        """Return the state before the first measurement (Vbar is set by :meth:`started`)."""
        xi = np.zeros(self.state_size)
        xi[self.direction] = self.initial_direction
        return xi

    def started(self, xi: Floats, q: Floats, qd: Floats, q_ref: Floats, qd_ref: Floats) -> Floats:
        """Return the state at t = 0 with Vbar_i = Psi_i(0)^2: no growth seen before the start."""
        xi = list(xi)
        xi[self.average] = [p * p for p in self.psi(xi, q, qd, q_ref, qd_ref)]
        return xi

    def psi(self, xi: Floats, q: Floats, qd: Floats, q_ref: Floats, qd_ref: Floats) -> Floats:
        """Return the filtered PID error Psi (docs/theory.md §2.1)."""
        two_gamma, gamma_sq = 2.0 * self.gamma, self.gamma * self.gamma
        e = map(sub, q_ref, q)
        e_dot = map(sub, qd_ref, qd)
        integral = xi[: self.joints]
        terms = zip(e, integral, e_dot, strict=True)
        return [two_gamma * a + gamma_sq * b + c for a, b, c in terms]

    def evaluate(
        self, xi: Floats, q: Floats, qd: Floats, q_ref: Floats, qd_ref: Floats
    ) -> tuple[Floats, Floats]:
        """Return the command u and d(xi)/dt (see :meth:`NussbaumPID.evaluate`)."""
        return self._evaluate(xi, q, qd, q_ref, qd_ref)[:2]

    def _evaluate(
        self, xi: Floats, q: Floats, qd: Floats, q_ref: Floats, qd_ref: Floats
    ) -> tuple[Floats, Floats, Floats, Floats, Floats]:
        """Return u, d(xi)/dt, e, e_dot and Psi."""
        n, k = self.joints, self.gain
        e = list(map(sub, q_ref, q))
        e_dot = list(map(sub, qd_ref, qd))
        psi = self.psi(xi, q, qd, q_ref, qd_ref)
        u = [d * k * p for d, p in zip(xi[self.direction], psi, strict=True)]
        rate = 1.0 / self.logic.time_constant
        d_average = [rate * (p * p - v) for p, v in zip(psi, xi[self.average], strict=True)]
        return u, e + d_average + [0.0] * (2 * n + 1), e, e_dot, psi

    def switch_margins(
        self, xi: Floats, q: Floats, qd: Floats, q_ref: Floats, qd_ref: Floats
    ) -> Floats:
        """Return per joint how far V_i is past the switching threshold (>= 0: switch).

        ``V_i - max(c Vbar_i, (eps rho^k_i)^2)``: continuous in the state, so a
        continuous-time loop can locate its zero crossing as an event.
        """
        logic = self.logic
        psi = self.psi(xi, q, qd, q_ref, qd_ref)
        margins = []
        for p, v, k in zip(psi, xi[self.average], xi[self.switches], strict=True):
            floor = logic.threshold * logic.threshold_growth**k
            margins.append(p * p - max(logic.ratio * v, floor * floor))
        return margins

    def switched(
        self, xi: Floats, joints: list[int], q: Floats, qd: Floats, q_ref: Floats, qd_ref: Floats
    ) -> Floats:
        """Return the state after switching the sign of `joints` now.

        d_i changes sign, k_i counts the switch and Vbar_i restarts at V_i, so
        the growth that triggered the switch is not held against the new sign.
        """
        n = self.joints
        xi = list(xi)
        psi = self.psi(xi, q, qd, q_ref, qd_ref)
        for i in joints:
            xi[2 * n + i] = -xi[2 * n + i]
            xi[3 * n + i] += 1.0
            xi[n + i] = psi[i] * psi[i]
        return xi

    def step_switches(
        self, xi: Floats, q: Floats, qd: Floats, q_ref: Floats, qd_ref: Floats
    ) -> Floats:
        """Return the state after the switches due at this sample (sampled mode)."""
        margins = self.switch_margins(xi, q, qd, q_ref, qd_ref)
        due = [i for i, m in enumerate(margins) if m >= 0.0]
        return self.switched(xi, due, q, qd, q_ref, qd_ref) if due else xi

    def terms(
        self, xi: Signal, q: Signal, qd: Signal, q_ref: Signal, qd_ref: Signal
    ) -> ControlTerms:
        """Return every term of one evaluation; ``N`` is recorded as -d_1, ``extra`` as d and k."""
        xi, q, qd, q_ref, qd_ref = (as_floats(v) for v in (xi, q, qd, q_ref, qd_ref))
        u, dxi, e, e_dot, psi = self._evaluate(xi, q, qd, q_ref, qd_ref)
        n, k = self.joints, self.gain
        d = xi[self.direction]
        gamma = self.gamma
        return ControlTerms(
            e=np.array(e),
            e_dot=np.array(e_dot),
            psi=np.array(psi),
            u=np.array(u),
            u_p=np.array([s * k * 2.0 * gamma * v for s, v in zip(d, e, strict=True)]),
            u_i=np.array([s * k * gamma * gamma * v for s, v in zip(d, xi[:n], strict=True)]),
            u_d=np.array([s * k * v for s, v in zip(d, e_dot, strict=True)]),
            kappa_delta=0.0,
            zeta=0.0,
            nussbaum=-float(d[0]),
            effective_gain=k,
            psi_hat_norm=0.0,
            state_derivative=np.array(dxi),
            extra=(*d, *xi[self.switches]),
        )


def switching_column_names(joints: int) -> list[str]:
    """Return the extra results columns of the sign-switching PID (its ``terms().extra``)."""
    names = [f"direction[{i}]" for i in range(1, joints + 1)]
    return names + [f"switches[{i}]" for i in range(1, joints + 1)]


def first_switch_time(
    t0: float, t1: float, margin_at: Callable[[float], float], tolerance: float
) -> float:
    """Return the earliest time in (t0, t1] where a margin reaches 0, by bisection.

    `margin_at(t)` is the largest switch margin at t: negative at t0, >= 0 at
    t1.  Bisection keeps the bracket's right end on the switching side, so the
    returned time always has a margin >= 0 (the switch is then due there).
    """
    low, high = t0, t1
    while high - low > tolerance * max(1.0, abs(high)):
        middle = 0.5 * (low + high)
        if margin_at(middle) >= 0.0:
            high = middle
        else:
            low = middle
    return high
