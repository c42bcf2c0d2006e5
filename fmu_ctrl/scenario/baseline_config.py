"""Scenario side of the baseline controllers: their keys, checks and construction.

``controller.type`` chooses the controller: ``nussbaum_pid`` (the paper's,
the default reading of every key), ``known_sign_pid`` or ``computed_torque``
(:mod:`fmu_ctrl.controllers.baselines`).  The checks here refuse, in one line naming the
field, a known-sign PID that is not told its signs and cannot take them from
kappa (a symmetric part of mixed signs that is not diagonal), a per-joint
``direction`` of the wrong length, and a computed-torque controller on a plant
without a nominal model (an FMU file).
"""

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from fmu_ctrl.controllers.baselines import ComputedTorque, KnownSignPID, PlanarArm, uniform_sign
from fmu_ctrl.exceptions import ScenarioError
from fmu_ctrl.scenario.builtin_name import builtin_model_named

NUSSBAUM_PID, KNOWN_SIGN_PID, COMPUTED_TORQUE = "nussbaum_pid", "known_sign_pid", "computed_torque"
SIGN_SWITCHING_PID = "sign_switching_pid"  # fmu_ctrl.scenario.switching_config

#: The keys each controller type takes besides ``type``.
CONTROLLER_KEYS = {
    NUSSBAUM_PID: {"gamma", "k_delta", "alpha", "adaptation_gain", "sigma", "nussbaum",
                   "initial_zeta", "zeta_dead_zone", "rbf", "deployment"},
    KNOWN_SIGN_PID: {"gamma", "gain", "direction"},
    COMPUTED_TORQUE: {"kp", "kd", "nominal_parameters"},
    SIGN_SWITCHING_PID: {"gamma", "gain", "initial_direction", "switching", "deployment"},
}  # fmt: skip


@dataclass(frozen=True)
class BaselineConfig:
    """A baseline controller's settings, as loaded from a scenario.

    Attributes
    ----------
    type : str
        ``known_sign_pid`` or ``computed_torque``.
    values : Mapping[str, Any]
        Its keys (gamma, gain, direction; or kp, kd) as given.
    direction : int or tuple of int
        Known-sign PID: the given direction, else the one from kappa
        (:func:`told_direction`); one sign (every joint) or one per joint.
    nominal : Mapping[str, float]
        Computed torque: the nominal arm parameters.
    kappa : tuple of tuple of float
        The plant's kappa (identity when not given).
    """

    type: str
    values: Mapping[str, Any]
    direction: int | tuple[int, ...] = 0
    nominal: Mapping[str, float] | None = None
    kappa: tuple[tuple[float, ...], ...] = ()


def controller_type(document: dict[str, Any]) -> str:
    """Return a scenario document's ``controller.type``."""
    return document["controller"].get("type", NUSSBAUM_PID)


def plant_kappa(document: dict[str, Any]) -> list[list[float]]:
    """Return the scenario's kappa, the identity when not given (the built-in default)."""
    joints = len(document["reference"]["joints"])
    return document["plant"].get("kappa") or np.eye(joints).tolist()


def definiteness_sign(kappa: list[list[float]]) -> int:
    """Return +1 / -1 when kappa's symmetric part is positive / negative definite, else 0."""
    matrix = np.asarray(kappa, dtype=float)
    eigenvalues = np.linalg.eigvalsh((matrix + matrix.T) / 2.0)
    if np.all(eigenvalues > 0):
        return 1
    if np.all(eigenvalues < 0):
        return -1
    return 0


def told_direction(kappa: list[list[float]]) -> int | tuple[int, ...] | None:
    """Return the signs a known-sign PID is told from kappa, None when kappa gives none.

    +1 / -1 on every joint when kappa's symmetric part is positive / negative
    definite; for a diagonal kappa with signs of both kinds (e.g. diag(1, -1)),
    the sign of each diagonal entry.  Other kappa give none.
    """
    sign = definiteness_sign(kappa)
    if sign:
        return sign
    matrix = np.asarray(kappa, dtype=float)
    diagonal = np.diag(matrix)
    if np.array_equal(matrix, np.diag(diagonal)) and np.all(diagonal != 0.0):
        return tuple(int(v) for v in np.sign(diagonal))
    return None


