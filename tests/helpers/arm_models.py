"""Models of the planar arms written independently of the C code, and random test points.

Two oracles for the built-in arm FMUs (docs/theory.md §3):

- :func:`closed_form_two_link`: the closed form of the two-link arm (§3.3);
- :class:`Lagrangian`: the planar n-link arm from its kinetic and potential
  energy only: centre-of-mass velocities by complex-step differentiation of
  the forward kinematics, M(q) by polarization of the kinetic energy, and the
  Lagrange equations d/dt dT/dqd - dT/dq + dV/dq = tau - tau_f with central
  finite differences (tau_f = b qd + fc tanh(qd / vs), the joint friction).
  It shares no formula with the C code (Jacobians there, recursive
  Newton-Euler for C qd + G).
"""

from __future__ import annotations

import numpy as np

from helpers.fmu_instance import Instance


def links(n: int) -> range:
    return range(1, n + 1)


def random_parameters(rng: np.random.Generator, n: int) -> dict[str, float]:
    """Physically plausible links: random mass, geometry, kappa and friction."""
    p = {}
    for i in links(n):
        m, length = rng.uniform(1.0, 6.0), rng.uniform(0.5, 1.5)
        lc = length * rng.uniform(0.3, 0.7)
        p |= {f"m{i}": m, f"l{i}": length, f"lc{i}": lc, f"I{i}": m * lc**2 * rng.uniform(1.1, 2)}
    p["g"] = rng.uniform(9.0, 10.0)
    kappa = rng.uniform(-2.0, 2.0, (n, n))
    p |= {f"kappa[{i + 1},{j + 1}]": kappa[i, j] for i in range(n) for j in range(n)}
    p |= {f"fc[{i}]": rng.uniform(0.0, 2.0) for i in links(n)}
    p |= {f"vs[{i}]": rng.uniform(0.05, 1.0) for i in links(n)}
    return p | {f"b[{i}]": rng.uniform(0.0, 1.0) for i in links(n)}


def friction_torque(p: dict[str, float], qd: np.ndarray) -> np.ndarray:
    """Joint friction b qd + fc tanh(qd / vs), opposing qd (plant_fmu/README.md).

    Missing entries take the FMU defaults (b = fc = 0, vs = 0.01).
    """
    joints = links(len(qd))
    b, fc, vs = (
        np.array([p.get(f"{k}[{i}]", default) for i in joints])
        for k, default in (("b", 0.0), ("fc", 0.0), ("vs", 0.01))
    )
    return b * qd + fc * np.tanh(qd / vs)


def default_parameters(md) -> dict[str, float]:
    return {v.name: float(v.start) for v in md.modelVariables if v.causality == "parameter"}


def closed_form_two_link(p: dict[str, float], x: np.ndarray, u: np.ndarray):
    """Derivatives, torque and energy of the two-link arm from its closed form (theory §3.3)."""
    q, qd = x[:2], x[2:]
    c2, s2 = np.cos(q[1]), np.sin(q[1])
    a = p["m2"] * p["l1"] * p["lc2"]
    m11 = p["I1"] + p["I2"] + p["m2"] * p["l1"] ** 2 + 2 * a * c2
    m12 = p["I2"] + a * c2
    mass = np.array([[m11, m12], [m12, p["I2"]]])
    h = -a * s2
    coriolis = np.array([[h * qd[1], h * (qd[0] + qd[1])], [-h * qd[0], 0.0]])
    g = p["g"]
    link2 = p["m2"] * p["lc2"] * g * np.cos(q[0] + q[1])
    gravity = np.array([(p["m1"] * p["lc1"] + p["m2"] * p["l1"]) * g * np.cos(q[0]) + link2, link2])
    kappa = np.array([[p["kappa[1,1]"], p["kappa[1,2]"]], [p["kappa[2,1]"], p["kappa[2,2]"]]])
    tau = kappa @ u
    qdd = np.linalg.solve(mass, tau - friction_torque(p, qd) - coriolis @ qd - gravity)
    height1 = p["lc1"] * np.sin(q[0])
    height2 = p["l1"] * np.sin(q[0]) + p["lc2"] * np.sin(q[0] + q[1])
    energy = 0.5 * qd @ mass @ qd + g * (p["m1"] * height1 + p["m2"] * height2)
    return np.concatenate([qd, qdd]), tau, energy


