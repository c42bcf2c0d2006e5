"""Export the scenario's Nussbaum PID as an FMI 2.0 co-simulation FMU (``NussbaumPID.fmu``).

The FMU is described once, here, from the scenario: its variables (inputs q,
qd and an optional external reference; outputs u and every recorded term;
parameters for the gains, the RBF network, the Nussbaum function, the
reference and the period, with the scenario's values as start values).  From
that description come ``modelDescription.xml`` and the C variable table
(``controller_description.h`` / ``.c``), so value references, names, types and
start values cannot disagree between the XML and the binary; the GUID is a
hash of the XML, compiled in and checked by ``fmi2Instantiate``.  The C
sources (``controller_fmu/src``: the equations, shared with the master's
compiled path, and the FMI glue) go into ``sources/`` of the FMU.

The deployment layer (:mod:`fmu_ctrl.controllers.deployment`, in C ``npid_deployment.c``)
is in every FMU, off unless the scenario has ``controller.deployment``; its
parameters default to that block's values.  The number of joints and of RBF
nodes are fixed by the scenario (they size the variables); everything else is
a settable parameter.
"""

from __future__ import annotations

import hashlib
import math
import tempfile
import uuid
import xml.etree.ElementTree as ET
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from fmu_ctrl.analysis.deployment_setup import guard_gain_limit
from fmu_ctrl.builtin.build import build_platform, fmi_headers, fmu_entries, write_zip
from fmu_ctrl.builtin.c_sources import controller_sources, plant_sources
from fmu_ctrl.builtin.codegen import unit_and_type_definitions, xml_number
from fmu_ctrl.builtin.compile import compile_command, run_compiler
from fmu_ctrl.compiled.controller import (
    ANTI_WINDUP_NUMBERS,
    DISCRETIZATION_NUMBERS,
    EQUATION_SOURCES,
    NUSSBAUM_NUMBERS,
    deployment_parameters,
)
from fmu_ctrl.controllers.deployment import Deployment
from fmu_ctrl.controllers.rbf import RBFNetwork
from fmu_ctrl.files import replace_file
from fmu_ctrl.scenario.scenario import Scenario

#: ``modelIdentifier`` of the controller FMU (its shared library's name).
MODEL_IDENTIFIER = "NussbaumPID"

#: Hand-written sources of the FMU: its model code for the FMI glue, and its variable table's API.
GLUE_SOURCES = ("fmi2_controller.c", "controller_api.h")

#: The glue both controller FMUs share: the start of a step, the capabilities they lack.
SAMPLED_GLUE_SOURCES = ("fmi2_sampled.c", "fmi2_sampled.h")

#: The FMI 2.0 glue shared with the plant FMUs (in ``plant_fmu/src``, see ``model_api.h``).
SHARED_GLUE_SOURCES = ("fmi2_common.c", "fmi2_instance.h", "model_api.h")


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
        *input_groups(scenario.joints),
        *output_groups(scenario.joints),
        *controller_parameter_groups(scenario),
        *reference_parameter_groups(scenario),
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


def input_groups(n: int) -> list[tuple[str, list[Variable]]]:
    """Return the inputs: the measured joint state and the optional external reference."""
    return [
        ("VR_Q", joint_variables(n, "q", "input", "measured joint position", declared="Angle")),
        ("VR_QD", joint_variables(n, "qd", "input", "measured joint velocity",
                                  declared="AngularVelocity")),
        ("VR_Q_D_EXTERNAL", joint_variables(n, "q_d_external", "input",
                                            "reference position when external_reference", None,
                                            "Angle")),
        ("VR_QD_D_EXTERNAL", joint_variables(n, "qd_d_external", "input",
                                             "reference velocity when external_reference", None,
                                             "AngularVelocity")),
    ]  # fmt: skip


