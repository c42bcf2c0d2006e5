"""The deployment layer: what the paper's law needs to run on a sampled target.

Pure math, no I/O and no python-control: the caller hands in the gain bound
(``margin * K_max(h)``, computed by :mod:`fmu_ctrl.analysis.deployment_setup`).
The layer wraps a :class:`~fmu_ctrl.controllers.nussbaum_pid.NussbaumPID` and, at every
control step,

1. **gain guard**: scales the command so that the effective gain applied to
   the plant, ``K = (k_Delta + kappa_Delta) |N(zeta)|``, never exceeds the
   bound;
2. **soft start**: ramps the command from 0 to 1 over the first ``T_s`` s;
3. **actuator limits**: clips each joint's change per second at ``rate_max``
   and its magnitude at ``u_max``;
4. **anti-windup** (``"freeze"``, the default, or ``"conditional"``): the
   adaptation sees the command that was applied, not the one that was asked
   for.  zeta integrates
   ``lambda (k_Delta + kappa_Delta) |Psi|^2``, where lambda is the part of the
   asked-for command that reached the plant (1 without any bound, below 1 at
   the guard, the ramp or a limit), so the Nussbaum search keeps moving while
   the direction is wrong but does not wind up at a bound; the drive of
   psi_hat stops while any bound acts (it could only raise a gain that is not
   applied); the integral of e_i stops while joint i is at a limit and
   integrating would grow ``|Psi_i|``.  ``"freeze"`` also stops zeta while
   the guard acts (more gain cannot be applied there); ``"none"`` is the
   plain clip;
5. **zeta leakage and rate bound**: an optional ``-sigma_zeta * zeta`` term
   and an optional bound on |d zeta/dt|, so that one step cannot skip a lobe
   of N;
6. **discretisation**: ``"euler"`` as the plain sampled loop, or
   ``"exact"``: psi_hat's law integrated exactly over the period with its
   inputs held (the sigma leak as an exponential) and the integral of e by the
   trapezoid rule.

``docs/deployment.md`` says why this scheme, with the measurements.
"""

import math
from dataclasses import dataclass, field
from operator import mul, sub
from typing import Any

from fmu_ctrl.controllers.nussbaum_pid import Floats, NussbaumPID

#: Discretisations of the controller states the layer offers.
DISCRETIZATIONS = ("euler", "exact")

#: Anti-windup schemes the layer offers.
ANTI_WINDUP = ("conditional", "freeze", "none")


@dataclass(frozen=True)
class Deployment:
    """The scenario's ``controller.deployment`` block (the layer is on when present).

    Attributes
    ----------
    gain_guard_margin : float or None
        Sampled mode: K is held at or below ``margin * K_max(h)``; None = no guard.
    gain_bound : float or None
        An absolute bound on K; with a margin too, the smaller bound applies.
    u_max : tuple of float or None
        Per-joint command limit |u_i| <= u_max[i], N m.
    rate_max : tuple of float or None
        Per-joint limit on |du_i/dt|, N m/s.
    anti_windup : str
        One of :data:`ANTI_WINDUP`.
    discretization : str
        One of :data:`DISCRETIZATIONS`.
    zeta_leak : float
        sigma_zeta >= 0 of the leak term ``-sigma_zeta * zeta``, 1/s.
    zeta_rate_max : float or None
        Bound on |d zeta/dt|, 1/s; None = none.
    zeta_torque_scale : float or None
        U, N m: zeta integrates as if the command were limited at U, i.e. its
        rate is scaled by ``min(lambda, U / max_i |u_cmd_i|)`` instead of the
        applied fraction lambda; None = no scaling.
    freeze_release : float or None
        r > 1, with ``"freeze"``: the freeze of zeta at the guard is released
        (zeta integrates lambda-scaled, as with ``"conditional"``) while
        ``|Psi|^2`` exceeds r times its value when the guard engaged, so a
        wrong-sign lobe that the guard caught cannot hold zeta; None = never.
    zeta_dead_zone : float
        delta >= 0: zeta's drive ``|Psi|^2`` becomes ``max(0, |Psi|^2 - delta^2)``,
        so zeta rests once ``|Psi| <= delta``; 0 = none.
    soft_start : float
        Ramp time T_s >= 0 of the command, s (0 = none).
    """

    gain_guard_margin: float | None = None
    gain_bound: float | None = None
    u_max: tuple[float, ...] | None = None
    rate_max: tuple[float, ...] | None = None
    anti_windup: str = "freeze"
    discretization: str = "euler"
    zeta_leak: float = 0.0
    zeta_rate_max: float | None = None
    zeta_torque_scale: float | None = None
    zeta_dead_zone: float = 0.0
    freeze_release: float | None = None
    soft_start: float = 0.0


