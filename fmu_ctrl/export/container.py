"""Export the scenario's closed loop as one FMU (``Loop.fmu``): an FMPy container FMU.

The container (``fmpy.container_fmu``, whose prebuilt binary FMPy ships for
linux64, win64 and darwin) holds the plant FMU and the controller FMU of
:mod:`fmu_ctrl.export.controller_fmu` and steps them as one FMI 2.0
co-simulation FMU, so the loop runs in any FMI importer.  FMPy has no
high-level call for it: the :class:`~fmpy.container_fmu.config.Configuration`
is built here by hand (``create_container_fmu(configuration, unzipdir,
filename)``, FMPy 0.3.32).  What the container does, read from its source:

* every ``doStep`` of the container is a whole number of fixed steps of
  ``fixedInternalStepSize`` (here the controller's period, also the
  ``DefaultExperiment`` step size); each fixed step steps every component,
  then copies each connection's value (sequentially: ``parallelDoStep``
  false), so the controller's command reaches the plant one period later:
  ``simulation.one_sample_delay: true`` of ``fmu-ctrl simulate``;
* the connections carry no scale: the mapping's scales are the controller
  FMU's parameters (``q_scale``, ``qd_scale``, ``u_scale``);
* the container's own variables map onto its components' (``time`` is value
  reference 0): every controller parameter as ``controller.<name>`` and the
  scenario's plant parameters as ``plant.<name>``, with the scenario's values as
  start values (the container sets them when it instantiates the components),
  the plant's mapped outputs and every controller output as outputs.

The components are FMI 2.0 FMUs; the container's connections are written as
``Float64`` (the type names its configuration reader knows).
"""

from __future__ import annotations

import hashlib
import shutil
import tempfile
import uuid
from pathlib import Path

from attrs import evolve
from fmpy import read_model_description
from fmpy.container_fmu.cli import create_container_fmu
from fmpy.container_fmu.config import Component, Configuration, Connection
from fmpy.model_description import (
    CoSimulation,
    DefaultExperiment,
    ModelDescription,
    ModelVariable,
    Unknown,
)

from fmu_ctrl.builtin.codegen import xml_number
from fmu_ctrl.export.controller_fmu import export_controller, write_archive
from fmu_ctrl.export.controller_variables import parameter_values, scenario_period
from fmu_ctrl.export.ssp import CONTROLLER, PLANT, plant_fmu_file, plant_parameter_values, signals
from fmu_ctrl.export.switching_fmu import fmu_kind
from fmu_ctrl.scenario.scenario import Scenario

#: The container's type of a component variable's FMI 2.0 type.
_CONTAINER_TYPES = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean"}


def _start_text(kind: str, value: object) -> str:
    """Return a start value as the container's configuration parses it."""
    if kind == "Boolean":
        return "true" if value else "false"
    return str(int(value)) if kind == "Integer" else xml_number(float(value))


def _parameter(component: Component, name: str, kind: str, value: object) -> ModelVariable:
    """Return the container parameter ``<component>.<name>`` starting at `value`."""
    return ModelVariable(name=f"{component.name}.{name}", type=kind, causality="parameter",
                         variability="fixed", initial="exact", start=_start_text(kind, value),
                         canHandleMultipleSetPerTimeInstant=False)  # fmt: skip


def _output(component: Component, inner: ModelVariable) -> ModelVariable:
    """Return the container output ``<component>.<name>`` of a component's variable."""
    return ModelVariable(name=f"{component.name}.{inner.name}", type=inner.type,
                         causality="output", variability="discrete", initial="calculated",
                         description=inner.description,
                         canHandleMultipleSetPerTimeInstant=False)  # fmt: skip


def _mappings(
    scenario: Scenario, plant: Component, controller: Component
) -> dict[ModelVariable, list[tuple[Component, ModelVariable]]]:
    """Return the container's variables (in value-reference order from 1), each with its target."""
    variables = {c.name: {v.name: v for v in c.modelDescription.modelVariables}
                 for c in (plant, controller)}  # fmt: skip
    mapping = {}
    for name, kind, value in plant_parameter_values(scenario, plant.filename):
        mapping[_parameter(plant, name, kind, value)] = [(plant, variables[PLANT][name])]
    for name, kind, value in parameter_values(scenario, fmu_kind(scenario)):
        inner = variables[CONTROLLER][name]
        mapping[_parameter(controller, name, kind, value)] = [(controller, inner)]
    for _, name, _, _ in (link for link in signals(scenario) if link[0] == PLANT):
        mapping[_output(plant, variables[PLANT][name])] = [(plant, variables[PLANT][name])]
    for inner in controller.modelDescription.modelVariables:
        if inner.causality == "output":
            mapping[_output(controller, inner)] = [(controller, inner)]
    return mapping


