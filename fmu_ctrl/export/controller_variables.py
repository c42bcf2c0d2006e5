"""The controller FMU's variables, described once from the scenario.

Every export (FMI 2.0 and 3.0 model descriptions, the C variable table,
the SSP parameter sets, the container's exposed parameters) reads this
description: the inputs (the plant's q and qd, an optional external
reference), the outputs (u and every recorded term, the deployment layer's
flags, the plant's command ``u_plant``), the parameters (the law's, the
reference's, the period, the mapping's unit scales, the deployment
layer's) with the scenario's values as start values.  The value reference
of a variable is its position.

The mapping's scales (``plant.positions/velocities/inputs[i].scale``) are
parameters ``q_scale[i]``, ``qd_scale[i]``, ``u_scale[i]``: the FMU takes
q and qd in the plant's units and gives the plant ``u_plant = u_scale u``,
so no importer needs a transformation on a connection
(``controller_fmu/src/fmi2_sampled.c`` applies them as the master does).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from fmu_ctrl.analysis.deployment_setup import guard_gain_limit
from fmu_ctrl.compiled.controller import EQUATION_SOURCES
from fmu_ctrl.compiled.deployment import deployment_parameters
from fmu_ctrl.compiled.mirrors import ANTI_WINDUP_NUMBERS, DISCRETIZATION_NUMBERS, NUSSBAUM_NUMBERS
from fmu_ctrl.controllers.deployment import Deployment
from fmu_ctrl.controllers.rbf import RBFNetwork
from fmu_ctrl.controllers.reference import TableReference
from fmu_ctrl.scenario.scenario import Scenario

#: ``modelIdentifier`` of the Nussbaum PID's FMU (its shared library's name).
MODEL_IDENTIFIER = "NussbaumPID"

#: Hand-written sources of the FMU: its model code for the FMI glue, and its variable table's API.
GLUE_SOURCES = ("fmi2_controller.c", "controller_api.h")

#: The glue both controller FMUs share: the start and end of a step, the capabilities they lack.
SAMPLED_GLUE_SOURCES = ("fmi2_sampled.c", "fmi2_sampled.h")

#: Recorded terms, in the order of the ``NPID_T_*`` layout of ``nussbaum_pid.h``.
PER_JOINT_TERMS = (
    ("q_d", "reference position in use", "Angle"),
    ("qd_d", "reference velocity in use", "AngularVelocity"),
    ("e", "position error q_d - q", "Angle"),
    ("e_dot", "velocity error qd_d - qd", "AngularVelocity"),
    ("Psi", "filtered PID error 2 gamma e + gamma^2 int e + e_dot", None),
    ("u", "command to the plant", None),
    ("u_P", "proportional part of u", None),
    ("u_I", "integral part of u", None),
    ("u_D", "derivative part of u", None),
)
SCALAR_TERMS = (
    ("zeta", "Nussbaum argument at the sample"),
    ("N", "N(zeta)"),
    ("kappa_Delta", "time-varying gain -alpha psi_hat . phi(x)"),
    ("K_eff", "effective loop gain (k_Delta + kappa_Delta) |N(zeta)|"),
    ("psi_hat_norm", "Euclidean norm of the RBF weights psi_hat"),
)


@dataclass(frozen=True)
class Variable:
    """One ScalarVariable of the controller FMU.

    Parameters
    ----------
    name : str
    causality : str
        ``"parameter"``, ``"input"`` or ``"output"``.
    description : str
    start : float
        Start value (outputs: their value before the first sample).
    type : str
        ``"Real"``, ``"Integer"`` or ``"Boolean"``.
    declared_type : str or None
        A SimpleType of the plant's type definitions (``"Angle"``, ...).
    maximum : int
        Integer variables (numbered choices): the largest number; the smallest is 1.
    """

    name: str
    causality: str
    description: str
    start: float = 0.0
    type: str = "Real"
    declared_type: str | None = None
    maximum: int = 0

    @property
    def variability(self) -> str:
        """``fixed`` for parameters, ``discrete`` otherwise (the controller is sampled)."""
        return "fixed" if self.causality == "parameter" else "discrete"


def variable_groups(scenario: Scenario) -> list[tuple[str, list[Variable]]]:
    """Return every variable of the FMU in value-reference order, as (C base macro, group).

    Parameters
    ----------
    scenario : Scenario
        Supplies the sizes and the start values of the parameters.

    Returns
    -------
    list of (str, list of Variable)
    """
    return [
        *input_groups(scenario),
        *output_groups(scenario),
        *controller_parameter_groups(scenario),
        *reference_parameter_groups(scenario),
        *mapping_groups(scenario),  # before the layer's (fmi2_sampled.c checks those >= 0)
        *deployment_groups(scenario),
    ]


def joint_variables(n: int, name: str, causality: str, what: str,
                    values: list[float] | None = None,
                    declared: str | None = None) -> list[Variable]:  # fmt: skip
    """Return the Real variables ``name[1]`` .. ``name[n]``, one per joint, 0 unless `values`."""
    values = values if values is not None else [0.0] * n
    return [
        Variable(f"{name}[{i}]", causality, f"{what}, joint {i}", values[i - 1], "Real", declared)
        for i in range(1, n + 1)
    ]


def parameter(name: str, value: float, what: str, kind: str = "Real",
              declared: str | None = None, maximum: int = 0) -> list[Variable]:  # fmt: skip
    """Return a one-variable group: the scalar parameter `name` starting at `value`."""
    return [Variable(name, "parameter", what, value, kind, declared, maximum)]


def plant_side(n: int, name: str, causality: str, what: str, scales: list[float],
               declared: str) -> list[Variable]:  # fmt: skip
    """Return a joint group in the plant's units: typed `declared` only where the scale is 1."""
    return [
        Variable(f"{name}[{i}]", causality, f"{what}, joint {i}", 0.0, "Real",
                 declared if scales[i - 1] == 1.0 else None)
        for i in range(1, n + 1)
    ]  # fmt: skip


