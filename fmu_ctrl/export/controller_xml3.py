"""The controller FMU's FMI 3.0 ``modelDescription.xml`` and ``buildDescription.xml``.

The variables, value references, start values and types are those of the FMI
2.0 description (:mod:`fmu_ctrl.export.controller_variables`), written in FMI
3.0's schema (Real as ``Float64``, Integer as ``Int32``), plus the independent
variable ``time`` at value reference ``N_VARIABLES`` (where the FMI 3.0 layer,
``plant_fmu/src/fmi3_glue.h``, reads it).  The C variable table is the FMI 2.0
build's, unchanged: the FMI 3.0 glue is a layer over the FMI 2.0 glue, so the
two FMUs compute the same numbers from the same C code.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

from fmu_ctrl.builtin.codegen import xml_number
from fmu_ctrl.builtin.codegen_fmi3 import _units_and_types
from fmu_ctrl.export.controller_variables import (
    FMI3_TYPED_DEFINE,
    NUSSBAUM_KIND,
    ControllerKind,
    Variable,
    c_file_names,
    scenario_period,
    variables,
)
from fmu_ctrl.export.controller_xml import description_text, start_text, with_hashed_guid, xml_text
from fmu_ctrl.scenario.scenario import Scenario

#: FMI 2.0 type -> FMI 3.0 element.
_ELEMENTS = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean"}

#: Capabilities of the controller FMUs (no FMU state: their instance data holds pointers).
_CO_SIMULATION = {
    "needsExecutionTool": "false",
    "canBeInstantiatedOnlyOncePerProcess": "false",
    "canGetAndSetFMUState": "false",
    "canSerializeFMUState": "false",
    "providesDirectionalDerivatives": "false",
    "providesAdjointDerivatives": "false",
    "providesPerElementDependencies": "false",
    "canHandleVariableCommunicationStepSize": "false",
    "maxOutputDerivativeOrder": "0",
    "hasEventMode": "false",
    "providesIntermediateUpdate": "false",
    "mightReturnEarlyFromDoStep": "false",
    "canReturnEarlyAfterIntermediateUpdate": "false",
}


def _variable_element(parent: ET.Element, vr: int, v: Variable) -> ET.Element:
    """Append the FMI 3.0 element of `v` (value reference `vr`) to `parent` and return it."""
    attributes = {"name": v.name, "valueReference": str(vr), "description": v.description,
                  "causality": v.causality, "variability": v.variability}  # fmt: skip
    if v.causality != "input":
        attributes["initial"] = "exact"
    if v.declared_type is not None:
        attributes["declaredType"] = v.declared_type
    if v.type == "Integer":
        attributes |= {"min": "1", "max": str(v.maximum)}
    attributes["start"] = start_text(v)
    return ET.SubElement(parent, _ELEMENTS[v.type], attributes)


def _model_variables(root: ET.Element, all_variables: list[Variable]) -> None:
    """Append ModelVariables: the controller's in value-reference order, then ``time``."""
    element = ET.SubElement(root, "ModelVariables")
    ET.SubElement(element, "Float64", {
        "name": "time", "valueReference": str(len(all_variables)),
        "description": "simulation time", "causality": "independent",
        "variability": "continuous", "declaredType": "Time"})  # fmt: skip
    for vr, v in enumerate(all_variables):
        _variable_element(element, vr, v)


def _xml_with(scenario: Scenario, token: str, kind: ControllerKind) -> str:
    """Return the FMI 3.0 ``modelDescription.xml`` text with instantiation token `token`."""
    all_variables = variables(scenario, kind)
    root = ET.Element("fmiModelDescription", {
        "fmiVersion": "3.0", "modelName": kind.identifier, "instantiationToken": token,
        "description": description_text(kind, scenario),
        "generationTool": "fmu-ctrl export-controller --fmi-version 3 "
                          "(fmu_ctrl/export/controller_xml3.py)",
        "variableNamingConvention": "structured"})  # fmt: skip
    # The order of the elements is the one the FMI 3.0 schema prescribes.
    ET.SubElement(root, "CoSimulation", {"modelIdentifier": kind.identifier, **_CO_SIMULATION})
    _units_and_types(root)
    categories = ET.SubElement(root, "LogCategories")
    for name, what in (("logStatusError", "Errors (always logged)"),
                       ("logCalls", "Trace of every FMI call")):  # fmt: skip
        ET.SubElement(categories, "Category", {"name": name, "description": what})
    ET.SubElement(root, "DefaultExperiment", {
        "startTime": "0", "stopTime": xml_number(scenario.simulation.stop_time),
        "stepSize": xml_number(scenario_period(scenario))})  # fmt: skip
    _model_variables(root, all_variables)
    structure = ET.SubElement(root, "ModelStructure")
    for vr, v in enumerate(all_variables):
        if v.causality == "output":
            # Sampled: no output depends on an input of the same instant.
            ET.SubElement(structure, "Output", {"valueReference": str(vr), "dependencies": ""})
    return xml_text(root)


def model_description_xml3(scenario: Scenario, kind: ControllerKind = NUSSBAUM_KIND) -> str:
    """Return the FMI 3.0 ``modelDescription.xml``; its token is a hash of the rest of it."""
    return with_hashed_guid(lambda token: _xml_with(scenario, token, kind))


def build_description_xml(kind: ControllerKind) -> str:
    """Return ``sources/buildDescription.xml``: the C files, the define, the maths library."""
    root = ET.Element("fmiBuildDescription", {"fmiVersion": "3.0"})
    configuration = ET.SubElement(root, "BuildConfiguration", {"modelIdentifier": kind.identifier})
    files = ET.SubElement(configuration, "SourceFileSet", {"language": "C99"})
    for name in c_file_names(kind, 3):
        ET.SubElement(files, "SourceFile", {"name": name})
    ET.SubElement(files, "PreprocessorDefinition", {
        "name": FMI3_TYPED_DEFINE,
        "description": "fmi3_typed.c has fmi3_common.c's Int32 and Boolean functions",
    })  # fmt: skip
    ET.SubElement(configuration, "Library", {"name": "m", "description": "the C maths library"})
    return xml_text(root)