def check_direction(direction: Any, kappa: list[list[float]], source: str) -> None:
    """Refuse a per-joint direction of the wrong length, or none when kappa gives none.

    Raises
    ------
    ScenarioError
        Naming ``controller.direction`` or ``plant.kappa``.
    """
    joints = len(kappa)
    if isinstance(direction, list) and len(direction) != joints:
        raise ScenarioError(
            source, "controller.direction",
            f"has {len(direction)} signs for {joints} joints (give one per joint, or one number)",
        )  # fmt: skip
    if direction is None and told_direction(kappa) is None:
        raise ScenarioError(
            source, "plant.kappa", "has a symmetric part of mixed signs: the known-sign PID "
            "needs a positive or negative definite or a diagonal one (or give "
            "controller.direction)",
        )  # fmt: skip


def given_or_told_direction(direction: Any, kappa: list[list[float]]) -> int | tuple[int, ...]:
    """Return the known-sign PID's direction: the given one, else the one kappa tells."""
    if direction is None:
        direction = told_direction(kappa)
    if isinstance(direction, list | tuple):
        return uniform_sign(tuple(int(d) for d in direction))
    return int(direction)


def check_controller(document: dict[str, Any], source: str) -> None:
    """Refuse keys of another controller type and baselines the plant does not allow.

    Raises
    ------
    ScenarioError
        Naming the field.
    """
    kind = controller_type(document)
    controller = document["controller"]
    for key in sorted(set(controller) - CONTROLLER_KEYS[kind] - {"type"}):
        raise ScenarioError(source, f"controller.{key}", f"not a key of controller.type {kind}")
    kappa = plant_kappa(document)
    if kind == KNOWN_SIGN_PID:
        check_direction(controller.get("direction"), kappa, source)
    if kind == COMPUTED_TORQUE:
        fmu = document["plant"]["fmu"]
        if builtin_model_named(fmu) is None:
            raise ScenarioError(
                source, "controller.type", "computed_torque needs the nominal model of a "
                "built-in arm; a vendor FMU has none",
            )  # fmt: skip
        if abs(np.linalg.det(np.asarray(kappa, dtype=float))) < 1e-12:
            raise ScenarioError(source, "plant.kappa", "is singular: computed_torque inverts it")


def baseline_from_document(document: dict[str, Any]) -> BaselineConfig | None:
    """Return the baseline's settings, or None for the Nussbaum PID."""
    kind = controller_type(document)
    if kind in (NUSSBAUM_PID, SIGN_SWITCHING_PID):
        return None
    controller = document["controller"]
    kappa = plant_kappa(document)
    values = {k: v for k, v in controller.items() if k != "type"}
    nominal, direction = None, 0
    if kind == KNOWN_SIGN_PID:
        direction = given_or_told_direction(controller.get("direction"), kappa)
    if kind == COMPUTED_TORQUE:
        given = controller.get("nominal_parameters", document["plant"].get("parameters", {}))
        nominal = {k: float(v) for k, v in given.items()}
    return BaselineConfig(
        type=kind,
        values=values,
        direction=direction,
        nominal=nominal,
        kappa=tuple(tuple(float(v) for v in row) for row in kappa),
    )


def nominal_arm(model: str, parameters: Mapping[str, float]) -> PlanarArm:
    """Return the built-in `model`'s arm with `parameters` over its catalogue defaults."""
    from fmu_ctrl.builtin.arm_catalogue import arm_model

    arm = arm_model(model)
    links = range(1, arm.n_links + 1)
    values = arm.link_parameters(parameters)

    def per_link(prefix: str) -> tuple[float, ...]:
        return tuple(float(values[f"{prefix}{i}"]) for i in links)

    return PlanarArm(
        masses=per_link("m"),
        lengths=per_link("l"),
        centres=per_link("lc"),
        inertias=per_link("I"),
        friction=tuple(float(parameters.get(f"b[{i}]", 0.0)) for i in links),
        gravity=float(parameters.get("g", 9.81)),
    )


def build_baseline(scenario: Any) -> KnownSignPID | ComputedTorque:
    """Return the baseline controller a scenario describes."""
    config: BaselineConfig = scenario.controller.baseline
    values = config.values
    if config.type == KNOWN_SIGN_PID:
        return KnownSignPID(scenario.joints, values["gamma"], values["gain"], config.direction)
    reference = scenario.reference
    return ComputedTorque(
        nominal_arm(scenario.plant.builtin_model, config.nominal or {}),
        np.asarray(config.kappa),
        values["kp"],
        values["kd"],
        reference.angular_frequency,
        reference.offset,
    )