def enforced_gain_bound(deployment: Deployment, k_max: float | None) -> float:
    """Return the bound on K the guard enforces: ``min(margin * K_max(h), gain_bound)``.

    Parameters
    ----------
    deployment : Deployment
    k_max : float or None
        K_max(h) of the design review (None in continuous mode).

    Returns
    -------
    float
        ``math.inf`` when nothing bounds K.
    """
    bound = math.inf
    if deployment.gain_guard_margin is not None and k_max is not None:
        bound = deployment.gain_guard_margin * k_max
    if deployment.gain_bound is not None:
        bound = min(bound, deployment.gain_bound)
    return bound


@dataclass
class BoundCounts:
    """How many control steps each bound acted in, for the summary's time fractions."""

    steps: int = 0
    guard: int = 0
    saturated: list[int] = field(default_factory=list)
    rate_limited: list[int] = field(default_factory=list)

    def fractions(self) -> dict[str, float | list[float]]:
        """Return the fraction of control steps at each bound."""
        total = max(self.steps, 1)
        return {
            "guard_active": self.guard / total,
            "u_saturated": [k / total for k in self.saturated],
            "rate_limited": [k / total for k in self.rate_limited],
        }


def bounds_summary(gain_bound: float, counts: BoundCounts) -> dict[str, Any]:
    """Return the summary's ``deployment`` entry: ``K_bound`` (None if infinite) and the fractions.

    Parameters
    ----------
    gain_bound : float
        The bound on K the guard enforced (``math.inf``: none).
    counts : BoundCounts
        The steps at each bound over the run.
    """
    bound = gain_bound if math.isfinite(gain_bound) else None
    return {"K_bound": bound, "fraction_of_steps": counts.fractions()}


def deployment_column_names(joints: int) -> list[str]:
    """Return the extra results columns of a deployed run (:meth:`DeployedController.row`)."""
    per_joint = [f"u_cmd[{i}]" for i in range(1, joints + 1)]
    per_joint += [f"u_at_limit[{i}]" for i in range(1, joints + 1)]
    return [*per_joint, "guard_active", "K_applied"]


class CommandBounds:
    """What every deployed controller shares: the guard's bound, soft start, limits, counters.

    Parameters
    ----------
    joints : int
        Number of joints n.
    deployment : Deployment
    period : float
        Control period h, s.
    gain_bound : float
        The bound on K the guard enforces (``math.inf`` for none), e.g. from
        :func:`enforced_gain_bound`.
    """

    def __init__(self, joints: int, deployment: Deployment, period: float, gain_bound: float):
        self.deployment = deployment
        self.period = period
        self.gain_bound = gain_bound
        self.joints = joints
        self.counts = BoundCounts(saturated=[0] * joints, rate_limited=[0] * joints)
        self.u_last: Floats = [0.0] * joints
        # What the last step did, for the results row.
        self.xi_used: Floats = []
        self._u_cmd: Floats = [0.0] * joints
        self._at_limit: list[bool] = [False] * joints
        self._guard = False
        self._k_applied = 0.0

    def summary(self) -> dict[str, Any]:
        """Return the enforced gain bound and the fraction of control steps at each bound."""
        return bounds_summary(self.gain_bound, self.counts)

    def row(self) -> list[float]:
        """Return the extra results columns of the last step (:func:`deployment_column_names`)."""
        flags = [1.0 if flag else 0.0 for flag in self._at_limit]
        return [*self._u_cmd, *flags, 1.0 if self._guard else 0.0, self._k_applied]

    def _ramp(self, t: float) -> float:
        """Return the soft-start factor min(1, t / T_s)."""
        ramp_time = self.deployment.soft_start
        return min(1.0, t / ramp_time) if ramp_time > 0.0 else 1.0

    def _limit(self, u_cmd: Floats) -> tuple[Floats, list[bool]]:
        """Return the command after the rate and magnitude limits, and which joints hit one."""
        d = self.deployment
        u = list(u_cmd)
        at_limit = [False] * self.joints
        if d.rate_max is not None:
            for i, rate in enumerate(d.rate_max):
                change = u[i] - self.u_last[i]
                if abs(change) > rate * self.period:
                    u[i] = self.u_last[i] + math.copysign(rate * self.period, change)
                    at_limit[i] = True
                    self.counts.rate_limited[i] += 1
        if d.u_max is not None:
            for i, bound in enumerate(d.u_max):
                if abs(u[i]) > bound:
                    u[i] = math.copysign(bound, u[i])
                    at_limit[i] = True
                    self.counts.saturated[i] += 1
        return u, at_limit

    def _note(self, u_cmd: Floats, at_limit: list[bool], guard: bool, k_applied: float) -> None:
        """Keep what the step did for :meth:`row` and count it."""
        self._u_cmd, self._at_limit = u_cmd, at_limit
        self._guard, self._k_applied = guard, k_applied
        self.counts.steps += 1
        self.counts.guard += guard


