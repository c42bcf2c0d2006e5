"""Export the scenario's closed loop as an SSP 1.0 archive (``loop.ssp``).

The archive holds ``SystemStructure.ssd`` (one system: the plant FMU, the
controller FMU of :mod:`fmu_ctrl.export.controller_fmu`, their connections), the two
FMUs and two parameter sets in ``resources/``.  The XML is written with
``pyssp-standard`` (the SSP library of PyPI, which also ships the SSP 1.0
XSDs the tests validate against):

* the connections carry no transformation: the mapping's scale factors are
  the controller FMU's parameters ``q_scale``, ``qd_scale``, ``u_scale``
  (it takes q, qd in the plant's units and gives the plant ``u_plant``), so
  importers that ignore ``ssc:LinearTransformation`` (FMPy's ``simulate_ssp``,
  OMSimulator) run the same loop as those that apply it (libcosim);
* each connector has the unit the plant FMU declares for its end of the
  connection (both ends the same, so no importer converts units), defined in
  ``ssd:Units`` from the plant's ``UnitDefinitions``;
* ``resources/plant.ssv`` (parameter set "plant") sets the scenario's plant
  parameters (kappa expanded; each with the FMI type the plant FMU declares),
  ``resources/controller.ssv`` ("controller") every controller parameter
  (gains, RBF, Nussbaum function, reference, period, scales, deployment layer);
* SSP 1.0 has no element for a master's step size: it is written twice, as
  the OSP annotation ``osp:FixedStepAlgorithm baseStepSize`` of
  ``DefaultExperiment`` (read by libcosim; libcosimpy's
  ``from_ssp_file(path, step_size_ns)`` can set it too) and as OMSimulator's
  ``oms:FixedStepMaster stepSize`` annotation of the system (OMSimulator
  cannot be installed here: that one is untested).

pyssp-standard 0.9.1 ignores a parameter set's name, writes ``unit="None"``-less
Real parameters badly and puts ``ssd:Units`` after ``ssd:DefaultExperiment``;
:func:`write_parameter_set` and :class:`OrderedSSD` fill those gaps rather than
hand-writing the XML.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

from lxml import etree
from pyssp_standard import SSD, SSV, Annotation, Connection
from pyssp_standard.common_content_ssc import TypeReal
from pyssp_standard.ssd import Component, Connector, DefaultExperiment, ParameterBinding, System
from pyssp_standard.unit import BaseUnit, Unit, Units

from fmu_ctrl.builtin.build import builtin_plant_fmu
from fmu_ctrl.controllers.reference import TableReference
from fmu_ctrl.exceptions import InputError
from fmu_ctrl.export.controller_fmu import export_controller, write_archive
from fmu_ctrl.export.controller_variables import parameter_values, scenario_period
from fmu_ctrl.export.switching_fmu import fmu_kind
from fmu_ctrl.fmu.preflight import read_interface
from fmu_ctrl.scenario.scenario import Scenario

OSP_NAMESPACE = "http://opensimulationplatform.com/SSP/OSPAnnotations"
OMS_NAMESPACE = "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd"
FMU_TYPE = "application/x-fmu-sharedlibrary"
PLANT, CONTROLLER = "plant", "controller"


class OrderedSSD(SSD):
    """pyssp-standard's SSD writer with ``ssd:Units`` where the SSP 1.0 schema puts it.

    pyssp-standard 0.9.1 appends it after ``ssd:DefaultExperiment``; the schema's
    sequence is System, Enumerations, Units, DefaultExperiment.
    """

    def __write__(self) -> None:
        super().__write__()
        units = self.root.find("ssd:Units", self.namespaces)
        experiment = self.root.find("ssd:DefaultExperiment", self.namespaces)
        if units is not None and experiment is not None:
            experiment.addprevious(units)  # lxml moves the element


def plant_fmu_file(scenario: Scenario) -> Path:
    """Return the plant FMU of the scenario (the built-in one is built if needed)."""
    model = scenario.plant.builtin_model
    return builtin_plant_fmu(model) if model is not None else Path(scenario.plant.fmu)


def signals(scenario: Scenario) -> list[tuple[str, str, str, str]]:
    """Return the loop's connections: (from element, connector, to element, connector).

    Raises
    ------
    InputError
        If the plant measures no velocities (the controller FMU takes q and qd), or
        the scenario has a table input (the SSP would hold no source for it).
    """
    plant = scenario.plant
    table = "reference.file" if scenario.disturbance is None else "disturbance.file"
    if scenario.disturbance is not None or isinstance(scenario.reference, TableReference):
        raise InputError(  # the loop would run with q_d_external (or tau_d) left at 0
            f"{scenario.source}: {table}: export-ssp has no source for a table input; "
            "export-controller alone takes q_d through its q_d_external inputs"
        )
    if not plant.velocities:
        raise InputError(
            f"{scenario.source}: plant.velocities: the exported loop needs measured velocities "
            "(the controller FMU has no velocity estimator)"
        )
    links = []
    for i, (position, velocity, command) in enumerate(
        zip(plant.positions, plant.velocities, plant.inputs, strict=True), 1
    ):
        links.append((PLANT, position.name, CONTROLLER, f"q[{i}]"))
        links.append((PLANT, velocity.name, CONTROLLER, f"qd[{i}]"))
        links.append((CONTROLLER, f"u_plant[{i}]", PLANT, command.name))
    return links


def component(name: str, source: str, connectors: list[tuple[str, str, str | None]],
              ssv: str) -> Component:  # fmt: skip
    """Return an FMU component with its connectors (name, kind, unit) and its parameter set."""
    element = Component()
    element.name, element.source, element.component_type = name, source, FMU_TYPE
    element.connectors = [
        Connector(name=n, kind=kind, type_=TypeReal(unit)) for n, kind, unit in connectors
    ]
    element.parameter_bindings = [ParameterBinding(source=ssv)]
    return element


def write_parameter_set(path: Path, name: str, values: list[tuple[str, str, object]]) -> None:
    """Write an ``.ssv`` named `name` of (name, FMI type, value) with pyssp-standard."""
    with SSV(path, "w") as ssv:
        ssv.ssv_elem.name = name  # SSV(..., name=...) is ignored by pyssp-standard 0.9.1
        for parameter, kind, value in values:
            text = ("true" if value else "false") if kind == "Boolean" else value
            ssv.add_parameter(parameter, kind, value=text)
        for parameter in ssv.parameters:  # pyssp-standard writes unit=None otherwise
            typed = parameter["type_value"]
            typed.parameter = {k: v for k, v in typed.parameter.items() if v is not None}


def _annotation(kind: str, prefix: str, namespace: str) -> tuple[Annotation, etree._Element]:
    """Return an ``ssc:Annotation`` of `kind` and its element, `prefix` bound to `namespace`."""
    element = etree.Element(etree.QName(Annotation.namespaces["ssc"], "Annotation"), type=kind,
                            nsmap={prefix: namespace})  # fmt: skip
    return Annotation(element), element


def step_size_annotation(period: float) -> Annotation:
    """Return the OSP annotation that gives libcosim the fixed step (SSP 1.0 has none)."""
    annotation, element = _annotation("com.opensimulationplatform", "osp", OSP_NAMESPACE)
    algorithm = etree.SubElement(element, etree.QName(OSP_NAMESPACE, "Algorithm"))
    etree.SubElement(
        algorithm, etree.QName(OSP_NAMESPACE, "FixedStepAlgorithm"), baseStepSize=repr(period)
    )
    return annotation


def oms_step_size_annotation(period: float) -> Annotation:
    """Return OMSimulator's annotation of a system stepped at `period` (untested here)."""
    annotation, element = _annotation("org.openmodelica", "oms", OMS_NAMESPACE)
    information = etree.SubElement(
        etree.SubElement(element, etree.QName(OMS_NAMESPACE, "Annotations")),
        etree.QName(OMS_NAMESPACE, "SimulationInformation"),
    )
    etree.SubElement(information, etree.QName(OMS_NAMESPACE, "FixedStepMaster"),
                     description="oms-ma", stepSize=repr(period))  # fmt: skip
    return annotation


