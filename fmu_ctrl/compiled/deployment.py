"""The deployment layer's C parameters (``NpidDeployment`` of ``npid_deployment.h``).

Shared by both compiled samplers (:mod:`fmu_ctrl.compiled.controller`,
:mod:`fmu_ctrl.compiled.switching`) and by the controller FMU's export, which
writes the same parameters as FMU start values.
"""

from fmu_ctrl.compiled.mirrors import ANTI_WINDUP_NUMBERS, DISCRETIZATION_NUMBERS
from fmu_ctrl.controllers.deployment import Deployment


def deployment_parameters(deployment: Deployment, gain_bound: float, joints: int) -> dict:
    """Return the C layer's parameters of `deployment` (0 for a bound not given).

    Parameters
    ----------
    deployment : Deployment
    gain_bound : float
        The enforced bound on K (``math.inf`` for none), as
        :func:`fmu_ctrl.controllers.deployment.enforced_gain_bound` returns it.
    joints : int

    Returns
    -------
    dict
        Field name of ``NpidDeployment`` -> value (per-joint limits as lists).
    """
    d = deployment

    def given(value: float | None) -> float:
        return 0.0 if value is None else float(value)

    return {
        "gain_bound": float(gain_bound),
        "u_max": list(d.u_max) if d.u_max is not None else [0.0] * joints,
        "rate_max": list(d.rate_max) if d.rate_max is not None else [0.0] * joints,
        "anti_windup": ANTI_WINDUP_NUMBERS[d.anti_windup],
        "discretization": DISCRETIZATION_NUMBERS[d.discretization],
        "zeta_leak": float(d.zeta_leak),
        "zeta_rate_max": given(d.zeta_rate_max),
        "zeta_torque_scale": given(d.zeta_torque_scale),
        "zeta_dead_zone": float(d.zeta_dead_zone),
        "freeze_release": given(d.freeze_release),
        "soft_start": float(d.soft_start),
    }
