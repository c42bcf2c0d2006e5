"""What a scenario's design is, for the gain window: gains, inertia range, period (numpy).

The gain window (:mod:`fmu_ctrl.analysis.gain_window`) needs constant PID
gains, an inertia range [m-, m+] and, for a sampled controller, the period h.
This module finds them in a scenario: the linked gains of its controller, the
inertia range from the built-in arm's mass matrix (its one description in
:mod:`fmu_ctrl.builtin.arm_catalogue`) or from ``design.inertia_range``, the
period from ``simulation.period`` in sampled mode, the built-in arm's kappa;
and the window a run's K(t) should stay in (:func:`scenario_gain_bounds`, for
summary.json) and the deployment layer's gain bound.  numpy only: every
``simulate`` computes these; the design review (``check-gains``) builds on them
(:mod:`fmu_ctrl.review.gains_request`).
"""

import math
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cache

import numpy as np

from fmu_ctrl.analysis.gain_window import continuous_window, sampled_window
from fmu_ctrl.analysis.gains import PIDGains, linked_gains
from fmu_ctrl.builtin.arm_catalogue import arm_model
from fmu_ctrl.controllers.deployment import enforced_gain_bound
from fmu_ctrl.exceptions import InputError
from fmu_ctrl.scenario.builtin_name import BUILTIN_DEFAULT_MODEL
from fmu_ctrl.scenario.scenario import Scenario

#: Points per relative joint angle over [-pi, pi] at which M(q) is evaluated, by
#: the number of relative angles (n - 1): 0.1 degree apart for two links, 1 degree
#: for three, 10 degrees beyond (a grid of n - 1 dimensions).  For the paper's arm
#: both extreme eigenvalues are at q2 = 0, which is on every grid (odd counts), as
#: are +-pi; a grid rather than that formula keeps other parameters honest.
GRID_POINTS = {1: 3601, 2: 361}
GRID_POINTS_BEYOND = 37


def joint_angle_grid(n_links: int) -> np.ndarray:
    """Return the grid of joint angles, shape (points, n), q_1 = 0 (M does not depend on it)."""
    relative = n_links - 1
    axis = np.linspace(-math.pi, math.pi, GRID_POINTS.get(relative, GRID_POINTS_BEYOND))
    mesh = np.meshgrid(*([axis] * relative), indexing="ij")
    angles = [np.zeros(mesh[0].size)] + [m.ravel() for m in mesh]
    return np.stack(angles, axis=-1)


def builtin_inertia_range(
    parameters: Mapping[str, float], model: str = BUILTIN_DEFAULT_MODEL
) -> tuple[float, float]:
    """Return (m-, m+): the extreme eigenvalues of a built-in arm's M(q) over its joint angles.

    Parameters
    ----------
    parameters : mapping
        FMI parameter values of the plant (others are ignored); the arm's
        defaults (:mod:`fmu_ctrl.builtin.arm_catalogue`) fill any that are missing.
    model : str, optional
        The built-in arm (``TwoLinkArm`` by default).

    Returns
    -------
    (float, float)

    Raises
    ------
    InputError
        If the parameters make M(q) not positive definite somewhere.
    """
    links = arm_model(model).link_parameters(parameters)  # all M(q) depends on
    low, high = link_inertia_range(model, tuple(sorted(links.items())))
    if not low > 0.0:
        raise InputError("the plant parameters make M(q) not positive definite")
    return low, high


@cache
def link_inertia_range(model: str, links: tuple[tuple[str, float], ...]) -> tuple[float, float]:
    """Return the extreme eigenvalues of M(q) for these link parameters (cached per process).

    A sweep's runs that vary κ or the initial angles keep the links: the grid's
    eigenvalues (milliseconds) once per worker, not once per run.
    """
    arm = arm_model(model)
    eigenvalues = np.linalg.eigvalsh(arm.mass_matrix(joint_angle_grid(arm.n_links), dict(links)))
    return float(eigenvalues.min()), float(eigenvalues.max())


def checked_inertia_range(low: float, high: float) -> tuple[float, float]:
    """Return (m-, m+) after checking 0 < m- <= m+, both finite.

    Raises
    ------
    InputError
    """
    if not (math.isfinite(low) and math.isfinite(high) and 0.0 < low <= high):
        raise InputError(f"inertia range must satisfy 0 < MMIN <= MMAX, got {low:g} {high:g}")
    return low, high