def connector_units(scenario: Scenario, plant_fmu: Path) -> tuple[dict[str, str | None], Units]:
    """Return each connected plant variable's unit (None if undefined) and their definitions.

    A unit the plant declares without a ``BaseUnit`` is left off (SSP requires one, and
    inventing it would tell importers a conversion that is not known).
    """
    interface = read_interface(plant_fmu)
    by_name = {v.name: v for v in interface.variables}
    units, names = Units(), {}
    for _, a, _, b in signals(scenario):
        variable = by_name.get(a) or by_name.get(b)
        definition = interface.unit_of(variable) if variable is not None else None
        if definition is None or definition.factor is None:
            names[variable.name if variable else a] = None
            continue
        base = {k: v for k, v in definition.exponents}
        base |= {"factor": definition.factor, "offset": definition.offset}
        units.add_unit(Unit(definition.name, BaseUnit(base)))
        names[variable.name] = definition.name
    return names, units


def write_ssd(scenario: Scenario, path: Path, plant_source: str, plant_fmu: Path) -> None:
    """Write ``SystemStructure.ssd`` of the loop with pyssp-standard."""
    links = signals(scenario)
    unit, units = connector_units(scenario, plant_fmu)
    plant_connectors = [(c, "output", unit.get(c)) for a, c, _, _ in links if a == PLANT]
    plant_connectors += [(c, "input", unit.get(c)) for _, _, b, c in links if b == PLANT]
    controller_connectors = [(c, "input", unit.get(p)) for _, p, b, c in links if b == CONTROLLER]
    controller_connectors += [(c, "output", unit.get(p)) for a, c, _, p in links if a == CONTROLLER]
    system = System(name=scenario.name)
    system.elements = [
        component(PLANT, plant_source, plant_connectors, "resources/plant.ssv"),
        component(CONTROLLER, f"resources/{fmu_kind(scenario).identifier}.fmu",
                  controller_connectors, "resources/controller.ssv"),
    ]  # fmt: skip
    system.connections = [
        Connection(start_element=a, start_connector=ca, end_element=b, end_connector=cb)
        for a, ca, b, cb in links
    ]
    period = scenario_period(scenario)
    system.annotations.add_annotation(oms_step_size_annotation(period))
    with OrderedSSD(path, "w") as ssd:
        ssd.name, ssd.version = scenario.name, "1.0"
        ssd.system = system
        experiment = DefaultExperiment()
        experiment.start_time, experiment.stop_time = 0.0, scenario.simulation.stop_time
        experiment.annotations.add_annotation(step_size_annotation(period))
        ssd.default_experiment = experiment
        ssd.units = units


