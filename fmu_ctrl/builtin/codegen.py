"""Generated files of a built-in arm: ``modelDescription.xml`` and the C variable table.

Both are generated from one :class:`~fmu_ctrl.builtin.arm_catalogue.ArmModel`, so the
GUID, the value references, names, causalities and start values cannot
disagree between the XML and the binary.  :func:`generated_files` returns them.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

from fmu_ctrl.builtin.arm_catalogue import ArmModel
from fmu_ctrl.builtin.arm_variables import (
    DEFAULT_MAX_INTERNAL_STEP,
    FMU_STATE,
    GLUE_SOURCES,
    Variable,
    arm_variables,
    variable_groups,
)

__all__ = ["DEFAULT_MAX_INTERNAL_STEP", "FMU_STATE", "GLUE_SOURCES", "generated_files"]

_UNITS = [
    ("rad", {"rad": "1"}, ("deg", "57.29577951308232")),
    ("rad/s", {"s": "-1", "rad": "1"}, ("deg/s", "57.29577951308232")),
    ("rad/s2", {"s": "-2", "rad": "1"}, None),
    ("N.m", {"kg": "1", "m": "2", "s": "-2"}, None),
    ("N.m.s/rad", {"kg": "1", "m": "2", "s": "-1", "rad": "-1"}, None),
    ("kg", {"kg": "1"}, None),
    ("m", {"m": "1"}, None),
    ("kg.m2", {"kg": "1", "m": "2"}, None),
    ("m/s2", {"m": "1", "s": "-2"}, None),
    ("J", {"kg": "1", "m": "2", "s": "-2"}, None),
    ("s", {"s": "1"}, None),
]

_TYPES = [
    ("Angle", "Angle", "rad", "deg"),
    ("AngularVelocity", "AngularVelocity", "rad/s", "deg/s"),
    ("AngularAcceleration", "AngularAcceleration", "rad/s2", None),
    ("Torque", "Torque", "N.m", None),
    ("RotationalDampingConstant", "RotationalDampingConstant", "N.m.s/rad", None),
    ("Mass", "Mass", "kg", None),
    ("Length", "Length", "m", None),
    ("Inertia", "MomentOfInertia", "kg.m2", None),
    ("Acceleration", "Acceleration", "m/s2", None),
    ("Energy", "Energy", "J", None),
    ("Time", "Time", "s", None),
]

_NONNEGATIVE_TYPES = {"Mass", "Length", "Inertia"}


def xml_number(value: float) -> str:
    """Shortest round-trip decimal of `value` (``5`` rather than ``5.0``)."""
    text = repr(float(value))
    return text[:-2] if text.endswith(".0") else text


def _interface(root: ET.Element, tag: str, arm: ArmModel, attributes: dict[str, str]) -> None:
    common = {
        "canNotUseMemoryManagementFunctions": "false",
        "canGetAndSetFMUstate": "true" if FMU_STATE else "false",
        "canSerializeFMUstate": "true" if FMU_STATE else "false",
        "providesDirectionalDerivative": "false",
    }
    element = ET.SubElement(root, tag, {"modelIdentifier": arm.identifier, **attributes, **common})
    files = ET.SubElement(element, "SourceFiles")
    for path in sorted(n for n in {*GLUE_SOURCES, *arm.equations} if n.endswith(".c")):
        ET.SubElement(files, "File", {"name": path})
    ET.SubElement(files, "File", {"name": "model_description.c"})


def unit_definitions(root: ET.Element) -> None:
    """Append the UnitDefinitions (rad, N.m, ...): the same in FMI 2.0 and 3.0."""
    units = ET.SubElement(root, "UnitDefinitions")
    for name, base, display in _UNITS:
        unit = ET.SubElement(units, "Unit", {"name": name})
        ET.SubElement(unit, "BaseUnit", base)
        if display is not None:
            ET.SubElement(unit, "DisplayUnit", {"name": display[0], "factor": display[1]})


def unit_and_type_definitions(root: ET.Element) -> None:
    """Append the UnitDefinitions and TypeDefinitions (Angle, Torque, ...) to a model description.

    Shared by the plant's and the controller FMU's ``modelDescription.xml``.
    """
    unit_definitions(root)
    types = ET.SubElement(root, "TypeDefinitions")
    for name, quantity, unit, display in _TYPES:
        simple = ET.SubElement(types, "SimpleType", {"name": name})
        real = {"quantity": quantity, "unit": unit}
        if display is not None:
            real["displayUnit"] = display
        if name in _NONNEGATIVE_TYPES:
            real["min"] = "0"
        ET.SubElement(simple, "Real", real)


def variable_attributes(vr: int, v: Variable) -> dict[str, str]:
    """Name, value reference, description, causality, variability, initial: FMI 2.0 and 3.0."""
    attributes = {"name": v.name, "valueReference": str(vr)}
    if v.description:
        attributes["description"] = v.description
    attributes |= {"causality": v.causality, "variability": v.variability}
    if v.causality == "parameter":
        attributes["initial"] = "exact"
    elif v.causality != "input":
        attributes["initial"] = "calculated"
    return attributes


def _scalar_variable(parent: ET.Element, vr: int, v: Variable, index: dict[str, int]) -> None:
    element = ET.SubElement(parent, "ScalarVariable", variable_attributes(vr, v))
    real = {} if v.declared_type is None else {"declaredType": v.declared_type}
    if v.start is not None:
        real["start"] = xml_number(v.start)
    if v.derivative_of is not None:
        real["derivative"] = str(index[v.derivative_of])
    ET.SubElement(element, "Real", real)


def _dependencies(arm: ArmModel) -> dict[str, dict[str, list[tuple[str, str]]]]:
    """ModelStructure: per section, unknown -> [(known, dependenciesKind or "")]."""
    n = arm.n_links
    links = range(1, n + 1)
    u = [f"u[{i}]" for i in links]
    states = [f"q[{i}]" for i in links] + [f"qd[{i}]" for i in links]
    # l_n does not enter: the dynamics use lc_n and I_n of the last link
    geometry = [f"m{i}" for i in links] + [f"l{i}" for i in range(1, n)]
    geometry += [f"lc{i}" for i in links] + [f"I{i}" for i in links] + ["g"]
    initial = [f"q0[{i}]" for i in links] + [f"qd0[{i}]" for i in links]
    kappa = [f"kappa[{i},{j}]" for i in links for j in links]
    friction = [f"{name}[{i}]" for name in ("b", "fc", "vs") for i in links]
    limits = [f"tau_max[{i}]" for i in links]

    def plain(names: list[str]) -> list[tuple[str, str]]:
        return [(name, "") for name in names]

    outputs = {s: [] for s in states}
    # "dependent": the torque limit makes tau piecewise linear in u
    outputs |= {f"tau[{i}]": [(x, "dependent") for x in u] for i in links}
    outputs["energy"] = [(x, "dependent") for x in states]
    derivatives = {f"der(q[{i}])": [(f"qd[{i}]", "constant")] for i in links}
    derivatives |= {f"der(qd[{i}])": [(x, "dependent") for x in u + states] for i in links}
    initial_unknowns = {f"q[{i}]": plain([f"q0[{i}]"]) for i in links}
    initial_unknowns |= {f"qd[{i}]": plain([f"qd0[{i}]"]) for i in links}
    initial_unknowns |= {f"der(q[{i}])": plain([f"qd0[{i}]"]) for i in links}
    dynamics = plain(u + geometry + kappa + friction + limits + initial)
    initial_unknowns |= {f"der(qd[{i}])": dynamics for i in links}
    initial_unknowns |= {
        f"tau[{i}]": plain(u + [f"kappa[{i},{j}]" for j in links] + [f"tau_max[{i}]"])
        for i in links
    }
    initial_unknowns["energy"] = plain(geometry + initial)
    return {"Outputs": outputs, "Derivatives": derivatives, "InitialUnknowns": initial_unknowns}


def _model_structure(root: ET.Element, arm: ArmModel, index: dict[str, int]) -> None:
    structure = ET.SubElement(root, "ModelStructure")
    for section, unknowns in _dependencies(arm).items():
        element = ET.SubElement(structure, section)
        for unknown in sorted(unknowns, key=index.__getitem__):
            attributes = dependency_attributes(unknown, unknowns[unknown], index, "index")
            ET.SubElement(element, "Unknown", attributes)


def dependency_attributes(
    unknown: str, knowns: list[tuple[str, str]], number: dict[str, int], attribute: str
) -> dict[str, str]:
    """Return an unknown's attributes: its number (`attribute`), its dependencies and their kinds.

    FMI 2.0 numbers variables by ``index``, FMI 3.0 by ``valueReference``
    (:mod:`fmu_ctrl.builtin.codegen_fmi3`); the dependencies are listed in that order.
    """
    knowns = sorted(knowns, key=lambda k: number[k[0]])
    attributes = {attribute: str(number[unknown])}
    attributes["dependencies"] = " ".join(str(number[k]) for k, _ in knowns)
    kinds = [kind for _, kind in knowns]
    if any(kinds):
        attributes["dependenciesKind"] = " ".join(kinds)
    return attributes


def _model_description_xml(arm: ArmModel) -> str:
    """Return the ``modelDescription.xml`` of `arm` (FMI 2.0, ME and CS)."""
    variables = arm_variables(arm)
    index = {v.name: i + 1 for i, v in enumerate(variables)}
    root = ET.Element(
        "fmiModelDescription",
        {
            "fmiVersion": "2.0",
            "modelName": arm.identifier,
            "guid": arm.guid,
            "description": arm.description,
            # The flat path of before issue 20: this text is in the built FMU (its sha256 in
            # summary.json, and the C headers below), kept until step 2 changes them together.
            "generationTool": "fmu-ctrl plant_fmu (fmu_ctrl/build.py)",
            "variableNamingConvention": "structured",
            "numberOfEventIndicators": "0",
        },
    )
    _interface(root, "ModelExchange", arm, {"completedIntegratorStepNotNeeded": "true"})
    _interface(
        root,
        "CoSimulation",
        arm,
        {
            "needsExecutionTool": "false",
            "canHandleVariableCommunicationStepSize": "true",
            "canInterpolateInputs": "false",
            "maxOutputDerivativeOrder": "0",
            "canRunAsynchronuously": "false",
            "canBeInstantiatedOnlyOncePerProcess": "false",
        },
    )
    unit_and_type_definitions(root)
    categories = ET.SubElement(root, "LogCategories")
    for name, what in [
        (
            "logStatusError",
            "Errors: illegal calls, bad arguments, failed evaluation (always logged)",
        ),
        ("logStatusDiscard", "Discarded Co-Simulation steps, unavailable status (always logged)"),
        ("logCalls", "Trace of every FMI call"),
    ]:
        ET.SubElement(categories, "Category", {"name": name, "description": what})
    ET.SubElement(
        root,
        "DefaultExperiment",
        {
            "startTime": "0",
            "stopTime": "10",
            "tolerance": "1e-10",
            "stepSize": "0.02",
        },
    )
    model_variables = ET.SubElement(root, "ModelVariables")
    for vr, v in enumerate(variables):
        _scalar_variable(model_variables, vr, v, index)
    _model_structure(root, arm, index)
    ET.indent(root, space="  ")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


# ------------------------------------------------------ C variable table


_CAUSALITY_C = {
    "parameter": "CAUSALITY_PARAMETER",
    "input": "CAUSALITY_INPUT",
    "output": "CAUSALITY_OUTPUT",
    "local": "CAUSALITY_LOCAL",
}
_VARIABILITY_C = {"fixed": "VARIABILITY_FIXED", "continuous": "VARIABILITY_CONTINUOUS"}


def _c_header(arm: ArmModel) -> str:
    """``model_description.h``: identifier, GUID, sizes and value-reference bases."""
    lines = [
        f"/* model_description.h - generated by fmu_ctrl/build.py for {arm.identifier}:",
        " * do not edit.  Value references of the arrays u, q, ... start at the",
        " * VR_ bases below; kappa is stored row by row. */",
        "#ifndef MODEL_DESCRIPTION_H",
        "#define MODEL_DESCRIPTION_H",
        "",
        f'#define MODEL_IDENTIFIER "{arm.identifier}"',
        f'#define MODEL_GUID "{arm.guid}"',
        f"#define N_LINKS {arm.n_links}",
        f"#define N_STATES {2 * arm.n_links}",
        f"#define N_REALS {len(arm_variables(arm))}",
        "",
    ]
    vr = 0
    for macro, group in variable_groups(arm):
        lines.append(f"#define {macro} {vr} /* {group[0].name} .. {group[-1].name} */")
        vr += len(group)
    return "\n".join([*lines, "", *_c_model_data(arm), "", "#endif /* MODEL_DESCRIPTION_H */", ""])


def _c_field(group: list[Variable], n_links: int) -> str:
    """C member of ``ModelData`` for a group: ``m[N_LINKS]``, ``kappa[N_LINKS][N_LINKS]``, ``g``."""
    first = group[0].name
    # "m1" -> m, "I1" -> I, "u[1]" -> u, "der(qd[1])" -> der_qd, "kappa[1,1]" -> kappa
    base = first.split("[")[0] if "[" in first else first.rstrip("0123456789")
    base = base.replace("der(", "der_")
    if len(group) == 1 and not any(c.isdigit() for c in first):
        return base
    if len(group) == n_links * n_links and "," in first:
        return f"{base}[N_LINKS][N_LINKS]"
    return f"{base}[N_LINKS]"


def _c_model_data(arm: ArmModel) -> list[str]:
    """``ModelData``: every variable by name, laid out as the value-reference array r[]."""
    fields = [f"    double {_c_field(group, arm.n_links)};" for _, group in variable_groups(arm)]
    return [
        "/* Every real variable by name, in value-reference order, so that the",
        " * equations read p->m[1] * p->l[0] (m2 l1 of the paper) rather than r[...].",
        " * model_description.c checks at compile time that the layout matches. */",
        "typedef struct {",
        *fields,
        "} ModelData;",
    ]


def _c_layout_checks(arm: ArmModel) -> list[str]:
    """Compile-time checks (a negative array size fails) that ModelData overlays r[]."""
    checks = [("sizeof(ModelData)", "N_REALS")]
    checks += [
        (f"offsetof(ModelData, {_c_field(group, arm.n_links).split('[')[0]})", macro)
        for macro, group in variable_groups(arm)
    ]
    return [
        "/* ModelData must overlay r[] exactly: the model reads r through it. */",
        *(
            f"typedef char layout_check_{k}[({left} == ({right}) * sizeof(double)) ? 1 : -1];"
            for k, (left, right) in enumerate(checks)
        ),
    ]


def _c_source(arm: ArmModel) -> str:
    """``model_description.c``: the variable table and ``model_info`` of `arm`."""
    variables = arm_variables(arm)
    vrs = {v.name: vr for vr, v in enumerate(variables)}
    states = [f"q[{i}]" for i in range(1, arm.n_links + 1)]
    states += [f"qd[{i}]" for i in range(1, arm.n_links + 1)]
    rows = [
        f'    {{"{v.name}", {_CAUSALITY_C[v.causality]}, {_VARIABILITY_C[v.variability]}, '
        f"{repr(float(v.start or 0.0))}}},"
        for v in variables
    ]
    state_vrs = ", ".join(str(vrs[s]) for s in states)
    derivative_vrs = ", ".join(str(vrs[f"der({s})"]) for s in states)
    return "\n".join(
        [
            f"/* model_description.c - generated by fmu_ctrl/build.py for {arm.identifier}:",
            " * do not edit.  The variables, in value-reference order. */",
            "#include <stddef.h>",
            "",
            '#include "model_api.h"',
            '#include "model_description.h"',
            "",
            "static const ModelRealVariable reals[N_REALS] = {",
            *rows,
            "};",
            "",
            *_c_layout_checks(arm),
            "",
            "/* Same order as ModelStructure/Derivatives in modelDescription.xml. */",
            f"static const unsigned int state_vrs[N_STATES] = {{{state_vrs}}};",
            f"static const unsigned int derivative_vrs[N_STATES] = {{{derivative_vrs}}};",
            "",
            "const ModelInfo model_info = {",
            "    MODEL_IDENTIFIER, MODEL_GUID, N_REALS, reals,",
            "    N_STATES, state_vrs, derivative_vrs,",
            "    0, /* event indicators */",
            "    1, /* Co-Simulation */",
            "    VR_MAX_INTERNAL_STEP,",
            "    NULL, /* every variable is Real */",
            "    0, /* Model Exchange too */",
            "    0, NULL, /* no model data, no hook at fmi2ExitInitializationMode */",
            f"    {int(FMU_STATE)}, /* FMU state: get, set, serialize */",
            "};",
            "",
        ]
    )


def generated_files(arm: ArmModel) -> dict[str, str]:
    """Name -> text of every file generated from the description of `arm`."""
    return {
        "modelDescription.xml": _model_description_xml(arm),
        "model_description.h": _c_header(arm),
        "model_description.c": _c_source(arm),
    }