def mapping_scales(scenario: Scenario) -> dict[str, list[float]]:
    """Return the mapping's scales by parameter base name (1 for velocities not mapped)."""
    plant = scenario.plant
    n = scenario.joints
    velocities = [s.scale for s in plant.velocities] if plant.velocities else [1.0] * n
    return {
        "q_scale": [s.scale for s in plant.positions],
        "qd_scale": velocities,
        "u_scale": [s.scale for s in plant.inputs],
    }


def input_groups(scenario: Scenario) -> list[tuple[str, list[Variable]]]:
    """Return the inputs: the measured joint state (plant's units) and the external reference."""
    n = scenario.joints
    scales = mapping_scales(scenario)
    return [
        ("VR_Q", plant_side(n, "q", "input", "measured joint position as the plant gives it "
                            "(the law uses q_scale q)", scales["q_scale"], "Angle")),
        ("VR_QD", plant_side(n, "qd", "input", "measured joint velocity as the plant gives it "
                             "(the law uses qd_scale qd)", scales["qd_scale"], "AngularVelocity")),
        ("VR_Q_D_EXTERNAL", joint_variables(n, "q_d_external", "input",
                                            "reference position when external_reference", None,
                                            "Angle")),
        ("VR_QD_D_EXTERNAL", joint_variables(n, "qd_d_external", "input",
                                             "reference velocity when external_reference", None,
                                             "AngularVelocity")),
    ]  # fmt: skip


def output_groups(scenario: Scenario) -> list[tuple[str, list[Variable]]]:
    """Return the outputs: the recorded terms, the deployment layer's, the plant's command."""
    n = scenario.joints
    terms = [
        v
        for name, what, d in PER_JOINT_TERMS
        for v in joint_variables(n, name, "output", what, declared=d)
    ]
    terms += [Variable(name, "output", what) for name, what in SCALAR_TERMS]
    layer = joint_variables(n, "u_cmd", "output", "deployment layer: command before the limits")
    layer += joint_variables(n, "u_at_limit", "output", "deployment layer: 1 where a limit acted")
    layer += [
        Variable("guard_active", "output", "deployment layer: 1 when the gain guard acted"),
        Variable("K_applied", "output", "deployment layer: the gain the plant saw"),
    ]
    command = plant_side(n, "u_plant", "output", "command in the plant's input units, u_scale u "
                         "(connect it to the plant)", mapping_scales(scenario)["u_scale"],
                         "Torque")  # fmt: skip
    return [("VR_Q_D", terms), ("VR_U_CMD", layer), ("VR_U_PLANT", command)]