def export_ssp(scenario: Scenario, output: Path) -> Path:
    """Write the scenario's closed loop as the SSP 1.0 archive `output` (``write_archive``)."""
    plant_fmu = plant_fmu_file(scenario)
    model = scenario.plant.builtin_model
    plant_source = f"resources/{model}.fmu" if model is not None else f"resources/{plant_fmu.name}"
    kind = fmu_kind(scenario)
    controller_entry = f"resources/{kind.identifier}.fmu"
    with tempfile.TemporaryDirectory(prefix="fmu-ctrl-ssp-") as tmp:
        folder = Path(tmp)
        write_ssd(scenario, folder / "SystemStructure.ssd", plant_source, plant_fmu)
        plant_values = plant_parameter_values(scenario, plant_fmu)
        write_parameter_set(folder / "plant.ssv", PLANT, plant_values)
        write_parameter_set(folder / "controller.ssv", CONTROLLER,
                            parameter_values(scenario, kind))  # fmt: skip
        controller_fmu = export_controller(scenario, folder / f"{kind.identifier}.fmu", kind)
        entries = {
            "SystemStructure.ssd": folder / "SystemStructure.ssd",
            plant_source: plant_fmu,
            controller_entry: controller_fmu,
            "resources/plant.ssv": folder / "plant.ssv",
            "resources/controller.ssv": folder / "controller.ssv",
        }
        return write_archive(output, entries)


def plant_parameter_values(scenario: Scenario, plant_fmu: Path) -> list[tuple[str, str, object]]:
    """Return (name, FMI type, value) of the scenario's plant parameters, typed as the FMU says."""
    types = {v.name: v.type for v in read_interface(plant_fmu).variables}
    return [
        (k, types.get(k, "Real"), float(v) if types.get(k, "Real") == "Real" else int(v))
        for k, v in scenario.plant.parameters.items()
    ]
