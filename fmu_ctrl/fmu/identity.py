"""What a run keeps of its plant FMU: plain data, resolved once, no fmpy.

:func:`fmu_ctrl.fmu.preflight.resolve_fmu` fills an :class:`FmuIdentity` when it
reads the model description; it travels with the result (across the isolation
pipe as JSON, :meth:`FmuIdentity.plain` and :meth:`FmuIdentity.from_plain`) and
carries what the outputs need: the FMI interfaces the FMU offers (so the
interface a run drives is known even when its child died before it said) and
the declared unit of each input (the figures' command unit).  Nothing after the
run opens the FMU again.
"""

from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, fields, replace
from typing import Any

from fmu_ctrl.exceptions import FmuError
from fmu_ctrl.scenario.scenario import CO_SIMULATION, MODEL_EXCHANGE


@dataclass(frozen=True)
class FmuIdentity:
    """What identifies the plant a run used, and what its outputs need of it.

    Attributes
    ----------
    path, model_name, guid, sha256 : str
        The FMU file, its model description's name and GUID, its content hash.
    interface : str
        The FMI interface the plant drove; ``""`` until a plant is opened.
    offered : tuple of str
        The interfaces the FMU offers (``"model_exchange"``, ``"co_simulation"``).
    input_units : tuple of (str, str)
        (name, declared unit) of each input variable (``""``: no unit declared).
    """

    path: str
    model_name: str
    guid: str
    sha256: str
    interface: str = ""
    offered: tuple[str, ...] = ()
    input_units: tuple[tuple[str, str], ...] = ()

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
        strings = [data[n] for n in names[:5]]
        offered, units = data["offered"], data["input_units"]
        if not (all(isinstance(v, str) for v in strings) and _strings(offered)):
            raise ValueError("an FMU identity whose fields have the wrong type")
        if not (isinstance(units, list) and all(_strings(u) and len(u) == 2 for u in units)):
            raise ValueError("an FMU identity whose input units have the wrong type")
        return cls(*strings, tuple(offered), tuple((u[0], u[1]) for u in units))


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