def _connections(scenario: Scenario, components: dict[str, Component]) -> list[Connection]:
    """Return the loop's connections, each end typed as the container's reader names it."""
    variables = {name: {v.name: v for v in c.modelDescription.modelVariables}
                 for name, c in components.items()}  # fmt: skip

    def end(element: str, name: str) -> list[ModelVariable]:
        inner = variables[element][name]
        return [evolve(inner, type=_CONTAINER_TYPES[inner.type])]

    return [
        Connection(components[a], end(a, ca), components[b], end(b, cb))
        for a, ca, b, cb in signals(scenario)
    ]


def _description(scenario: Scenario, token: str, mapping: dict) -> ModelDescription:
    """Return the container's FMI 2.0 model description: ``time``, then the mapped variables."""
    period = scenario_period(scenario)
    time = ModelVariable(name="time", type="Real", causality="independent",
                         variability="continuous",
                         canHandleMultipleSetPerTimeInstant=False)  # fmt: skip
    variables = [time, *mapping]
    outputs = [v for v in variables if v.causality == "output"]
    return ModelDescription(
        fmiVersion="2.0", modelName=f"{scenario.name}_loop", instantiationToken=token,
        description=f"closed loop of scenario {scenario.name!r}: plant and controller FMUs in "
        "an FMPy container, stepped at the controller's period, one-sample delay",
        generationTool="fmu-ctrl export-container (fmu_ctrl/export/container.py)",
        variableNamingConvention="structured",
        defaultExperiment=DefaultExperiment(startTime="0",
                                            stopTime=xml_number(scenario.simulation.stop_time),
                                            stepSize=xml_number(period)),
        coSimulation=CoSimulation(modelIdentifier="container_fmu", fixedInternalStepSize=period),
        modelVariables=variables,
        outputs=[Unknown(variable=v, dependencies=[]) for v in outputs],  # the loop has no inputs
        initialUnknowns=[Unknown(variable=v) for v in outputs],  # on every parameter: none given
    )  # fmt: skip


def _token(components: list[Component], mapping: dict) -> str:
    """Return a GUID that hashes the components' GUIDs and the container's variables."""
    text = "\n".join([*(c.modelDescription.guid for c in components),
                      *(f"{v.name}={v.start}" for v in mapping)])  # fmt: skip
    return "{" + str(uuid.UUID(hashlib.sha256(text.encode()).hexdigest()[:32], version=4)) + "}"


def export_container(scenario: Scenario, output: Path) -> Path:
    """Write the scenario's closed loop (plant and controller FMUs) as the container FMU `output`.

    Written as the other exports are (``write_archive``), `output` returned.

    Raises
    ------
    InputError
        If the plant measures no velocities (the controller FMU takes q and qd).
    BuildError
        If the controller FMU cannot be compiled.
    """
    signals(scenario)  # refuse a plant without velocities before anything is built
    with tempfile.TemporaryDirectory(prefix="fmu-ctrl-container-") as tmp:
        folder = Path(tmp)
        # The container unpacks each component into resources/<file stem>: fixed names.
        plant_file = Path(shutil.copyfile(plant_fmu_file(scenario), folder / f"{PLANT}.fmu"))
        controller_file = export_controller(scenario, folder / f"{CONTROLLER}.fmu",
                                            fmu_kind(scenario))  # fmt: skip
        components = {
            name: Component(name, path, read_model_description(str(path)))
            for name, path in ((PLANT, plant_file), (CONTROLLER, controller_file))
        }
        mapping = _mappings(scenario, components[PLANT], components[CONTROLLER])
        token = _token(list(components.values()), mapping)
        configuration = Configuration(
            parallelDoStep=False, modelDescription=_description(scenario, token, mapping),
            components=list(components.values()), connections=_connections(scenario, components),
            variableMappings=mapping,
        )  # fmt: skip
        unzipped = folder / "container"
        unzipped.mkdir()
        create_container_fmu(configuration, unzipped, folder / "unused.fmu")
        # Zipped again, deterministically (make_archive stamps the time), by the safe writer.
        files = (p for p in unzipped.rglob("*") if p.is_file())
        entries = {p.relative_to(unzipped).as_posix(): p for p in files}
        return write_archive(output, entries)
