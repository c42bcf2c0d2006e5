"""The ``controller.deployment`` block of a scenario: its cross-field checks and its dataclass.

The schema checks each key; here the rules across keys and fields (a sampled
run, one limit per joint, an inertia range for the guard's margin) and the
conversion into :class:`~fmu_ctrl.controllers.deployment.Deployment`.
"""

from typing import Any

from fmu_ctrl.controllers.deployment import Deployment


def per_joint(value: float | list[float] | None, joints: int) -> tuple[float, ...] | None:
    """Return a limit given as one number for all joints or one per joint, as a tuple."""
    if value is None:
        return None
    if isinstance(value, list):
        return tuple(float(v) for v in value)
    return (float(value),) * joints


def deployment_from_document(block: dict[str, Any] | None, joints: int) -> Deployment | None:
    """Return the :class:`Deployment` of a checked ``controller.deployment`` block (None: absent).

    Parameters
    ----------
    block : dict or None
        The block as read from the scenario (schema-checked).
    joints : int
        Number of joints n, for limits given as one number.

    Returns
    -------
    Deployment or None
    """
    if block is None:
        return None
    defaults = Deployment()

    def optional(key: str) -> float | None:
        return float(block[key]) if key in block else None

    return Deployment(
        gain_guard_margin=optional("gain_guard_margin"),
        gain_bound=optional("gain_bound"),
        u_max=per_joint(block.get("u_max"), joints),
        rate_max=per_joint(block.get("rate_max"), joints),
        anti_windup=block.get("anti_windup", defaults.anti_windup),
        discretization=block.get("discretization", defaults.discretization),
        zeta_leak=float(block.get("zeta_leak", defaults.zeta_leak)),
        zeta_rate_max=optional("zeta_rate_max"),
        zeta_torque_scale=optional("zeta_torque_scale"),
        zeta_dead_zone=float(block.get("zeta_dead_zone", defaults.zeta_dead_zone)),
        freeze_release=optional("freeze_release"),
        soft_start=float(block.get("soft_start", defaults.soft_start)),
    )


def deployment_problem(
    block: dict[str, Any], joints: int, sampled: bool, inertia_known: bool
) -> tuple[str, str] | None:
    """Return (key, why) for a ``controller.deployment`` block that passes the schema, not the run.

    Parameters
    ----------
    block : dict
        The schema-checked block.
    joints : int
        Number of joints n.
    sampled : bool
        The scenario runs in sampled mode.
    inertia_known : bool
        The design's inertia range is known (built-in arm or ``design.inertia_range``).

    Returns
    -------
    (str, str) or None
        The offending key below ``controller.deployment`` and the reason.
    """
    if not sampled:
        return "", 'needs simulation.mode "sampled" (the layer steps the controller per period)'
    for key in ("u_max", "rate_max"):
        value = block.get(key)
        if isinstance(value, list) and len(value) != joints:
            return key, f"has {len(value)} values, the reference has {joints} joints"
    if "gain_guard_margin" in block and not inertia_known:
        return "gain_guard_margin", "needs design.inertia_range for K_max(h) of this FMU"
    return None
