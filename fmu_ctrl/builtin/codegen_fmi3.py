"""The FMI 3.0 files of a built-in arm: ``modelDescription.xml`` and ``buildDescription.xml``.

The variables, value references, units, types and dependencies are those of the
FMI 2.0 description (:mod:`fmu_ctrl.builtin.codegen`, one
:class:`~fmu_ctrl.builtin.arm_catalogue.ArmModel`), written in FMI 3.0's
schema, plus the independent variable ``time`` at value reference ``N_REALS``
(the FMI 3.0 glue, ``plant_fmu/src/fmi3_glue.h``, reads it there).  The C
variable table (``model_description.h`` / ``.c``) is the FMI 2.0 build's, unchanged:
the FMI 3.0 glue is a layer over the FMI 2.0 glue.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

from fmu_ctrl.builtin.arm_catalogue import ArmModel
from fmu_ctrl.builtin.arm_variables import FMU_STATE, GLUE_SOURCES, arm_variables
from fmu_ctrl.builtin.codegen import (
    _NONNEGATIVE_TYPES,
    _TYPES,
    _dependencies,
    dependency_attributes,
    generated_files,
    unit_definitions,
    variable_attributes,
    xml_number,
)

#: The FMI 3.0 layer over the FMI 2.0 glue of :data:`~fmu_ctrl.builtin.codegen.GLUE_SOURCES`.
FMI3_GLUE_SOURCES = (
    "fmi3_common.c",
    "fmi3_model_exchange.c",
    "fmi3_co_simulation.c",
    "fmi3_glue.h",
)


def source_files(arm: ArmModel) -> list[str]:
    """Return the C files of `arm`'s FMI 3.0 build, generated ``model_description.c`` included."""
    names = {*GLUE_SOURCES, *FMI3_GLUE_SOURCES, *arm.equations}
    return [*sorted(n for n in names if n.endswith(".c")), "model_description.c"]


# FMU state: the FMI 2.0 glue's (fmi3GetFMUState ... forward to it), under its one flag.
_COMMON_CAPABILITIES = {
    "canGetAndSetFMUState": "true" if FMU_STATE else "false",
    "canSerializeFMUState": "true" if FMU_STATE else "false",
    "providesDirectionalDerivatives": "false",
    "providesAdjointDerivatives": "false",
    "providesPerElementDependencies": "false",
}

_LOG_CATEGORIES = (
    ("logStatusError", "Errors: illegal calls, bad arguments, failed evaluation (always logged)"),
    ("logStatusDiscard", "Discarded Co-Simulation steps, unavailable status (always logged)"),
    ("logCalls", "Trace of every FMI call"),
)


def _units_and_types(root: ET.Element) -> None:
    unit_definitions(root)
    types = ET.SubElement(root, "TypeDefinitions")
    for name, quantity, unit, display in _TYPES:
        attributes = {"name": name, "quantity": quantity, "unit": unit}
        if display is not None:
            attributes["displayUnit"] = display
        if name in _NONNEGATIVE_TYPES:
            attributes["min"] = "0"
        ET.SubElement(types, "Float64Type", attributes)


def _model_variables(root: ET.Element, arm: ArmModel) -> dict[str, int]:
    """Append ModelVariables (``time`` first); return name -> value reference."""
    variables = arm_variables(arm)
    vrs = {v.name: vr for vr, v in enumerate(variables)}
    vrs["time"] = len(variables)
    element = ET.SubElement(root, "ModelVariables")
    ET.SubElement(
        element,
        "Float64",
        {
            "name": "time",
            "valueReference": str(vrs["time"]),
            "description": "simulation time",
            "causality": "independent",
            "variability": "continuous",
            "declaredType": "Time",
        },
    )
    for vr, v in enumerate(variables):
        attributes = variable_attributes(vr, v)
        if v.declared_type is not None:
            attributes["declaredType"] = v.declared_type
        if v.start is not None:
            attributes["start"] = xml_number(v.start)
        if v.derivative_of is not None:
            attributes["derivative"] = str(vrs[v.derivative_of])
        ET.SubElement(element, "Float64", attributes)
    return vrs


_SECTIONS = {
    "Outputs": "Output",
    "Derivatives": "ContinuousStateDerivative",
    "InitialUnknowns": "InitialUnknown",
}


def _model_structure(root: ET.Element, arm: ArmModel, vrs: dict[str, int]) -> None:
    structure = ET.SubElement(root, "ModelStructure")
    for section, unknowns in _dependencies(arm).items():
        for unknown in sorted(unknowns, key=vrs.__getitem__):
            attributes = dependency_attributes(unknown, unknowns[unknown], vrs, "valueReference")
            ET.SubElement(structure, _SECTIONS[section], attributes)


def model_description_xml(arm: ArmModel) -> str:
    """Return the FMI 3.0 ``modelDescription.xml`` of `arm` (Model Exchange and Co-Simulation)."""
    root = ET.Element(
        "fmiModelDescription",
        {
            "fmiVersion": "3.0",
            "modelName": arm.identifier,
            "instantiationToken": arm.guid,
            "description": arm.description,
            "generationTool": "fmu-ctrl plant_fmu (fmu_ctrl/builtin/codegen_fmi3.py)",
            "variableNamingConvention": "structured",
        },
    )
    identifier = {"modelIdentifier": arm.identifier}
    ET.SubElement(
        root,
        "ModelExchange",
        {**identifier, "needsCompletedIntegratorStep": "false", **_COMMON_CAPABILITIES},
    )
    ET.SubElement(
        root,
        "CoSimulation",
        {
            **identifier,
            **_COMMON_CAPABILITIES,
            "canHandleVariableCommunicationStepSize": "true",
            "maxOutputDerivativeOrder": "0",
            "hasEventMode": "false",
            "providesIntermediateUpdate": "false",
            "mightReturnEarlyFromDoStep": "false",
            "canReturnEarlyAfterIntermediateUpdate": "false",
        },
    )
    _units_and_types(root)
    categories = ET.SubElement(root, "LogCategories")
    for name, what in _LOG_CATEGORIES:
        ET.SubElement(categories, "Category", {"name": name, "description": what})
    ET.SubElement(
        root,
        "DefaultExperiment",
        {"startTime": "0", "stopTime": "10", "tolerance": "1e-10", "stepSize": "0.02"},
    )
    vrs = _model_variables(root, arm)
    _model_structure(root, arm, vrs)
    ET.indent(root, space="  ")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def build_description_xml(arm: ArmModel) -> str:
    """Return ``sources/buildDescription.xml``: the C files and library of the FMI 3.0 build."""
    root = ET.Element("fmiBuildDescription", {"fmiVersion": "3.0"})
    configuration = ET.SubElement(root, "BuildConfiguration", {"modelIdentifier": arm.identifier})
    files = ET.SubElement(configuration, "SourceFileSet", {"language": "C99"})
    for name in source_files(arm):
        ET.SubElement(files, "SourceFile", {"name": name})
    ET.SubElement(configuration, "Library", {"name": "m", "description": "the C maths library"})
    ET.indent(root, space="  ")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def generated_files_fmi3(arm: ArmModel) -> dict[str, str]:
    """Name -> text of every file generated for `arm`'s FMI 3.0 build."""
    files = dict(generated_files(arm))
    files["modelDescription.xml"] = model_description_xml(arm)
    files["buildDescription.xml"] = build_description_xml(arm)
    return files
