"""Low-level test access to one instance of a built-in plant FMU (ME or CS).

Used by the Co-Simulation and three-link tests.  The instance records what
the FMU logs and every allocation it makes through the callbacks.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from ctypes import byref, c_double, c_int, c_uint, c_void_p
from pathlib import Path

import numpy as np
from fmpy import calloc, free
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Model,
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2CoSimulation,
    fmi2Discard,
    fmi2Error,
    fmi2False,
    fmi2ModelExchange,
)


def vr_array(*vrs: int):
    """A ctypes array of value references."""
    return (c_uint * len(vrs))(*vrs)


class Instance:
    """One FMU instance of either interface, with recorded log and allocations.

    Parameters
    ----------
    unzip_dir : pathlib.Path
        Folder the FMU was extracted to.
    md : fmpy.model_description.ModelDescription
        Its model description.
    kind : int
        ``fmi2ModelExchange`` or ``fmi2CoSimulation``.
    """

    def __init__(self, unzip_dir: Path, md, kind: int = fmi2ModelExchange) -> None:
        self.md = md
        self.kind = kind
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.n_states = len(md.derivatives)
        self.log: list[tuple[int, str, str]] = []
        self.live_blocks: set[int] = set()
        self.n_allocations = 0
        cls = FMU2Slave if kind == fmi2CoSimulation else FMU2Model
        self.fmu = cls(
            guid=md.guid,
            unzipDirectory=str(unzip_dir),
            modelIdentifier=md.modelExchange.modelIdentifier,
            instanceName="arm",
        )
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = fmi2CallbackLoggerTYPE(self._logger)
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(self._allocate)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(self._free)
        self.uri = (unzip_dir / "resources").as_uri().encode()

    def _logger(self, env, name, status, category, message) -> None:
        self.log.append((status, category.decode(), message.decode()))

    def _allocate(self, n: int, size: int) -> int:
        block = calloc(n, size)
        self.n_allocations += 1
        self.live_blocks.add(block)
        return block

    def _free(self, block: int | None) -> None:
        if block:
            self.live_blocks.remove(block)
            free(block)

    def instantiate(
        self, kind: int | None = None, guid: bytes | None = None, name: bytes | None = b"arm"
    ):
        """Call fmi2Instantiate and keep the component (None when it refuses).

        `kind` defaults to the instance's interface and `guid` to the model
        description's; both, and `name`, can be set wrong on purpose.
        """
        kind = self.kind if kind is None else kind
        guid = self.md.guid.encode() if guid is None else guid
        self.fmu.component = self.fmu.fmi2Instantiate(
            name, kind, guid, self.uri, byref(self.callbacks), fmi2False, fmi2False
        )
        return self.fmu.component

    def status(self, fname: str, *args) -> int:
        """Call fmi2<fname>(component, *args) and return its status."""
        try:
            return getattr(self.fmu, fname)(self.fmu.component, *args)
        except FMICallException as exc:
            return exc.status

    def raw(self, fname: str, *argtypes) -> Callable[..., int]:
        """The exported function `fname` bound to the component, called without fmpy's checks.

        For calls fmpy's class for this interface does not wrap (an ME function
        on a CS instance, say); `argtypes` are those after the component.
        """
        function = getattr(self.fmu.dll, fname)
        function.argtypes = [c_void_p, *argtypes]
        function.restype = c_int
        return lambda *args: function(self.fmu.component, *args)

    def errors(self) -> list[str]:
        """Messages logged with status fmi2Error."""
        return [m for s, _, m in self.log if s == fmi2Error]

    def discards(self) -> list[str]:
        """Messages logged with status fmi2Discard."""
        return [m for s, c, m in self.log if s == fmi2Discard and c == "logStatusDiscard"]

    def set(self, values: dict[str, float]) -> None:
        """Set real variables by name."""
        self.fmu.setReal([self.vr[n] for n in values], [float(v) for v in values.values()])

    def get(self, names: Iterable[str]) -> np.ndarray:
        """Get real variables by name."""
        return np.array(self.fmu.getReal([self.vr[n] for n in names]))

    def start(self, params: dict[str, float] | None = None) -> None:
        """Instantiate, set parameters, initialise; ME also enters continuous-time mode."""
        assert self.instantiate() is not None
        self.set(params or {})
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        if self.kind == fmi2ModelExchange:
            self.fmu.enterContinuousTimeMode()

    # Model Exchange

    def set_states(self, x) -> None:
        """fmi2SetContinuousStates."""
        self.fmu.setContinuousStates((c_double * self.n_states)(*x), self.n_states)

    def states(self) -> np.ndarray:
        """fmi2GetContinuousStates."""
        x = (c_double * self.n_states)()
        self.fmu.getContinuousStates(x, self.n_states)
        return np.array(x)

    def derivatives(self) -> np.ndarray:
        """fmi2GetDerivatives."""
        dx = (c_double * self.n_states)()
        self.fmu.getDerivatives(dx, self.n_states)
        return np.array(dx)

    def rhs(self) -> Callable[[float, np.ndarray], np.ndarray]:
        """The state derivative as a function f(t, x) for an ODE solver (inputs as set)."""

        def f(t: float, x: np.ndarray) -> np.ndarray:
            self.set_states(x)
            return self.derivatives()

        return f

    # Co-Simulation

    def do_step(self, t: float, h: float) -> int:
        """fmi2DoStep(t, h) and its status."""
        return self.status("fmi2DoStep", t, h, 1)

    def close(self) -> None:
        """Free the instance (if any)."""
        if self.fmu.component is not None:
            self.fmu.fmi2FreeInstance(self.fmu.component)
            self.fmu.component = None