def mapping_groups(scenario: Scenario) -> list[tuple[str, list[Variable]]]:
    """Return the mapping's unit scales, the scenario's as start values (nonzero)."""
    n = scenario.joints
    scales = mapping_scales(scenario)
    return [
        ("VR_Q_SCALE", joint_variables(n, "q_scale", "parameter", "q of the law = q_scale times "
                                       "the plant's position", scales["q_scale"])),
        ("VR_QD_SCALE", joint_variables(n, "qd_scale", "parameter", "qd of the law = qd_scale "
                                        "times the plant's velocity", scales["qd_scale"])),
        ("VR_U_SCALE", joint_variables(n, "u_scale", "parameter", "the plant's input u_plant = "
                                       "u_scale u", scales["u_scale"])),
    ]  # fmt: skip


def controller_parameter_groups(scenario: Scenario) -> list[tuple[str, list[Variable]]]:
    """Return the parameters of the control law: gains, Nussbaum function, RBF network."""
    c = scenario.controller
    g = c.gains
    centres = RBFNetwork.evenly_spaced(c.rbf_nodes, c.rbf_span, c.rbf_width).centres.tolist()
    return [
        ("VR_GAMMA", parameter("gamma", g.gamma, "linking parameter gamma")),
        ("VR_K_DELTA", parameter("k_delta", g.k_delta, "constant derivative gain k_Delta")),
        ("VR_ALPHA", parameter("alpha", g.alpha, "weight alpha of the NN term")),
        ("VR_ADAPTATION_GAIN", parameter("adaptation_gain", g.adaptation_gain,
                                         "adaptation gain Gamma of the psi_hat law")),
        ("VR_SIGMA", parameter("sigma", g.sigma, "sigma-modification leakage")),
        ("VR_INITIAL_ZETA", parameter("initial_zeta", c.initial_zeta, "zeta at the start")),
        ("VR_NUSSBAUM", parameter("nussbaum", NUSSBAUM_NUMBERS[c.nussbaum],
                                  "Nussbaum function: 1 zeta2_cos, 2 exp_cos, 3 zeta_cos_sqrt",
                                  "Integer", maximum=len(NUSSBAUM_NUMBERS))),
        ("VR_WIDTH", parameter("rbf_width", c.rbf_width, "common width of the RBF nodes")),
        ("VR_CENTRE", [Variable(f"rbf_centre[{j}]", "parameter", f"centre of RBF node {j}",
                                value) for j, value in enumerate(centres, 1)]),
    ]  # fmt: skip


def reference_parameter_groups(scenario: Scenario) -> list[tuple[str, list[Variable]]]:
    """Return the parameters of the built-in reference cosines and the sample period."""
    n = scenario.joints
    ref = scenario.reference
    # A table reference is not built in: its q_d, qd_d enter through the *_external inputs.
    external = isinstance(ref, TableReference)
    cosines = [[0.0] * n] * 4 if external else [
        v.tolist() for v in (ref.amplitude, ref.angular_frequency, ref.phase, ref.offset)
    ]  # fmt: skip
    return [
        ("VR_AMPLITUDE", joint_variables(n, "amplitude", "parameter", "reference amplitude",
                                         cosines[0], "Angle")),
        ("VR_OMEGA", joint_variables(n, "omega", "parameter", "reference angular frequency",
                                     cosines[1], "AngularVelocity")),
        ("VR_PHASE", joint_variables(n, "phase", "parameter", "reference phase",
                                     cosines[2], "Angle")),
        ("VR_OFFSET", joint_variables(n, "offset", "parameter", "reference offset",
                                      cosines[3], "Angle")),
        ("VR_PERIOD", parameter("period", scenario_period(scenario),
                                "sample period h = the communication step size",
                                declared="Time")),
        ("VR_EXTERNAL_REFERENCE", parameter("external_reference", float(external),
                                            "take q_d, qd_d from the *_external inputs instead "
                                            "of the built-in cosines", "Boolean")),
    ]  # fmt: skip


