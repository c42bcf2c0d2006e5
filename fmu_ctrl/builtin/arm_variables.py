"""The variables of a built-in arm, described once: names, causalities, starts, groups.

Every generated file of a built-in arm (:mod:`fmu_ctrl.builtin.codegen`: the FMI
2.0 ``modelDescription.xml`` and the C variable table; :mod:`fmu_ctrl.builtin.codegen_fmi3`)
lists the :func:`arm_variables` of its :class:`~fmu_ctrl.builtin.arm_catalogue.ArmModel`
in value-reference order, in the groups of :func:`variable_groups` (one C array
each), so the XML and the binary cannot disagree.
"""

from __future__ import annotations

from dataclasses import dataclass

from fmu_ctrl.builtin.arm_catalogue import ArmModel

#: Default of the ``max_internal_step`` parameter (s): a 0.2 ms communication
#: step is one RK4 substep.
DEFAULT_MAX_INTERNAL_STEP = 2e-4

#: Default of the ``vs[i]`` parameters (rad/s): the joint speed over which the
#: smoothed Coulomb friction fc tanh(qd / vs) reaches 76 % of fc.
DEFAULT_FRICTION_SMOOTHING = 0.01

#: The arms offer the FMU state (get, set, serialize), in both interfaces: one flag
#: for the XML's ``canGetAndSetFMUstate`` / ``canSerializeFMUstate`` and the C
#: table's ``model_info.fmu_state``, so the two cannot disagree.
FMU_STATE = True

#: Model-independent sources every FMU is built from: the FMI 2.0 glue in its
#: shared, model-exchange and co-simulation parts, and the model interface.
GLUE_SOURCES = (
    "fmi2_common.c",
    "fmi2_model_exchange.c",
    "fmi2_co_simulation.c",
    "fmi2_instance.h",
    "model_api.h",
)


# ------------------------------------------------------------------ variables


@dataclass(frozen=True)
class Variable:
    """One ScalarVariable of the generated model description (all are Real)."""

    name: str
    causality: str  # "input", "output", "local" or "parameter"
    description: str
    declared_type: str | None
    start: float | None = None  # None: initial="calculated"
    derivative_of: str | None = None  # name of the state this is the derivative of

    @property
    def variability(self) -> str:
        """``fixed`` for parameters, ``continuous`` otherwise."""
        return "fixed" if self.causality == "parameter" else "continuous"


def _parameter(name: str, start: float, description: str, declared_type: str | None) -> Variable:
    return Variable(name, "parameter", description, declared_type, start)


#: Per-joint signals in value-reference order: (C base macro, name, causality,
#: description, declared type, start, state it is the derivative of).  ``{i}`` is the
#: joint (1-based), ``{angle}`` what link i's angle is measured from.
_SIGNALS: tuple[tuple[str, str, str, str, str, float | None, str | None], ...] = (
    ("VR_U", "u[{i}]", "input", "control command, joint {i}", "Torque", 0.0, None),
    ("VR_Q", "q[{i}]", "output", "angle of link {i} {angle}", "Angle", None, None),
    ("VR_QD", "qd[{i}]", "output", "angular velocity of joint {i}", "AngularVelocity", None, None),
    ("VR_DER_Q", "der(q[{i}])", "local", "", "AngularVelocity", None, "q[{i}]"),
    ("VR_DER_QD", "der(qd[{i}])", "local", "", "AngularAcceleration", None, "qd[{i}]"),
    (
        "VR_TAU", "tau[{i}]", "output",
        "actuator torque (kappa u)[{i}] limited to tau_max[{i}], without friction",
        "Torque", None, None,
    ),
)  # fmt: skip
_ENERGY = Variable("energy", "output", "kinetic plus potential energy; V = 0 at q = 0", "Energy")


def _signal_groups(arm: ArmModel) -> list[tuple[str, list[Variable]]]:
    """Return inputs, states, derivatives and outputs as (C base macro, variables)."""
    groups = []
    for macro, name, causality, description, declared_type, start, state in _SIGNALS:
        variables = []
        for i in range(1, arm.n_links + 1):
            angle = "from the horizontal" if i == 1 else f"relative to link {i - 1}"
            text = description.format(i=i, angle=angle)
            of = state.format(i=i) if state else None
            variables.append(Variable(name.format(i=i), causality, text, declared_type, start, of))
        groups.append((macro, variables))
    return [*groups, ("VR_ENERGY", [_ENERGY])]


