"""How a plant FMU's variables are mapped: the scenario's names to value references, once.

:class:`PlantMapping` is the part of :class:`fmu_ctrl.fmu.plant_base.PlantFMU` that
checks the scenario's mapping against the model description before anything is
instantiated (counts, names, causalities, parameter types) and allocates the
buffers the hot path reads and writes.
"""

from collections.abc import Sequence
from ctypes import c_double
from pathlib import Path
from typing import Any

from fmpy.fmi2 import fmi2ValueReference

from fmu_ctrl.exceptions import FmuError
from fmu_ctrl.fmu.fmi_log import value_count
from fmu_ctrl.fmu.preflight import fmi2_type, positions_settled_by_units, variable_by_name
from fmu_ctrl.scenario.scenario import PlantConfig, Signal

MEASURED_CAUSALITIES = ("output", "local")
#: What ``output.plant_variables`` may record: anything fmi2GetReal (fmi3GetFloat64) reads after
#: initialization.
RECORDED_CAUSALITIES = ("output", "local", "parameter", "calculatedParameter", "input")


class PlantMapping:
    """The mapped variables of a plant: value references, scales and buffers.

    Set by :meth:`_map_variables` from the FMU's model description (``description``,
    ``path``, ``joints`` and ``fmi3`` are set by the plant before).
    """

    description: Any
    path: Path
    joints: int
    fmi3: bool

    def _map_variables(self, config: PlantConfig) -> None:
        """Resolve every mapped name to a value reference and a scale, once."""
        n = self.joints
        for role, signals in (("inputs", config.inputs), ("positions", config.positions)):
            if len(signals) != n:
                raise FmuError(
                    f"{self.path}: {len(signals)} {role} mapped, the controller has {n} joints"
                )
        if config.velocities and len(config.velocities) != n:
            count = len(config.velocities)
            raise FmuError(f"{self.path}: {count} velocities mapped, the controller has {n} joints")
        measured = (*config.positions, *config.velocities, *config.torques)
        self.measured_names = tuple(s.name for s in measured)
        self.has_velocities = bool(config.velocities)
        # Joints whose declared unit fixes the scale: no unit-error warnings for them.
        self.positions_settled = positions_settled_by_units(self.description, config.positions)
        # FMI names of what derivatives() returns, so a NaN can be named.
        self.derivative_names = tuple(d.variable.name for d in self.description.derivatives)
        self.has_torques = bool(config.torques)
        # Where the torques sit in the measured outputs: after the positions and velocities.
        first_torque = len(config.positions) + len(config.velocities)
        self._torques = slice(first_torque, first_torque + len(config.torques))
        self._vr_u = self._value_references(config.inputs, ("input",), "plant.inputs")
        fields = [
            f"plant.{key}[{i}]"
            for key in ("positions", "velocities", "torques")
            for i in range(len(getattr(config, key)))
        ]
        self._vr_y = self._value_references(measured, MEASURED_CAUSALITIES, fields)
        self._parameters = self._typed_parameters(config)
        self._u_scale = [s.scale for s in config.inputs]
        self._y_scale = [s.scale for s in measured]
        # Multiplying by 1.0 changes nothing, so unit scales (the usual case) are skipped.
        self._scale_u = any(scale != 1.0 for scale in self._u_scale)
        self._scale_y = any(scale != 1.0 for scale in self._y_scale)
        # ctypes arrays, passed to fmpy as they are: a slice of one is a list of floats.
        self._u = (c_double * n)()
        self._y = (c_double * len(measured))()
        self._n_u, self._n_y = value_count(n), value_count(len(measured))
        self._map_recorded(config.recorded)

    def _map_recorded(self, names: tuple[str, ...]) -> None:
        """Resolve ``output.plant_variables`` to value references and a buffer."""
        signals = [Signal(name) for name in names]
        fields = [f"output.plant_variables[{i}]" for i in range(len(names))]
        self.recorded_names = names
        self._vr_rec = self._value_references(signals, RECORDED_CAUSALITIES, fields)
        self._rec = (c_double * len(names))()
        self._n_rec = value_count(len(names))

    def _typed_parameters(self, config: PlantConfig) -> dict[str, tuple[list[int], list]]:
        """Return the parameter start values grouped by the fmpy setter their type needs.

        FMI 2.0: ``setReal``, ``setInteger``, ``setBoolean``; FMI 3.0: one setter per
        type (``setFloat64``, ``setInt32``, ...).
        """
        groups: dict[str, tuple[list[int], list]] = {}
        kinds = ("Real", "Integer", "Boolean")
        for name, value in config.parameters.items():
            where = f"plant.parameters.{name}"
            v = variable_by_name(self.description, name, ("parameter",), where, self.path, kinds)
            kind = fmi2_type(v)
            if kind != "Real" and value != int(value):
                raise FmuError(f"{self.path}: {where}: {name!r} is {v.type}, got {value:g}")
            converted = {"Real": float, "Integer": int, "Boolean": bool}[kind](value)
            setter = f"set{v.type}" if self.fmi3 else f"set{kind}"
            refs, values = groups.setdefault(setter, ([], []))
            refs.append(v.valueReference)
            values.append(converted)
        return groups

    def _value_references(
        self, signals: Sequence[Signal], causalities: tuple[str, ...], field: str | list[str]
    ) -> Any:
        """Return a ctypes array of the signals' value references, checking each.

        `field` is the scenario field the signals come from (``"plant.inputs"``),
        or one field per signal, so a preflight error names it.
        """
        fields = (
            field if isinstance(field, list) else [f"{field}[{i}]" for i in range(len(signals))]
        )
        if field == "plant.parameters":
            fields = [f"plant.parameters.{s.name}" for s in signals]
        found = [
            variable_by_name(self.description, s.name, causalities, where, self.path)
            for s, where in zip(signals, fields, strict=True)
        ]
        return (fmi2ValueReference * len(found))(*(v.valueReference for v in found))
