"""Setting the deployment layer up for a scenario: the gain bound from the design review.

:mod:`fmu_ctrl.controllers.deployment` is pure math and takes the bound on K as a number;
this module computes it, ``gain_guard_margin * K_max(h)`` with K_max(h) the
upper edge of the sampled loop's stable gains at the smallest inertia of the
design, with the one-sample computation delay when ``simulation.one_sample_delay``
is on: the value ``fmu-ctrl check-gains`` prints, and builds the layer the
sampled loop steps.  It is found by the one sampled scan, the review's too
(:func:`fmu_ctrl.analysis.gain_window.sampled_stable_gains`, held to python-control's
:func:`fmu_ctrl.review.stability.sampled_stable` by ``tests/analysis/test_gain_window.py``),
so a deployed run does not import python-control (``scipy.signal`` and
``scipy.stats`` with it: longer than the run itself).
"""

import math
from functools import cache

from fmu_ctrl.analysis.gain_window import sampled_stable_gains
from fmu_ctrl.analysis.gains import linked_gains
from fmu_ctrl.analysis.scenario_design import scenario_inertia_range
from fmu_ctrl.controllers.deployment import DeployedController, enforced_gain_bound
from fmu_ctrl.controllers.nussbaum_pid import NussbaumPID
from fmu_ctrl.controllers.sign_switching import SignSwitchingPID
from fmu_ctrl.controllers.switching_deployment import DeployedSwitchingPID
from fmu_ctrl.exceptions import SimulationError
from fmu_ctrl.scenario.scenario import Scenario


@cache
def sampled_gain_limit(
    inertia: float, gamma: float, k_delta: float, period: float, delay: bool = False
) -> float | None:
    """Return K_max(h) of the sampled loop at inertia m- (cached: a scan takes seconds).

    With `delay`, of the loop with the one-sample computation delay (about half).
    """
    return sampled_stable_gains(inertia, linked_gains(gamma, k_delta), period, delay).high


def deployed_controller(
    scenario: Scenario, controller: NussbaumPID | SignSwitchingPID
) -> DeployedController | DeployedSwitchingPID | None:
    """Return the controller wrapped in the scenario's deployment layer, None when it is off.

    Parameters
    ----------
    scenario : Scenario
        A sampled-mode scenario.
    controller : NussbaumPID or SignSwitchingPID
        The controller built for it.

    Returns
    -------
    DeployedController or DeployedSwitchingPID or None

    Raises
    ------
    SimulationError
        The guard is asked for but K_max(h) is unknown or the window is empty.
    """
    deployment = scenario.controller.deployment
    if deployment is None:
        return None
    bound = enforced_gain_bound(deployment, guard_gain_limit(scenario))
    period = float(scenario.simulation.period)
    if isinstance(controller, SignSwitchingPID):
        return DeployedSwitchingPID(controller, deployment, period, bound)
    return DeployedController(controller, deployment, period, bound)


def guard_gain_limit(scenario: Scenario) -> float | None:
    """Return K_max(h) for the scenario's gain guard, None when no guard margin is asked for.

    Parameters
    ----------
    scenario : Scenario
        A sampled-mode scenario with ``controller.deployment``.

    Returns
    -------
    float or None

    Raises
    ------
    SimulationError
        The guard is asked for but K_max(h) is unknown or the window is empty.
    """
    deployment = scenario.controller.deployment
    if deployment is None or deployment.gain_guard_margin is None:
        return None
    inertia = scenario_inertia_range(scenario)
    if inertia is None:
        raise SimulationError("the gain guard needs the inertia range: set design.inertia_range")
    gamma, k_delta = linking(scenario)
    sim = scenario.simulation
    k_max = sampled_gain_limit(inertia[0], gamma, k_delta, float(sim.period), sim.one_sample_delay)
    if k_max is None or not math.isfinite(k_max):
        raise SimulationError("the gain guard has no K_max(h): the sampled gain window is empty")
    return k_max


def linking(scenario: Scenario) -> tuple[float, float]:
    """Return (gamma, k_Delta) of the scenario's linked gains; K_max(h) depends on gamma alone.

    The sign-switching PID's gain K plays k_Delta's part (its Psi is the same),
    so its window is the Nussbaum PID's window of the same gamma.
    """
    switching = scenario.controller.switching
    if switching is not None:
        return switching.gamma, switching.gain
    gains = scenario.controller.gains
    return gains.gamma, gains.k_delta
