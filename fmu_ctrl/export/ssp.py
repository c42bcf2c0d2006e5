"""Export the scenario's closed loop as an SSP 1.0 archive (``loop.ssp``).

The archive holds ``SystemStructure.ssd`` (one system: the plant FMU, the
controller FMU of :mod:`fmu_ctrl.export.controller_fmu`, their connections), the two
FMUs and two parameter sets in ``resources/``.  The XML is written with
``pyssp-standard`` (the SSP library of PyPI, which also ships the SSP 1.0
XSDs the tests validate against):

* connections carry the mapping's scale factors as ``ssc:LinearTransformation``
  (SSP 1.0 section 5.3.4; a unit scale writes none), in the direction the
  master applies them: measured value = FMU output * scale, FMU input = u * scale;
* ``resources/plant.ssv`` sets the scenario's plant parameters (kappa expanded;
  each with the FMI type the plant FMU declares),
  ``resources/controller.ssv`` every controller parameter (gains, RBF,
  Nussbaum function, reference, period);
* SSP 1.0 has no element for a master's step size: it is written as the OSP
  annotation ``osp:FixedStepAlgorithm baseStepSize`` of ``DefaultExperiment``
  (read by libcosim), and libcosimpy's ``from_ssp_file(path, step_size_ns)``
  can set it too (docs/fmi-component.md).

pyssp-standard 0.9.1 drops a connection's transformation when it writes and
writes ``unit="None"``-less Real parameters badly; the two small shims below
fill those gaps rather than hand-writing the XML.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

from lxml import etree
from pyssp_standard import SSD, SSV, Annotation, Connection, Transformation
from pyssp_standard.common_content_ssc import TypeReal
from pyssp_standard.ssd import Component, Connector, DefaultExperiment, ParameterBinding, System

from fmu_ctrl.builtin.build import builtin_plant_fmu, write_zip
from fmu_ctrl.controllers.reference import TableReference
from fmu_ctrl.exceptions import InputError
from fmu_ctrl.export.controller_fmu import export_controller, scenario_period
from fmu_ctrl.export.controller_fmu import variables as controller_variables
from fmu_ctrl.export.switching_fmu import fmu_kind
from fmu_ctrl.files import replace_file
from fmu_ctrl.fmu.preflight import read_interface
from fmu_ctrl.scenario.scenario import Scenario

OSP_NAMESPACE = "http://opensimulationplatform.com/SSP/OSPAnnotations"
FMU_TYPE = "application/x-fmu-sharedlibrary"
PLANT, CONTROLLER = "plant", "controller"


class ScaledConnection(Connection):
    """A connection that writes its linear transformation (pyssp-standard 0.9.1 does not)."""

    def __init__(self, factor: float, **ends: str) -> None:
        super().__init__(**ends)
        self.factor = float(factor)

    def as_element(self) -> etree._Element:
        """Return the ``ssd:Connection`` element, with ``ssc:LinearTransformation`` if scaled."""
        element = super().as_element()
        if self.factor != 1.0:
            attributes = {"factor": repr(self.factor), "offset": "0.0"}
            element.append(Transformation("LinearTransformation", attributes).element())
        return element


def plant_fmu_file(scenario: Scenario) -> Path:
    """Return the plant FMU of the scenario (the built-in one is built if needed)."""
    model = scenario.plant.builtin_model
    return builtin_plant_fmu(model) if model is not None else Path(scenario.plant.fmu)


def signals(scenario: Scenario) -> list[tuple[str, str, str, str, float]]:
    """Return the loop's connections: (from element, connector, to element, connector, factor).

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
            f"{scenario.source}: plant.velocities: export-ssp needs measured velocities "
            "(the controller FMU has no velocity estimator)"
        )
    links = []
    for i, (position, velocity, command) in enumerate(
        zip(plant.positions, plant.velocities, plant.inputs, strict=True), 1
    ):
        links.append((PLANT, position.name, CONTROLLER, f"q[{i}]", position.scale))
        links.append((PLANT, velocity.name, CONTROLLER, f"qd[{i}]", velocity.scale))
        links.append((CONTROLLER, f"u[{i}]", PLANT, command.name, command.scale))
    return links


def component(name: str, source: str, connectors: list[tuple[str, str]], ssv: str) -> Component:
    """Return an FMU component with its connectors (name, kind) and its parameter set."""
    element = Component()
    element.name, element.source, element.component_type = name, source, FMU_TYPE
    element.connectors = [
        Connector(name=n, kind=kind, type_=TypeReal(None)) for n, kind in connectors
    ]
    element.parameter_bindings = [ParameterBinding(source=ssv)]
    return element