#: Per-joint parameters in value-reference order: (C base macro, name, start, description,
#: declared type).  ``{i}`` is the joint (1-based); the start is an ArmModel field read at
#: index i - 1, or a number; ``{note}`` marks the last link's unused length.
_PER_JOINT_PARAMETERS: tuple[tuple[str, str, str | float, str, str], ...] = (
    ("VR_M", "m{i}", "masses", "mass of link {i}", "Mass"),
    ("VR_L", "l{i}", "lengths", "length of link {i}{note}", "Length"),
    ("VR_LC", "lc{i}", "centres", "joint {i} to centre of mass of link {i}", "Length"),
    ("VR_I", "I{i}", "inertias", "moment of inertia of link {i} about joint {i}", "Inertia"),
)
#: Parameters after kappa and b, per joint, as above.
_INITIAL_VALUES: tuple[tuple[str, str, str | float, str, str], ...] = (
    ("VR_Q0", "q0[{i}]", "q0", "initial value of q[{i}]", "Angle"),
    ("VR_QD0", "qd0[{i}]", 0.0, "initial value of qd[{i}]", "AngularVelocity"),
)
#: Plant realism (plant_fmu/src/joints.h), after the paper's variables so their value
#: references stay; every default leaves the paper's arm.
_JOINT_LIMITS_AND_FRICTION: tuple[tuple[str, str, str | float, str, str], ...] = (
    ("VR_TAU_MAX", "tau_max[{i}]", 0.0,
     "actuator torque limit of joint {i}, |tau[{i}]| <= tau_max[{i}]; 0: no limit", "Torque"),
    ("VR_FC", "fc[{i}]", 0.0,
     "Coulomb friction torque of joint {i}, smoothed: fc tanh(qd / vs)", "Torque"),
    ("VR_VS", "vs[{i}]", DEFAULT_FRICTION_SMOOTHING,
     "smoothing velocity of the Coulomb friction of joint {i} (> 0)", "AngularVelocity"),
)  # fmt: skip
_MAX_INTERNAL_STEP_TEXT = (
    "Co-Simulation only: largest RK4 substep; a communication step h takes "
    "ceil(h / max_internal_step) equal substeps"
)


def _per_joint(
    arm: ArmModel, table: tuple[tuple[str, str, str | float, str, str], ...]
) -> list[tuple[str, list[Variable]]]:
    """Return the groups of a per-joint parameter table for `arm`."""
    n = arm.n_links
    groups = []
    for macro, name, start, description, declared_type in table:
        variables = []
        for i in range(1, n + 1):
            value = getattr(arm, start)[i - 1] if isinstance(start, str) else start
            note = f" (the dynamics use lc{n} and I{n} only)" if i == n else ""
            text = description.format(i=i, note=note)
            variables.append(_parameter(name.format(i=i), value, text, declared_type))
        groups.append((macro, variables))
    return groups


def _parameter_groups(arm: ArmModel) -> list[tuple[str, list[Variable]]]:
    """Return the parameters as (C base macro, variables), in value-reference order."""
    links = range(1, arm.n_links + 1)
    kappa = [
        _parameter(f"kappa[{i},{j}]", float(i == j), "control direction, tau = kappa u", None)
        for i in links
        for j in links
    ]
    friction = [
        _parameter(f"b[{i}]", 0.0, f"viscous friction of joint {i}", "RotationalDampingConstant")
        for i in links
    ]
    step = _parameter(
        "max_internal_step", DEFAULT_MAX_INTERNAL_STEP, _MAX_INTERNAL_STEP_TEXT, "Time"
    )
    return [
        *_per_joint(arm, _PER_JOINT_PARAMETERS),
        ("VR_G", [_parameter("g", 9.81, "gravitational acceleration", "Acceleration")]),
        ("VR_KAPPA", kappa),
        ("VR_B", friction),
        *_per_joint(arm, _INITIAL_VALUES),
        ("VR_MAX_INTERNAL_STEP", [step]),
        *_per_joint(arm, _JOINT_LIMITS_AND_FRICTION),
    ]


def variable_groups(arm: ArmModel) -> list[tuple[str, list[Variable]]]:
    """Return all variables in value-reference order, grouped by C base macro."""
    return _signal_groups(arm) + _parameter_groups(arm)


def arm_variables(arm: ArmModel) -> list[Variable]:
    """Return all variables; the value reference is the position in the list."""
    return [v for _, group in variable_groups(arm) for v in group]


# ------------------------------------------------------- model description
