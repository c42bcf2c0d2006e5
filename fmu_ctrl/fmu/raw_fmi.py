"""The FMI calls of a sampled step and of a continuous right-hand side, straight to ctypes.

The seam between ``fmu/`` and the compiled loops: this module hands the
loaded library's fmi2 functions (as ctypes functions, or as their addresses
for a loop written in C: :func:`loop_handover`), the instance and the plant's
buffers to :mod:`fmu_ctrl.sim.sampled_compiled`,
:mod:`fmu_ctrl.sim.continuous_compiled` and :mod:`fmu_ctrl.compiled.loop`;
they, and only they, call FMI functions directly.  Everything else goes
through the plant's methods (:mod:`fmu_ctrl.fmu.plant`).

fmpy's ``fmi2GetReal``, ``fmi2SetReal``, ``fmi2DoStep`` (and the model-exchange
calls) methods wrap the ctypes functions of an FMI 2.0 FMU's library in a Python call
that logs and checks the status; on the hot paths of the compiled loops those
wrappers cost as much as the FMU's arithmetic.  fmpy keeps the ctypes functions, argument
types set, in the private dict ``_functions`` of the FMU object (fmpy 0.3.32,
the range pinned in pyproject.toml); this module takes them from there and the
loop checks the returned status itself.  If fmpy moves that attribute,
:func:`raw_calls` raises (and ``tests/sim/test_fast_path.py`` fails) rather than
falling back silently.
"""

import ctypes
from dataclasses import dataclass
from typing import Any

from fmu_ctrl.exceptions import SimulationError
from fmu_ctrl.fmu.plant import CoSimulationPlant, ModelExchangePlant, PlantFMU

#: fmi2Status values up to this one (fmi2Warning) let the run go on.
LAST_GOOD_STATUS = 1
FATAL = 4  # fmi2Fatal
FUNCTIONS = ("fmi2GetReal", "fmi2SetReal", "fmi2DoStep")
#: The calls of a continuous-mode right-hand side (and of the end of an integrator step).
MODEL_EXCHANGE_FUNCTIONS = (
    "fmi2SetTime",
    "fmi2SetContinuousStates",
    "fmi2GetReal",
    "fmi2SetReal",
    "fmi2GetDerivatives",
    "fmi2CompletedIntegratorStep",
)


@dataclass(frozen=True)
class PlantBuffers:
    """The instance and the input and output buffers a plant made once.

    Attributes
    ----------
    component : c_void_p
        The instance.
    vr_y, n_y, y : ctypes
        Value references, count and buffer of the measured outputs.
    vr_u, n_u, u : ctypes
        Value references, count and buffer of the inputs.
    """

    component: Any
    vr_y: Any
    n_y: Any
    y: Any
    vr_u: Any
    n_u: Any
    u: Any


def plant_buffers(plant: PlantFMU) -> dict[str, Any]:
    """Return the fields of :class:`PlantBuffers` of an open plant, by name."""
    return {
        "component": plant._c, "vr_y": plant._vr_y, "n_y": plant._n_y, "y": plant._y,
        "vr_u": plant._vr_u, "n_u": plant._n_u, "u": plant._u,
    }  # fmt: skip


@dataclass(frozen=True)
class RawCalls(PlantBuffers):
    """The ctypes functions and the buffers (made once by the plant) of one sampled step.

    Attributes
    ----------
    get_real, set_real, do_step : ctypes function
        ``fmi2GetReal``, ``fmi2SetReal``, ``fmi2DoStep`` of the FMU's library.
    """

    get_real: Any = None
    set_real: Any = None
    do_step: Any = None


def raw_calls(plant: CoSimulationPlant) -> RawCalls:
    """Return the raw calls and buffers of an open co-simulation plant.

    Raises
    ------
    SimulationError
        If the installed fmpy keeps its ctypes functions elsewhere.
    """
    get_real, set_real, do_step = ctypes_functions(plant, FUNCTIONS)
    return RawCalls(get_real=get_real, set_real=set_real, do_step=do_step, **plant_buffers(plant))


@dataclass(frozen=True)
class LoopHandover(PlantBuffers):
    """What a loop written in C needs of an open FMI 2.0 plant.

    Attributes
    ----------
    get_real, set_real : int
        Addresses of ``fmi2GetReal`` and ``fmi2SetReal`` in the FMU's loaded library (valid
        while the plant is open).
    do_step : int
        Co-simulation: the address of ``fmi2DoStep`` (else 0).
    set_time, set_states, get_derivatives, completed_step : int
        Model exchange: the addresses of ``fmi2SetTime``, ``fmi2SetContinuousStates``,
        ``fmi2GetDerivatives`` and ``fmi2CompletedIntegratorStep`` (else 0).
    torques : int or None
        Where the torques start in the output buffer (None: no torques mapped).
    """

    get_real: int = 0
    set_real: int = 0
    do_step: int = 0
    set_time: int = 0
    set_states: int = 0
    get_derivatives: int = 0
    completed_step: int = 0
    torques: int | None = None