def write_parameter_set(path: Path, name: str, values: list[tuple[str, str, object]]) -> None:
    """Write an ``.ssv`` of (name, FMI type, value) with pyssp-standard."""
    with SSV(path, "w", name=name) as ssv:
        for parameter, kind, value in values:
            text = ("true" if value else "false") if kind == "Boolean" else value
            ssv.add_parameter(parameter, kind, value=text)
        for parameter in ssv.parameters:  # pyssp-standard writes unit=None otherwise
            typed = parameter["type_value"]
            typed.parameter = {k: v for k, v in typed.parameter.items() if v is not None}


def step_size_annotation(period: float) -> Annotation:
    """Return the OSP annotation that gives libcosim the fixed step (SSP 1.0 has none)."""
    annotation = etree.Element(
        etree.QName(Annotation.namespaces["ssc"], "Annotation"),
        type="com.opensimulationplatform",
        nsmap={"osp": OSP_NAMESPACE},
    )
    algorithm = etree.SubElement(annotation, etree.QName(OSP_NAMESPACE, "Algorithm"))
    etree.SubElement(
        algorithm, etree.QName(OSP_NAMESPACE, "FixedStepAlgorithm"), baseStepSize=repr(period)
    )
    return Annotation(annotation)


def write_ssd(scenario: Scenario, path: Path, plant_source: str) -> None:
    """Write ``SystemStructure.ssd`` of the loop with pyssp-standard."""
    links = signals(scenario)
    plant_connectors = [(c, "output") for a, c, _, _, _ in links if a == PLANT]
    plant_connectors += [(c, "input") for _, _, b, c, _ in links if b == PLANT]
    controller_connectors = [(c, "input") for _, _, b, c, _ in links if b == CONTROLLER]
    controller_connectors += [(c, "output") for a, c, _, _, _ in links if a == CONTROLLER]
    system = System(name=scenario.name)
    system.elements = [
        component(PLANT, plant_source, plant_connectors, "resources/plant.ssv"),
        component(CONTROLLER, f"resources/{fmu_kind(scenario).identifier}.fmu",
                  controller_connectors, "resources/controller.ssv"),
    ]  # fmt: skip
    system.connections = [
        ScaledConnection(factor, start_element=a, start_connector=ca, end_element=b,
                         end_connector=cb)
        for a, ca, b, cb, factor in links
    ]  # fmt: skip
    with SSD(path, "w") as ssd:
        ssd.name, ssd.version = scenario.name, "1.0"
        ssd.system = system
        experiment = DefaultExperiment()
        experiment.start_time, experiment.stop_time = 0.0, scenario.simulation.stop_time
        experiment.annotations.add_annotation(step_size_annotation(scenario_period(scenario)))
        ssd.default_experiment = experiment


def export_ssp(scenario: Scenario, output: Path) -> Path:
    """Write the scenario's closed loop as an SSP 1.0 archive.

    Parameters
    ----------
    scenario : Scenario
    output : pathlib.Path
        The ``.ssp`` file to write; parent directories are created.

    Returns
    -------
    pathlib.Path
        `output`.
    """
    output = Path(output)
    plant_fmu = plant_fmu_file(scenario)
    model = scenario.plant.builtin_model
    plant_source = f"resources/{model}.fmu" if model is not None else f"resources/{plant_fmu.name}"
    kind = fmu_kind(scenario)
    controller_entry = f"resources/{kind.identifier}.fmu"
    with tempfile.TemporaryDirectory(prefix="fmu-ctrl-ssp-") as tmp:
        folder = Path(tmp)
        write_ssd(scenario, folder / "SystemStructure.ssd", plant_source)
        types = {v.name: v.type for v in read_interface(plant_fmu).variables}
        plant_values = [
            (k, types.get(k, "Real"), float(v) if types.get(k, "Real") == "Real" else int(v))
            for k, v in scenario.plant.parameters.items()
        ]
        write_parameter_set(folder / "plant.ssv", PLANT, plant_values)
        controller_values = [
            (v.name, v.type, v.start if v.type != "Integer" else int(v.start))
            for v in controller_variables(scenario, kind)
            if v.causality == "parameter"
        ]
        write_parameter_set(folder / "controller.ssv", CONTROLLER, controller_values)
        controller_fmu = export_controller(scenario, folder / f"{kind.identifier}.fmu", kind)
        entries = {
            "SystemStructure.ssd": folder / "SystemStructure.ssd",
            plant_source: plant_fmu,
            controller_entry: controller_fmu,
            "resources/plant.ssv": folder / "plant.ssv",
            "resources/controller.ssv": folder / "controller.ssv",
        }
        output.parent.mkdir(parents=True, exist_ok=True)
        replace_file(output, lambda handle: write_zip(handle, entries))
    return output