def output_groups(n: int) -> list[tuple[str, list[Variable]]]:
    """Return the outputs: the recorded terms, then those of the deployment layer."""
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
    return [("VR_Q_D", terms), ("VR_U_CMD", layer)]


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
    return [
        ("VR_AMPLITUDE", joint_variables(n, "amplitude", "parameter", "reference amplitude",
                                         ref.amplitude.tolist(), "Angle")),
        ("VR_OMEGA", joint_variables(n, "omega", "parameter", "reference angular frequency",
                                     ref.angular_frequency.tolist(), "AngularVelocity")),
        ("VR_PHASE", joint_variables(n, "phase", "parameter", "reference phase",
                                     ref.phase.tolist(), "Angle")),
        ("VR_OFFSET", joint_variables(n, "offset", "parameter", "reference offset",
                                      ref.offset.tolist(), "Angle")),
        ("VR_PERIOD", parameter("period", scenario_period(scenario),
                                "sample period h = the communication step size",
                                declared="Time")),
        ("VR_EXTERNAL_REFERENCE", parameter("external_reference", 0.0,
                                            "take q_d, qd_d from the *_external inputs instead "
                                            "of the built-in cosines", "Boolean")),
    ]  # fmt: skip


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

    # One parameter for both keys (a scenario gives at most one): the C FMU applies it where
    # the master does, by the layer when it is on, else by the law (fmi2_controller.c).
    law = scenario.controller.gains  # None for sign_switching_pid, which has no zeta
    if block is not None or law is None:
        dead_zone = c["zeta_dead_zone"]
    else:
        dead_zone = law.zeta_dead_zone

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


def _start_text(v: Variable) -> str:
    if v.type == "Boolean":
        return "true" if v.start else "false"
    if v.type == "Integer":
        return str(int(v.start))
    return xml_number(v.start)


def _xml_without_guid(scenario: Scenario, guid: str, kind: ControllerKind) -> str:
    """Return the ``modelDescription.xml`` text with `guid` in it."""
    all_variables = variables(scenario, kind)
    root = ET.Element(
        "fmiModelDescription",
        {
            "fmiVersion": "2.0",
            "modelName": kind.identifier,
            "guid": guid,
            "description": f"{kind.description} of scenario {scenario.name!r}, sampled "
            "(forward Euler, outputs held between communication points)",
            # The flat path of before issue 20: this text is in the FMU (its GUID hashes it),
            # kept until step 2 changes it with the generated C headers below.
            "generationTool": "fmu-ctrl export-controller (fmu_ctrl/controller_fmu.py)",
            "variableNamingConvention": "structured",
            "numberOfEventIndicators": "0",
        },
    )
    # The order of the elements is the one the FMI 2.0 schema prescribes.
    _co_simulation_element(root, kind)
    unit_and_type_definitions(root)
    _log_categories_element(root)
    period = scenario_period(scenario)
    ET.SubElement(root, "DefaultExperiment", {
        "startTime": "0", "stopTime": xml_number(scenario.simulation.stop_time),
        "stepSize": xml_number(period)})  # fmt: skip
    _model_variables_element(root, all_variables)
    _model_structure_element(root, all_variables)
    ET.indent(root, space="  ")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def _co_simulation_element(root: ET.Element, kind: ControllerKind) -> ET.Element:
    """Return the ``CoSimulation`` element added to `root`: capabilities and C sources."""
    cs = ET.SubElement(
        root,
        "CoSimulation",
        {
            "modelIdentifier": kind.identifier,
            "needsExecutionTool": "false",
            "canHandleVariableCommunicationStepSize": "false",
            "canInterpolateInputs": "false",
            "maxOutputDerivativeOrder": "0",
            "canRunAsynchronuously": "false",
            "canBeInstantiatedOnlyOncePerProcess": "false",
            "canNotUseMemoryManagementFunctions": "false",
            "canGetAndSetFMUstate": "false",
            "canSerializeFMUstate": "false",
            "providesDirectionalDerivative": "false",
        },
    )
    files = ET.SubElement(cs, "SourceFiles")
    names = (*kind.sources, *SHARED_GLUE_SOURCES)
    for name in sorted(n for n in names if n.endswith(".c")):
        ET.SubElement(files, "File", {"name": name})
    ET.SubElement(files, "File", {"name": "controller_description.c"})
    return cs