class Lagrangian:
    """The planar n-link arm from its kinetic and potential energy only."""

    def __init__(self, p: dict[str, float], n: int) -> None:
        self.n = n
        self.m = np.array([p[f"m{i}"] for i in links(n)])
        self.l = np.array([p[f"l{i}"] for i in links(n)])
        self.lc = np.array([p[f"lc{i}"] for i in links(n)])
        self.ic = np.array([p[f"I{i}"] for i in links(n)]) - self.m * self.lc**2
        self.g = p["g"]
        self.kappa = np.array([[p[f"kappa[{i},{j}]"] for j in links(n)] for i in links(n)])
        self.p = p

    def centres(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Centre-of-mass coordinates (x, y) of every link; q may be complex."""
        theta = np.cumsum(q)
        cos, sin = np.cos(theta), np.sin(theta)
        joint_x = np.concatenate([[0.0], np.cumsum(self.l * cos)[:-1]])
        joint_y = np.concatenate([[0.0], np.cumsum(self.l * sin)[:-1]])
        return joint_x + self.lc * cos, joint_y + self.lc * sin

    def kinetic(self, q: np.ndarray, qd: np.ndarray) -> float:
        """T = sum 1/2 m |v|^2 + 1/2 Ic omega^2; v by complex step along qd."""
        step = 1e-30
        x, y = self.centres(q + 1j * step * qd)
        vx, vy = x.imag / step, y.imag / step
        omega = np.cumsum(qd)
        return 0.5 * float(np.sum(self.m * (vx**2 + vy**2) + self.ic * omega**2))

    def potential(self, q: np.ndarray):
        return self.g * np.sum(self.m * self.centres(q)[1])

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """M(q) by polarization of the quadratic form T(q, .)."""
        e = np.eye(self.n)
        t = [self.kinetic(q, e[i]) for i in range(self.n)]
        return np.array(
            [
                [
                    2 * t[i] if i == j else self.kinetic(q, e[i] + e[j]) - t[i] - t[j]
                    for j in range(self.n)
                ]
                for i in range(self.n)
            ]
        )

    def __call__(self, x: np.ndarray, u: np.ndarray):
        """Derivatives, torque and energy at state x = (q, qd) and input u."""
        q, qd = x[: self.n], x[self.n :]
        eps, step, e = 1e-6, 1e-30, np.eye(self.n)
        mass = self.mass_matrix(q)
        m_dot = (self.mass_matrix(q + eps * qd) - self.mass_matrix(q - eps * qd)) / (2 * eps)
        dt_dq = [
            (self.kinetic(q + eps * e[k], qd) - self.kinetic(q - eps * e[k], qd)) / (2 * eps)
            for k in range(self.n)
        ]
        dv_dq = [self.potential(q + 1j * step * e[k]).imag / step for k in range(self.n)]
        tau = self.kappa @ u
        rhs = tau - friction_torque(self.p, qd) - (m_dot @ qd - np.array(dt_dq)) - np.array(dv_dq)
        energy = self.kinetic(q, qd) + float(self.potential(q))
        return np.concatenate([qd, np.linalg.solve(mass, rhs)]), tau, energy


def random_point(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
    x = np.concatenate([rng.uniform(-np.pi, np.pi, n), rng.uniform(-3.0, 3.0, n)])
    return x, rng.uniform(-20.0, 20.0, n)


def set_point(arm: Instance, x: np.ndarray, u: np.ndarray) -> None:
    arm.set({f"u[{i + 1}]": u[i] for i in range(len(u))})
    arm.set_states(x)


def state_names(n: int) -> list[str]:
    return [f"q[{i}]" for i in links(n)] + [f"qd[{i}]" for i in links(n)]


def torques(n: int) -> list[str]:
    return [f"tau[{i}]" for i in links(n)]
