"""The deployment layer's C structs and parameters (``npid_deployment.h``), through ctypes.

Shared by both compiled samplers (:mod:`fmu_ctrl.compiled.controller`,
:mod:`fmu_ctrl.compiled.switching`) and by the controller FMU's export, which
writes the same parameters as FMU start values.
"""

from ctypes import POINTER, Structure, c_double, c_int, c_long

from fmu_ctrl.compiled.layout import Doubles
from fmu_ctrl.controllers.deployment import ANTI_WINDUP, DISCRETIZATIONS, Deployment

#: Numbers of the anti-windup schemes and discretisations in C (``NPID_AW_*``, ``NPID_EULER``).
ANTI_WINDUP_NUMBERS: dict[str, int] = {"none": 1, "conditional": 2, "freeze": 3}
DISCRETIZATION_NUMBERS: dict[str, int] = {"euler": 1, "exact": 2}
assert set(ANTI_WINDUP_NUMBERS) == set(ANTI_WINDUP)
assert set(DISCRETIZATION_NUMBERS) == set(DISCRETIZATIONS)


class NpidDeployment(Structure):
    """Mirror of ``NpidDeployment`` in ``npid_deployment.h`` (0 = a bound not given)."""

    _fields_ = [
        ("gain_bound", c_double),
        ("u_max", Doubles),
        ("rate_max", Doubles),
        ("anti_windup", c_int),
        ("discretization", c_int),
        ("zeta_leak", c_double),
        ("zeta_rate_max", c_double),
        ("zeta_torque_scale", c_double),
        ("zeta_dead_zone", c_double),
        ("freeze_release", c_double),
        ("soft_start", c_double),
    ]


class NpidDeploymentState(Structure):
    """Mirror of ``NpidDeploymentState`` in ``npid_deployment.h``."""

    _fields_ = [
        ("u_last", Doubles),
        ("e_last", Doubles),
        ("has_e_last", c_int),
        ("integrated", POINTER(c_int)),
        ("guard_engaged", c_int),
        ("psi_sq_at_guard", c_double),
        ("u_cmd", Doubles),
        ("at_limit", Doubles),
        ("guard", c_double),
        ("k_applied", c_double),
        ("steps", c_long),
        ("guard_steps", c_long),
        ("saturated", POINTER(c_long)),
        ("rate_limited", POINTER(c_long)),
    ]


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