def scenario_inertia_range(scenario: Scenario) -> tuple[float, float] | None:
    """Return the scenario's inertia range: its ``design.inertia_range``, else the built-in arm's.

    Returns
    -------
    (float, float) or None
        None for a vendor FMU without ``design.inertia_range``.
    """
    if scenario.inertia_range is not None:
        return scenario.inertia_range
    model = scenario.plant.builtin_model
    if model is not None:
        return builtin_inertia_range(scenario.plant.parameters, model)
    return None


def scenario_period(scenario: Scenario) -> float | None:
    """Return the controller period h of a sampled-mode scenario, None in continuous mode."""
    if scenario.simulation.mode != "sampled":
        return None
    # Sampled mode and its period arrive with another change; read it tolerantly.
    period = getattr(scenario.simulation, "period", None)
    return float(period) if period is not None else None


def scenario_gains(scenario: Scenario) -> PIDGains:
    """Return the linked constant gains of the scenario's controller (K plays k_Delta's part)."""
    return linked_gains(*scenario_linked_gains(scenario))


@dataclass(frozen=True)
class GainBounds:
    """K_min and K_max(h) of a scenario's design, for judging a run's K(t).

    Attributes
    ----------
    k_min : float or None
        None when the inertia range is unknown or no gain stabilises.
    k_max : float or None
        None in continuous mode (no upper bound) or when unknown.
    note : str
        Why a bound is missing, ``""`` otherwise.
    """

    k_min: float | None
    k_max: float | None
    note: str = ""


def scenario_gain_bounds(scenario: Scenario) -> GainBounds:
    """Return the gain window a scenario's design should keep K(t) in.

    Computed with numpy alone (:mod:`fmu_ctrl.analysis.gain_window`): every ``simulate``
    writes it into summary.json, and python-control would cost more than the run.

    Parameters
    ----------
    scenario : Scenario

    Returns
    -------
    GainBounds
    """
    if scenario.controller.type == "computed_torque":
        return GainBounds(None, None, "computed_torque has no linked PID gains")
    inertia = scenario_inertia_range(scenario)
    if inertia is None:
        return GainBounds(None, None, "inertia range unknown: set design.inertia_range")
    gains = scenario_gains(scenario)
    continuous = continuous_window(inertia, gains)
    period = scenario_period(scenario)
    if period is None:
        return GainBounds(continuous.k_min, None)
    sampled = sampled_window(inertia, gains, period, scenario.simulation.one_sample_delay)
    return GainBounds(continuous.k_min, sampled.k_max)


def scenario_linked_gains(scenario: Scenario) -> tuple[float, float]:
    """Return (gamma, k_Delta) of the scenario's linked PID (a fixed or switched gain K is k_Delta).

    Raises
    ------
    InputError
        For a controller without linked PID gains (computed torque).
    """
    controller = scenario.controller
    if controller.switching is not None:
        return controller.switching.gamma, controller.switching.gain
    if controller.gains is not None:
        return controller.gains.gamma, controller.gains.k_delta
    values = controller.baseline.values if controller.baseline is not None else {}
    if "gamma" in values and "gain" in values:
        return float(values["gamma"]), float(values["gain"])
    raise InputError(
        f"{scenario.source}: controller.type {controller.type} has no linked PID gains to review"
    )


def scenario_kappa(scenario: Scenario) -> tuple[tuple[float, ...], ...] | None:
    """Return the built-in arm's kappa (its ``kappa[i,j]`` parameters, I by default), else None."""
    if scenario.plant.builtin_model is None:
        return None
    parameters, n = scenario.plant.parameters, scenario.joints
    rows = range(1, n + 1)
    return tuple(
        tuple(float(parameters.get(f"kappa[{i},{j}]", float(i == j))) for j in rows) for i in rows
    )


def guarded_gain_bound(scenario: Scenario, period: float | None) -> float:
    """Return the gain guard's bound on K for a sampled deployment (inf when none applies).

    ``margin * K_max(h)`` with K_max(h) of the scenario's window, as the layer computes it.
    """
    deployment = scenario.controller.deployment
    if deployment is None or period is None:
        return math.inf
    return enforced_gain_bound(deployment, scenario_gain_bounds(scenario).k_max)
