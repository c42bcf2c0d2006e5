"""Finite-difference Jacobians and random controller states for the Jacobian tests."""

import numpy as np

from fmu_ctrl.controllers.nussbaum_pid import NussbaumPID


def central_jacobian(f, x: np.ndarray, scale: float = 1e-6) -> np.ndarray:
    """Central differences of f at x, one column per entry of x."""
    columns = []
    for j in range(x.size):
        h = scale * max(1.0, abs(x[j]))
        up, down = x.copy(), x.copy()
        up[j] += h
        down[j] -= h
        columns.append((f(up) - f(down)) / (2.0 * h))
    return np.column_stack(columns)


def point(c: NussbaumPID, seed: int):
    """A state where every term of the controller is active (weights, zeta, errors non-zero)."""
    rng = np.random.default_rng(seed)
    n = c.joints
    xi = rng.normal(size=c.state_size) * 0.3
    xi[-1] = rng.uniform(-3.0, 3.0)
    q, qd = rng.normal(size=n), rng.normal(size=n)
    return xi, q, qd, rng.normal(size=n), rng.normal(size=n)