def _log_categories_element(root: ET.Element) -> ET.Element:
    """Return the ``LogCategories`` element added to `root`."""
    categories = ET.SubElement(root, "LogCategories")
    ET.SubElement(categories, "Category", {"name": "logStatusError",
                                           "description": "Errors (always logged)"})  # fmt: skip
    ET.SubElement(categories, "Category", {"name": "logCalls",
                                           "description": "Trace of every FMI call"})  # fmt: skip
    return categories


def _model_variables_element(root: ET.Element, all_variables: list[Variable]) -> ET.Element:
    """Return the ``ModelVariables`` element added to `root`, value reference = position."""
    model_variables = ET.SubElement(root, "ModelVariables")
    for vr, v in enumerate(all_variables):
        attributes = {"name": v.name, "valueReference": str(vr), "description": v.description,
                      "causality": v.causality, "variability": v.variability}  # fmt: skip
        if v.causality != "input":
            attributes["initial"] = "exact"
        element = ET.SubElement(model_variables, "ScalarVariable", attributes)
        typed = {"start": _start_text(v)}
        if v.declared_type is not None:
            typed = {"declaredType": v.declared_type, **typed}
        if v.type == "Integer":
            typed |= {"min": "1", "max": str(v.maximum)}
        ET.SubElement(element, v.type, typed)
    return model_variables


def _model_structure_element(root: ET.Element, all_variables: list[Variable]) -> ET.Element:
    """Return the ``ModelStructure`` element added to `root`: every output, no dependency."""
    structure = ET.SubElement(root, "ModelStructure")
    outputs = ET.SubElement(structure, "Outputs")
    for vr, v in enumerate(all_variables):
        if v.causality == "output":
            # Sampled: no output depends on an input of the same instant.
            ET.SubElement(outputs, "Unknown", {"index": str(vr + 1), "dependencies": ""})
    return structure


def model_description_xml(scenario: Scenario, kind: ControllerKind = NUSSBAUM_KIND) -> str:
    """Return the FMU's ``modelDescription.xml``; its GUID is a hash of the rest of it."""
    placeholder = "{00000000-0000-0000-0000-000000000000}"
    body = _xml_without_guid(scenario, placeholder, kind)
    guid = "{" + str(uuid.UUID(hashlib.sha256(body.encode()).hexdigest()[:32], version=4)) + "}"
    return body.replace(placeholder, guid, 1)


def guid_of(xml: str) -> str:
    """Return the GUID written in a model description."""
    return ET.fromstring(xml).attrib["guid"]


_TYPE_C = {"Real": "MODEL_REAL", "Integer": "MODEL_INTEGER", "Boolean": "MODEL_BOOLEAN"}
_CAUSALITY_C = {
    "parameter": "CAUSALITY_PARAMETER",
    "input": "CAUSALITY_INPUT",
    "output": "CAUSALITY_OUTPUT",
}


def c_header(scenario: Scenario, guid: str, kind: ControllerKind = NUSSBAUM_KIND) -> str:
    """``controller_description.h``: identifier, GUID, sizes and value-reference bases."""
    lines = [
        "/* controller_description.h - generated by fmu_ctrl/controller_fmu.py: do not edit. */",
        "#ifndef CONTROLLER_DESCRIPTION_H",
        "#define CONTROLLER_DESCRIPTION_H",
        f'#define MODEL_IDENTIFIER "{kind.identifier}"',
        f'#define MODEL_GUID "{guid}"',
        f"#define N_JOINTS {scenario.joints}",
        f"#define N_NODES {scenario.controller.rbf_nodes}",
        f"#define N_VARIABLES {len(variables(scenario, kind))}",
    ]
    vr = 0
    for macro, group in kind.groups(scenario):
        lines.append(f"#define {macro} {vr} /* {group[0].name} .. {group[-1].name} */")
        vr += len(group)
    return "\n".join([*lines, "#endif", ""])


