"""The controller FMU's FMI 2.0 ``modelDescription.xml`` and its C variable table.

Both come from one description (:mod:`fmu_ctrl.export.controller_variables`), so
value references, names, types and start values cannot disagree between the
XML and the binary; the GUID is a hash of the XML, compiled in and checked by
``fmi2Instantiate`` (``instantiationToken`` of the FMI 3.0 description,
:mod:`fmu_ctrl.export.controller_xml3`, is made the same way).
"""

from __future__ import annotations

import hashlib
import uuid
import xml.etree.ElementTree as ET
from collections.abc import Callable

from fmu_ctrl.builtin.codegen import unit_and_type_definitions, xml_number
from fmu_ctrl.export.controller_variables import (
    NUSSBAUM_KIND,
    ControllerKind,
    Variable,
    c_file_names,
    scenario_period,
    variables,
)
from fmu_ctrl.scenario.scenario import Scenario

#: Written where the GUID goes, then replaced by the hash of the text.
GUID_PLACEHOLDER = "{00000000-0000-0000-0000-000000000000}"


def description_text(kind: ControllerKind, scenario: Scenario) -> str:
    """Return the model description's ``description``: what the FMU is and how it steps."""
    return (f"{kind.description} of scenario {scenario.name!r}, sampled (forward Euler, outputs "
            "held between communication points)")  # fmt: skip


def xml_text(root: ET.Element) -> str:
    """Return `root` as an indented XML document."""
    ET.indent(root, space="  ")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def with_hashed_guid(text_with: Callable[[str], str]) -> str:
    """Return ``text_with(guid)`` where the GUID is a hash of the text around it."""
    body = text_with(GUID_PLACEHOLDER)
    guid = "{" + str(uuid.UUID(hashlib.sha256(body.encode()).hexdigest()[:32], version=4)) + "}"
    return body.replace(GUID_PLACEHOLDER, guid, 1)


def start_text(v: Variable) -> str:
    """Return the XML text of `v`'s start value (``true``/``false``, an integer, a number)."""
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
            "description": description_text(kind, scenario),
            "generationTool": "fmu-ctrl export-controller (fmu_ctrl/export/controller_xml.py)",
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
    return xml_text(root)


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
    for name in c_file_names(kind, 2):
        ET.SubElement(files, "File", {"name": name})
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
        typed = {"start": start_text(v)}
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
    return with_hashed_guid(lambda guid: _xml_without_guid(scenario, guid, kind))


def guid_of(xml: str) -> str:
    """Return the GUID (FMI 2.0) or instantiation token (FMI 3.0) of a model description."""
    attributes = ET.fromstring(xml).attrib
    return attributes.get("guid") or attributes["instantiationToken"]


_TYPE_C = {"Real": "MODEL_REAL", "Integer": "MODEL_INTEGER", "Boolean": "MODEL_BOOLEAN"}
_CAUSALITY_C = {
    "parameter": "CAUSALITY_PARAMETER",
    "input": "CAUSALITY_INPUT",
    "output": "CAUSALITY_OUTPUT",
}


def c_header(scenario: Scenario, guid: str, kind: ControllerKind = NUSSBAUM_KIND) -> str:
    """``controller_description.h``: identifier, GUID, sizes and value-reference bases."""
    lines = [
        "/* controller_description.h - generated by fmu_ctrl/export/controller_xml.py: "
        "do not edit. */",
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
        "/* controller_description.c - generated by fmu_ctrl/export/controller_xml.py: "
        "do not edit. */",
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
