"""What a run keeps of its plant FMU: plain data, resolved once, no fmpy.

:func:`fmu_ctrl.fmu.preflight.resolve_fmu` fills an :class:`FmuIdentity` when it
reads the model description; it travels with the result (across the isolation
pipe as JSON, :meth:`FmuIdentity.plain` and :meth:`FmuIdentity.from_plain`) and
carries what the outputs need: the FMI interfaces the FMU offers (so the
interface a run drives is known even when its child died before it said) and
the declared unit of each input and which inputs are torques by their unit's
BaseUnit (the figures' command unit, :meth:`FmuIdentity.command_unit`).
Nothing after the run opens the FMU again.
"""

from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, fields, replace
from typing import Any

from fmu_ctrl.exceptions import FmuError
from fmu_ctrl.fmu.units import command_unit_label
from fmu_ctrl.scenario.scenario import CO_SIMULATION, MODEL_EXCHANGE, Signal


@dataclass(frozen=True)
class FmuIdentity:
    """What identifies the plant a run used, and what its outputs need of it.

    Attributes
    ----------
    path, model_name, guid, sha256 : str
        The FMU file, its model description's name and GUID, its content hash.
    interface : str
        The FMI interface the plant drove; ``""`` until a plant is opened.
    fmi_version : str
        The model description's fmiVersion (``"2.0"``, ``"3.0"``); ``""`` when not known
        (a child that died before it said).
    offered : tuple of str
        The interfaces the FMU offers (``"model_exchange"``, ``"co_simulation"``).
    input_units : tuple of (str, str)
        (name, declared unit) of each input variable (``""``: no unit declared).
    torque_inputs : tuple of str
        The input variables whose declared unit is a torque by its BaseUnit (with a factor).
    """

    path: str
    model_name: str
    guid: str
    sha256: str
    interface: str = ""
    fmi_version: str = ""
    offered: tuple[str, ...] = ()
    input_units: tuple[tuple[str, str], ...] = ()
    torque_inputs: tuple[str, ...] = ()

    def interface_for(self, mode: str, wanted: str | None) -> str:
        """Return the interface a run of `mode` drives (the recorded one once a plant opened).

        Raises
        ------
        FmuError
            When the FMU does not offer the one asked for or the mode needs.
        """
        return self.interface or chosen_interface(self.offered, wanted, mode, self.path)

    def unit_of(self, name: str) -> str:
        """Return the declared unit of the input variable `name` (``""`` when none)."""
        return dict(self.input_units).get(name, "")

    def command_unit(self, inputs: Sequence[Signal]) -> str:
        """Return the unit of u the mapping `inputs` gives it, for axis labels.

        A torque input's mapping makes u a joint torque in N.m, whatever else the
        scale does at the FMU (kN.m, a motor torque behind a gear N: 1/N); any other
        input counts in its declared unit times the scale
        (:func:`fmu_ctrl.fmu.units.command_unit_label`).
        """
        torque = [s.name in self.torque_inputs for s in inputs]
        units = ["N.m" if t else self.unit_of(s.name) for s, t in zip(inputs, torque, strict=True)]
        scales = [1.0 if t else s.scale for s, t in zip(inputs, torque, strict=True)]
        return command_unit_label(units, scales)

    def with_interface(self, interface: str) -> "FmuIdentity":
        """Return the identity of a plant that drives `interface`."""
        return replace(self, interface=interface)

    def plain(self) -> dict[str, Any]:
        """Return the identity as JSON values (lists for tuples)."""
        return asdict(self)

    @classmethod
    def from_plain(cls, data: Any) -> "FmuIdentity":
        """Return the identity :meth:`plain` made, every field's type checked.

        Raises
        ------
        ValueError
            When `data` is not such a dict.
        """
        names = [f.name for f in fields(cls)]
        if not isinstance(data, dict) or set(data) != set(names):
            raise ValueError("not an FMU identity")
        strings = [data[n] for n in names[:6]]  # path .. fmi_version
        offered, units, torques = data["offered"], data["input_units"], data["torque_inputs"]
        if not (all(isinstance(v, str) for v in strings) and _strings(offered)):
            raise ValueError("an FMU identity whose fields have the wrong type")
        if not (isinstance(units, list) and all(_strings(u) and len(u) == 2 for u in units)):
            raise ValueError("an FMU identity whose input units have the wrong type")
        if not _strings(torques):
            raise ValueError("an FMU identity whose torque inputs have the wrong type")
        pairs = tuple((u[0], u[1]) for u in units)
        return cls(*strings, tuple(offered), pairs, tuple(torques))


def _strings(value: Any) -> bool:
    return isinstance(value, list | tuple) and all(isinstance(v, str) for v in value)


def chosen_interface(offered: Sequence[str], wanted: str | None, mode: str, path: str) -> str:
    """Return the FMI interface to use: the requested one, else the mode's natural one.

    Continuous mode integrates the FMU's states with the controller's, so it
    needs model exchange; sampled mode takes model exchange when the FMU has it,
    else co-simulation.

    Raises
    ------
    FmuError
        Naming the FMU file `path` and what it offers.
    """
    if wanted is None:
        natural = mode == "continuous" or MODEL_EXCHANGE in offered
        wanted = MODEL_EXCHANGE if natural else CO_SIMULATION
    if wanted not in offered:
        raise FmuError(
            f"{path}: has no {wanted} interface (offers: {', '.join(offered) or 'none'})"
        )
    if mode == "continuous" and wanted != MODEL_EXCHANGE:
        raise FmuError(f"{path}: continuous mode needs the model_exchange interface")
    return wanted


def offered_interfaces(has: Mapping[str, object]) -> tuple[str, ...]:
    """Return the interfaces whose element a model description has (not None), in FMI's order."""
    return tuple(name for name in (MODEL_EXCHANGE, CO_SIMULATION) if has.get(name) is not None)