class DeployedController(CommandBounds):
    """The Nussbaum PID with the deployment layer, stepped once per control period.

    Parameters
    ----------
    controller : NussbaumPID
        The paper's law.
    deployment, period, gain_bound
        As for :class:`CommandBounds`.
    """

    def __init__(
        self, controller: NussbaumPID, deployment: Deployment, period: float, gain_bound: float
    ) -> None:
        super().__init__(controller.joints, deployment, period, gain_bound)
        self.controller = controller
        n = controller.joints
        self._weights = slice(n, n + controller.rbf.nodes)
        self._zeta = n + controller.rbf.nodes
        self._e_last: Floats | None = None
        self._integrated = [True] * n  # which joints' integral of e the last step advanced
        self._psi_sq_at_guard: float | None = None  # |Psi|^2 when the guard engaged

    def step(
        self, t: float, xi: Floats, q: Floats, qd: Floats, q_ref: Floats, qd_ref: Floats
    ) -> tuple[Floats, Floats]:
        """Return the command to hold over [t, t + h] and the controller state at t + h.

        Parameters
        ----------
        t : float
            Sample time.
        xi : list of float
            Controller state at t, as the previous step returned it.
        q, qd, q_ref, qd_ref : list of float
            Measurements and references at t.

        Returns
        -------
        u : list of float
            The applied command: guarded, ramped and limited.
        xi_next : list of float
        """
        e = list(map(sub, q_ref, q))
        xi = self._trapezoid_correction(xi, e)
        self.xi_used = xi
        c = self.controller
        u_law, dxi, _, _, psi, kappa_delta, n_zeta = c._evaluate(xi, q, qd, q_ref, qd_ref)
        k_law = abs((c.gains.k_delta + kappa_delta) * n_zeta)
        guard = k_law > self.gain_bound
        scale = (self.gain_bound / k_law if guard else 1.0) * self._ramp(t)
        u_cmd = [scale * v for v in u_law]
        u, at_limit = self._limit(u_cmd)
        self._note(u_cmd, at_limit, guard, scale * k_law)
        applied = applied_fraction(u_law, u)
        applied = min(applied, self._torque_scale_factor(u_cmd))
        dxi = self._anti_windup(xi, dxi, e, psi, at_limit, guard, applied)
        dxi[self._zeta] *= self._dead_zone_factor(psi)
        xi_next = self._integrate(xi, dxi)
        self.u_last = u
        return u, xi_next

    def _trapezoid_correction(self, xi: Floats, e: Floats) -> Floats:
        """Turn the last Euler step of the integral of e into a trapezoid step, now that e is known.

        The step from t - h added ``h e(t - h)``; the trapezoid rule adds
        ``h (e(t - h) + e(t)) / 2``.  The difference is applied here, where
        e(t) has been measured.
        """
        last, self._e_last = self._e_last, e
        if self.deployment.discretization != "exact" or last is None:
            return xi
        half = 0.5 * self.period
        xi = list(xi)
        for i in range(self.joints):
            if self._integrated[i]:
                xi[i] += half * (e[i] - last[i])
        return xi

    def _torque_scale_factor(self, u_cmd: Floats) -> float:
        """Return the factor on d(zeta)/dt of ``zeta_torque_scale``: min(1, U / max |u_cmd_i|)."""
        scale = self.deployment.zeta_torque_scale
        if scale is None:
            return 1.0
        peak = max(map(abs, u_cmd))
        return scale / peak if peak > scale else 1.0

    def _freeze_released(self, guard: bool, psi: Floats) -> bool:
        """Return whether ``freeze_release`` lifts the freeze at the guard at this step.

        A loop the guard holds at the right sign contracts, so |Psi| stays near
        its value when the guard engaged; one it holds at the wrong sign runs
        away, |Psi| grows, and zeta must be let go to leave that lobe.
        """
        psi_sq = sum(map(mul, psi, psi))
        if not guard:
            self._psi_sq_at_guard = None
            return False
        if self._psi_sq_at_guard is None:
            self._psi_sq_at_guard = psi_sq
        ratio = self.deployment.freeze_release
        return ratio is not None and psi_sq > ratio * self._psi_sq_at_guard

    def _dead_zone_factor(self, psi: Floats) -> float:
        """Return the factor on d(zeta)/dt of ``zeta_dead_zone``: max(0, 1 - delta^2 / |Psi|^2).

        Holding a load needs ``|Psi| = |u| / K > 0``, so the plain law's zeta
        never stops: it creeps toward the next zero of N(zeta), where K falls,
        |Psi| grows and zeta crosses into a wrong-sign lobe (a late burst).
        Below the dead zone zeta rests; above it the search is unchanged to
        first order in delta^2 / |Psi|^2.
        """
        delta = self.deployment.zeta_dead_zone
        if delta <= 0.0:
            return 1.0
        psi_sq = sum(map(mul, psi, psi))
        return max(0.0, 1.0 - delta * delta / psi_sq) if psi_sq > 0.0 else 0.0

    def _anti_windup(
        self,
        xi: Floats,
        dxi: Floats,
        e: Floats,
        psi: Floats,
        at_limit: list[bool],
        guard: bool,
        applied: float,
    ) -> Floats:
        """Return d(xi)/dt with the wound-up directions taken out (see the module docstring)."""
        scheme = self.deployment.anti_windup
        dxi = list(dxi)
        integrating = [True] * self.joints
        if scheme != "none":
            limited = any(at_limit)
            if guard or limited or applied < 1.0:
                g = self.controller.gains
                leak = -g.adaptation_gain * g.sigma
                dxi[self._weights] = [leak * w for w in xi[self._weights]]  # the sigma leak only
            for i in range(self.joints):
                if at_limit[i] and e[i] * psi[i] > 0.0:
                    dxi[i] = 0.0
                    integrating[i] = False
            released = self._freeze_released(guard, psi)  # called every step: it tracks onsets
            frozen = guard and scheme == "freeze" and not released
            dxi[self._zeta] *= 0.0 if frozen else applied
        self._integrated = integrating
        return dxi

    def _integrate(self, xi: Floats, dxi: Floats) -> Floats:
        """Return xi at t + h from d(xi)/dt held over the period."""
        h = self.period
        zeta = self._zeta
        nxt = [a + h * b for a, b in zip(xi, dxi, strict=True)]
        d = self.deployment
        g = self.controller.gains
        rate = g.adaptation_gain * g.sigma
        if d.discretization == "exact" and rate > 0.0:
            # d(psi_hat)/dt = -rate psi_hat + b with b held: exact over h.
            decay = math.exp(-rate * h)
            gain = (1.0 - decay) / rate
            w, dw = xi[self._weights], dxi[self._weights]
            exact = [decay * a + gain * (b + rate * a) for a, b in zip(w, dw, strict=True)]
            nxt[self._weights] = exact
        step = nxt[zeta] - xi[zeta] - (h * d.zeta_leak * xi[zeta] if d.zeta_leak > 0.0 else 0.0)
        if d.zeta_rate_max is not None:
            step = max(-h * d.zeta_rate_max, min(h * d.zeta_rate_max, step))
        nxt[zeta] = xi[zeta] + step
        return nxt


def applied_fraction(u_law: Floats, u: Floats) -> float:
    """Return the part of the law's command that reached the plant, projected on it, in [0, 1].

    ``u . u_law / |u_law|^2``: 1 when nothing bounds the command, the scale
    factor when the whole command is scaled (guard, ramp), less when joints clip.
    """
    norm = sum(map(mul, u_law, u_law))
    if norm == 0.0:
        return 1.0
    return min(1.0, max(0.0, sum(map(mul, u_law, u)) / norm))
