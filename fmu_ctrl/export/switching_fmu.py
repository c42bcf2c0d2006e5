"""The sign-switching PID's controller FMU (``SignSwitchingPID.fmu``): its description.

Everything else (model description, C table, GUID, compile, zip) is
:mod:`fmu_ctrl.export.controller_fmu`'s, which serves every
:class:`~fmu_ctrl.export.controller_variables.ControllerKind`.  The inputs, the
reference parameters, the period and the mapping's scales are the Nussbaum PID FMU's; the
outputs are the same terms in the same layout (zeta, kappa_Delta and
psi_hat_norm 0, N = -d_1, K_eff = K) followed by ``direction[i]`` and
``switches[i]`` (``SSW_T_*`` of ``sign_switching.h``), the deployment
layer's and the plant's command; the parameters are this controller's (gamma, gain, the switching
rule, the initial directions) and the part of the deployment layer that acts
on it (guard, limits, anti-windup, soft start).
"""

from __future__ import annotations

from dataclasses import replace

from fmu_ctrl.compiled.controller import EQUATION_SOURCES, SWITCHING_EQUATION_SOURCES
from fmu_ctrl.export.controller_variables import (
    NUSSBAUM_KIND,
    SAMPLED_GLUE_SOURCES,
    ControllerKind,
    Groups,
    deployment_groups,
    input_groups,
    joint_variables,
    mapping_groups,
    parameter,
    reference_parameter_groups,
)
from fmu_ctrl.export.controller_variables import output_groups as nussbaum_output_groups
from fmu_ctrl.scenario.scenario import Scenario

#: The terms after the per-joint ones, in the ``NPID_T_*`` order the C terms share.
SCALAR_TERMS = (
    ("zeta", "0: this controller has no Nussbaum argument"),
    ("N", "-direction[1], as results.csv records it"),
    ("kappa_Delta", "0: no RBF term"),
    ("K_eff", "the gain K of the law"),
    ("psi_hat_norm", "0: no RBF weights"),
)

#: The deployment layer's parameters that act on this controller (the zeta keys are refused).
LAYER_PARAMETERS = ("VR_DEPLOYMENT", "VR_GAIN_GUARD_MARGIN", "VR_K_MAX", "VR_GAIN_BOUND",
                    "VR_U_MAX", "VR_RATE_MAX", "VR_ANTI_WINDUP", "VR_SOFT_START")  # fmt: skip


def output_groups(scenario: Scenario) -> Groups:
    """Return the outputs: the Nussbaum PID FMU's, with direction and switches after the terms.

    The scalars are described for this controller; direction[i] and
    switches[i] follow them, as ``SSW_T_*`` of ``sign_switching.h`` lays out
    the C terms.
    """
    n = scenario.joints
    (terms_macro, terms), *rest = nussbaum_output_groups(scenario)
    described = dict(SCALAR_TERMS)
    terms = [replace(v, description=described.get(v.name, v.description)) for v in terms]
    terms += joint_variables(n, "direction", "output", "sign d_i applied to joint i")
    terms += joint_variables(n, "switches", "output", "sign switches of joint i so far")
    return [(terms_macro, terms), *rest]


def law_parameter_groups(scenario: Scenario) -> Groups:
    """Return the parameters of the law and of its switching rule (scenario ``controller``)."""
    c = scenario.controller.switching
    logic = c.logic
    direction = [float(d) for d in (c.initial_direction or (1,) * scenario.joints)]
    return [
        ("VR_GAMMA", parameter("gamma", c.gamma, "linking parameter gamma")),
        ("VR_GAIN", parameter("gain", c.gain, "gain K: u_i = d_i K Psi_i")),
        ("VR_RATIO", parameter("ratio", logic.ratio, "switch when Psi_i^2 >= ratio Vbar_i")),
        ("VR_TIME_CONSTANT", parameter("time_constant", logic.time_constant,
                                       "time constant tau of the lagged average Vbar",
                                       declared="Time")),
        ("VR_THRESHOLD", parameter("threshold", logic.threshold,
                                   "switch only when |Psi_i| >= threshold growth^k_i")),
        ("VR_THRESHOLD_GROWTH", parameter("threshold_growth", logic.threshold_growth,
                                          "growth of that floor per switch")),
        ("VR_INITIAL_DIRECTION", joint_variables(scenario.joints, "initial_direction",
                                                 "parameter", "d_i at the start, 1 or -1 (a "
                                                 "guess, not knowledge)", direction)),
    ]  # fmt: skip


def switching_groups(scenario: Scenario) -> Groups:
    """Return every variable of the FMU in value-reference order, as (C base macro, group)."""
    layer = [g for g in deployment_groups(scenario) if g[0] in LAYER_PARAMETERS]
    return [
        *input_groups(scenario),
        *output_groups(scenario),
        *law_parameter_groups(scenario),
        *reference_parameter_groups(scenario),
        *mapping_groups(scenario),  # before the layer's (fmi2_sampled.c checks those >= 0)
        *layer,
    ]


#: The sign-switching PID's FMU.
SWITCHING_KIND = ControllerKind(
    "SignSwitchingPID", "Sign-switching PID (per-joint control directions found by switching)",
    switching_groups,
    (*EQUATION_SOURCES, *SWITCHING_EQUATION_SOURCES, "fmi2_switching.c", "controller_api.h",
     *SAMPLED_GLUE_SOURCES),
)  # fmt: skip


def fmu_kind(scenario: Scenario) -> ControllerKind:
    """Return the controller FMU a scenario's controller exports as."""
    return SWITCHING_KIND if scenario.controller.switching is not None else NUSSBAUM_KIND