#: The :class:`LoopHandover` fields each interface fills, with the fmi2 function each holds.
HANDOVER_FUNCTIONS: dict[type, dict[str, str]] = {
    CoSimulationPlant: {"get_real": "fmi2GetReal", "set_real": "fmi2SetReal",
                        "do_step": "fmi2DoStep"},
    ModelExchangePlant: {"get_real": "fmi2GetReal", "set_real": "fmi2SetReal",
                         "set_time": "fmi2SetTime", "set_states": "fmi2SetContinuousStates",
                         "get_derivatives": "fmi2GetDerivatives",
                         "completed_step": "fmi2CompletedIntegratorStep"},
}  # fmt: skip


def loop_handover(plant: CoSimulationPlant | ModelExchangePlant) -> LoopHandover:
    """Return the function addresses, instance and buffers of an open FMI 2.0 plant.

    Raises
    ------
    SimulationError
        If the installed fmpy keeps its ctypes functions elsewhere.
    """
    fields = HANDOVER_FUNCTIONS[interface_class(plant)]
    functions = ctypes_functions(plant, tuple(fields.values()))
    addresses = {field: ctypes.cast(f, ctypes.c_void_p).value
                 for field, f in zip(fields, functions, strict=True)}  # fmt: skip
    torques = plant._torques.start if plant.has_torques else None
    return LoopHandover(torques=torques, **addresses, **plant_buffers(plant))


def interface_class(plant: PlantFMU) -> type:
    """Return :class:`CoSimulationPlant` or :class:`ModelExchangePlant`, the one `plant` is."""
    return CoSimulationPlant if isinstance(plant, CoSimulationPlant) else ModelExchangePlant


def ctypes_functions(plant: PlantFMU, names: tuple[str, ...]) -> list[Any]:
    """Return fmpy's ctypes functions of an open plant's library, in the order of `names`.

    Raises
    ------
    SimulationError
        If the installed fmpy keeps its ctypes functions elsewhere.
    """
    functions = getattr(plant._fmu, "_functions", None)
    if not isinstance(functions, dict) or not all(name in functions for name in names):
        raise SimulationError(
            "fmpy keeps no ctypes functions in FMU._functions: the compiled fast path needs "
            "the fmpy version range of pyproject.toml"
        )
    return [functions[name] for name in names]


@dataclass(frozen=True)
class RawModelExchangeCalls(PlantBuffers):
    """The ctypes functions and the buffers of a continuous-mode right-hand side.

    Attributes
    ----------
    set_time, set_states, get_real, set_real, get_derivatives, completed_step : ctypes function
        The fmi2 functions of :data:`MODEL_EXCHANGE_FUNCTIONS`, in that order.
    n_x : c_size_t
        Number of continuous states.
    """

    set_time: Any = None
    set_states: Any = None
    get_real: Any = None
    set_real: Any = None
    get_derivatives: Any = None
    completed_step: Any = None
    n_x: Any = None


def raw_model_exchange_calls(plant: ModelExchangePlant) -> RawModelExchangeCalls:
    """Return the raw calls and buffers of an open model-exchange plant.

    Raises
    ------
    SimulationError
        If the installed fmpy keeps its ctypes functions elsewhere.
    """
    names = ("set_time", "set_states", "get_real", "set_real", "get_derivatives", "completed_step")
    functions = dict(zip(names, ctypes_functions(plant, MODEL_EXCHANGE_FUNCTIONS), strict=True))
    return RawModelExchangeCalls(n_x=plant._n_x, **functions, **plant_buffers(plant))


def unit_scales(plant: PlantFMU) -> bool:
    """Return whether the plant's mapping scales nothing (raw buffers are then in our units)."""
    return not (plant._scale_u or plant._scale_y)


def raw_calls_apply(plant: PlantFMU) -> bool:
    """Return whether the raw fmi2 calls can serve this plant: FMI 2.0, unscaled mapping.

    An FMI 3.0 plant goes through the plant's methods (its calls take other arguments),
    and so does a plant whose calls fmpy traces (``--fmi-logging``: raw calls pass it by).
    """
    return not plant.fmi3 and unit_scales(plant) and not plant.call_logging


def step_failure(plant: CoSimulationPlant, function: str, status: int, t: float) -> SimulationError:
    """Return the error of a raw call that returned `status`, worded as the plant words it."""
    what = f"status {status}"
    if status == FATAL:  # FMI 2.0: no call after fmi2Fatal, not even the last-time query
        plant._fatal = True
    if function == "fmi2DoStep":
        last = "" if status == FATAL else plant._last_successful()
        return plant._failure(f"fmi2DoStep at t = {t:.6g}", what + last)
    return plant._failure(function, what)