def _dead_zone(scenario: Scenario, layer_value: float) -> float:
    """Return the one ``zeta_dead_zone`` parameter's start: the layer's if it is on, else the law's.

    One parameter for both keys (a scenario gives at most one): the C FMU applies it where
    the master does, by the layer when it is on, else by the law (fmi2_controller.c).
    """
    law = scenario.controller.gains  # None for sign_switching_pid, which has no zeta
    if scenario.controller.deployment is not None or law is None:
        return layer_value
    return law.zeta_dead_zone


def deployment_groups(scenario: Scenario) -> list[tuple[str, list[Variable]]]:
    """Return the deployment layer's parameters (docs/deployment.md), 0 for a bound not given.

    The defaults are the scenario's ``controller.deployment`` block (the layer is
    off without one); ``k_max`` is K_max(h) of the design review at the
    scenario's period, which the FMU cannot compute (python-control): with
    another ``period``, set it too (``fmu-ctrl check-gains`` prints it).
    ``zeta_dead_zone`` is the law's too (``controller.zeta_dead_zone``) when the
    layer is off.
    """
    block = scenario.controller.deployment
    d = block if block is not None else Deployment()
    sampled = scenario.simulation.mode == "sampled"
    k_max = guard_gain_limit(scenario) if block is not None and sampled else None
    n = scenario.joints
    c = deployment_parameters(d, math.inf, n)
    dead_zone = _dead_zone(scenario, c["zeta_dead_zone"])

    def optional(value: float | None) -> float:
        return 0.0 if value is None else float(value)

    return [
        ("VR_DEPLOYMENT", parameter("deployment", float(block is not None),
                                    "deployment layer on (docs/deployment.md)", "Boolean")),
        ("VR_GAIN_GUARD_MARGIN", parameter("gain_guard_margin", optional(d.gain_guard_margin),
                                           "gain guard: K <= margin k_max (0: none)")),
        ("VR_K_MAX", parameter("k_max", optional(k_max), "K_max(h) of the sampled loop at the "
                               "smallest inertia, for the guard (fmu-ctrl check-gains)")),
        ("VR_GAIN_BOUND", parameter("gain_bound", optional(d.gain_bound),
                                    "absolute bound on K (0: none)")),
        ("VR_U_MAX", joint_variables(n, "u_max", "parameter", "command limit |u| (0: none)",
                                     c["u_max"])),
        ("VR_RATE_MAX", joint_variables(n, "rate_max", "parameter", "command rate limit per "
                                        "second (0: none)", c["rate_max"])),
        ("VR_ANTI_WINDUP", parameter("anti_windup", c["anti_windup"],
                                     "anti-windup: 1 none, 2 conditional, 3 freeze", "Integer",
                                     maximum=len(ANTI_WINDUP_NUMBERS))),
        ("VR_DISCRETIZATION", parameter("discretization", c["discretization"],
                                        "discretisation: 1 euler, 2 exact", "Integer",
                                        maximum=len(DISCRETIZATION_NUMBERS))),
        ("VR_ZETA_LEAK", parameter("zeta_leak", c["zeta_leak"], "zeta leak sigma_zeta, 1/s")),
        ("VR_ZETA_RATE_MAX", parameter("zeta_rate_max", c["zeta_rate_max"],
                                       "bound on |d zeta/dt|, 1/s (0: none)")),
        ("VR_ZETA_TORQUE_SCALE", parameter("zeta_torque_scale", c["zeta_torque_scale"],
                                           "zeta torque scale U (0: none)")),
        ("VR_ZETA_DEAD_ZONE", parameter("zeta_dead_zone", dead_zone,
                                        "zeta dead zone delta: zeta's drive max(0, |Psi|^2 - "
                                        "delta^2), by the layer when deployment is on, else by "
                                        "the law (0: none)")),
        ("VR_FREEZE_RELEASE", parameter("freeze_release", c["freeze_release"],
                                        "release the freeze when |Psi|^2 > r times its value "
                                        "at the guard's onset (0: never)")),
        ("VR_SOFT_START", parameter("soft_start", c["soft_start"], "command ramp time T_s, s "
                                    "(0: none)", declared="Time")),
    ]  # fmt: skip