def c_source(scenario: Scenario, kind: ControllerKind = NUSSBAUM_KIND) -> str:
    """``controller_description.c``: the variable table, in value-reference order."""
    rows = [
        f'    {{"{v.name}", {_CAUSALITY_C[v.causality]}, VARIABILITY_{v.variability.upper()}, '
        f"{float(v.start)!r}}},"
        for v in variables(scenario, kind)
    ]
    types = [f"    {_TYPE_C[v.type]}," for v in variables(scenario, kind)]
    return "\n".join([
        "/* controller_description.c - generated by fmu_ctrl/controller_fmu.py: do not edit. */",
        '#include "controller_api.h"',
        '#include "controller_description.h"',
        "",
        "const ModelRealVariable controller_variables[N_VARIABLES] = {",
        *rows,
        "};",
        "",
        "const ModelType controller_types[N_VARIABLES] = {",
        *types,
        "};",
        "",
    ])  # fmt: skip


def generated_files(scenario: Scenario, kind: ControllerKind = NUSSBAUM_KIND) -> dict[str, str]:
    """Name -> text of every file generated from the description."""
    xml = model_description_xml(scenario, kind)
    return {
        "modelDescription.xml": xml,
        "controller_description.h": c_header(scenario, guid_of(xml), kind),
        "controller_description.c": c_source(scenario, kind),
    }


def hand_written_sources(kind: ControllerKind = NUSSBAUM_KIND) -> list[Path]:
    """Return the hand-written C sources and headers that go into the FMU, sorted by name.

    Those of ``controller_fmu/src`` and the FMI glue shared with the plant FMUs
    (``plant_fmu/src``): each FMU ships every file it is built from.
    """
    src = controller_sources().src
    own = [src / name for name in kind.sources]
    shared = [plant_sources().src / name for name in SHARED_GLUE_SOURCES]
    return sorted([*own, *shared], key=lambda p: p.name)


def export_controller(
    scenario: Scenario, output: Path, kind: ControllerKind = NUSSBAUM_KIND
) -> Path:
    """Compile the scenario's controller FMU and write it to `output` (atomically).

    Parameters
    ----------
    scenario : Scenario
    output : pathlib.Path
        The ``.fmu`` file to write; parent directories are created.
    kind : ControllerKind
        The scenario's controller FMU (``fmu_ctrl.export.switching_fmu.fmu_kind``).

    Returns
    -------
    pathlib.Path
        `output`.

    Raises
    ------
    BuildError
        If there is no C compiler or compilation fails.
    """
    platform_dir, suffix = build_platform()
    output = Path(output)
    output.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="fmu-ctrl-export-") as tmp:
        folder = Path(tmp)
        for name, text in generated_files(scenario, kind).items():
            (folder / name).write_text(text)
        library = folder / f"{kind.identifier}{suffix}"
        _compile(folder, library, kind)
        generated = [folder / "controller_description.c", folder / "controller_description.h"]
        sources = [*hand_written_sources(kind), *generated]
        entries = fmu_entries(folder / "modelDescription.xml", platform_dir, library, sources)
        replace_file(output, lambda handle: write_zip(handle, entries))
    return output


def _compile(generated: Path, library: Path, kind: ControllerKind) -> None:
    """Compile the equations, the glue and the generated table into `library`."""
    sources = [p for p in hand_written_sources(kind) if p.suffix == ".c"]
    sources.append(generated / "controller_description.c")
    includes = [fmi_headers(), controller_sources().src, plant_sources().src, generated]
    run_compiler("the controller FMU", compile_command(sources, library, includes))