Groups = list[tuple[str, list[Variable]]]


@dataclass(frozen=True)
class ControllerKind:
    """What one controller FMU is made of; the rest of this module serves every kind.

    Parameters
    ----------
    identifier : str
        ``modelIdentifier``, also the shared library's name.
    description : str
        The model description's, before "of scenario ...".
    groups : callable
        Scenario -> every variable in value-reference order, as (C base macro, group).
    sources : tuple of str
        The hand-written files of ``controller_fmu/src`` it is built from.
    """

    identifier: str
    description: str
    groups: Callable[[Scenario], Groups]
    sources: tuple[str, ...]


#: The Nussbaum PID's FMU.
NUSSBAUM_KIND = ControllerKind(
    MODEL_IDENTIFIER, "Nussbaum-function PID", variable_groups,
    (*EQUATION_SOURCES, *GLUE_SOURCES, *SAMPLED_GLUE_SOURCES),
)  # fmt: skip


def scenario_period(scenario: Scenario) -> float:
    """Return the scenario's sample period, or 0.2 ms (5 kHz) for a continuous scenario."""
    return float(scenario.simulation.period or 2e-4)


def variables(scenario: Scenario, kind: ControllerKind = NUSSBAUM_KIND) -> list[Variable]:
    """Return all variables; the value reference is the position in the list."""
    return [v for _, group in kind.groups(scenario) for v in group]


def parameter_values(scenario: Scenario, kind: ControllerKind) -> list[tuple[str, str, object]]:
    """Return (name, FMI 2.0 type, start) of every parameter: bool, int or float by its type."""
    typed = {"Boolean": bool, "Integer": int, "Real": float}
    return [
        (v.name, v.type, typed[v.type](v.start))
        for v in variables(scenario, kind)
        if v.causality == "parameter"
    ]


#: The FMI 2.0 glue shared with the plant FMUs (in ``plant_fmu/src``, see ``model_api.h``).
SHARED_GLUE_SOURCES = ("fmi2_common.c", "fmi2_instance.h", "model_api.h")

#: The plant's FMI 3.0 layer over that glue (``plant_fmu/src/fmi3_glue.h``).  Its Model
#: Exchange part too: importers (fmpy) load every FMI 3.0 function, whatever the interface;
#: fmi3InstantiateModelExchange fails, the model being Co-Simulation only.
SHARED_FMI3_SOURCES = ("fmi2_model_exchange.c", "fmi3_co_simulation.c", "fmi3_common.c",
                       "fmi3_glue.h", "fmi3_model_exchange.c")  # fmt: skip

#: The controller FMUs' own part of the FMI 3.0 layer: their Int32 and Boolean variables.
FMI3_GLUE_SOURCES = ("fmi3_typed.c",)

#: Compiling the plant's ``fmi3_common.c`` with this defined leaves Int32 and Boolean to
#: ``fmi3_typed.c`` (``PreprocessorDefinition`` of ``buildDescription.xml``).
FMI3_TYPED_DEFINE = "FMI3_TYPED_INT32_BOOLEAN"


def shared_source_names(fmi_version: int) -> tuple[str, ...]:
    """Return the files of ``plant_fmu/src`` a controller FMU of `fmi_version` is built from."""
    return SHARED_GLUE_SOURCES + (SHARED_FMI3_SOURCES if fmi_version == 3 else ())


def own_source_names(kind: ControllerKind, fmi_version: int) -> tuple[str, ...]:
    """Return the files of ``controller_fmu/src`` an FMU of `fmi_version` is built from."""
    return kind.sources + (FMI3_GLUE_SOURCES if fmi_version == 3 else ())


def c_file_names(kind: ControllerKind, fmi_version: int) -> list[str]:
    """Return the C files of the FMU's ``sources/``, sorted, the generated table last."""
    names = (*own_source_names(kind, fmi_version), *shared_source_names(fmi_version))
    return [*sorted(n for n in names if n.endswith(".c")), "controller_description.c"]
