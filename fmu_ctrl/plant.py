"""The plant FMU: the only module that talks to fmpy.

:class:`ModelExchangePlant` opens an FMI 2.0 model-exchange FMU, maps the
scenario's variable names to value references once, and exposes the few
calls a master needs on its hot path (set time, states and inputs; get
outputs and derivatives) over buffers allocated once.  Every FMI call goes
through fmpy; a failing call becomes a :class:`SimulationError` that quotes
the FMU's own last log message.
"""

import difflib
import hashlib
import shutil
import tempfile
from collections.abc import Iterable, Sequence
from ctypes import POINTER, byref, c_double
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Model,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2ValueReference,
)
from fmpy.model_description import ModelDescription, ScalarVariable

from fmu_ctrl.exceptions import FmuError, SimulationError
from fmu_ctrl.fmu_archive import check_fmu_archive
from fmu_ctrl.scenario import BUILTIN_PLANT, PlantConfig

Vector = np.ndarray
LOG_LINES_KEPT = 20


@dataclass(frozen=True)
class FmuIdentity:
    """What identifies the plant a run used, for the summary."""

    path: str
    model_name: str
    guid: str
    sha256: str


def plant_fmu_path(config: PlantConfig) -> Path:
    """Return the FMU file a plant configuration names, building the built-in one.

    Parameters
    ----------
    config : PlantConfig
        The scenario's plant block.

    Returns
    -------
    Path
    """
    if config.fmu == BUILTIN_PLANT:
        from fmu_ctrl.build import builtin_plant_fmu

        return builtin_plant_fmu()
    return Path(config.fmu)


def file_sha256(path: Path) -> str:
    """Return the hex sha256 of a file."""
    digest = hashlib.sha256()
    with path.open("rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def model_description_of(path: Path) -> ModelDescription:
    """Read an FMU's model description, turning fmpy's failures into one-line errors.

    Parameters
    ----------
    path : Path
        The FMU file.

    Returns
    -------
    fmpy.model_description.ModelDescription
    """
    try:
        return read_model_description(str(path), validate=True)
    except Exception as exc:  # fmpy raises bare Exception and lxml/zipfile errors
        first_line = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise FmuError(f"{path}: not a usable FMU: {first_line}") from None


def variable_by_name(
    description: ModelDescription, name: str, causalities: Iterable[str], role: str, path: Path
) -> ScalarVariable:
    """Find a Real variable by name and check its causality.

    Parameters
    ----------
    description : ModelDescription
        The FMU's model description.
    name : str
        FMI variable name.
    causalities : iterable of str
        Causalities the role allows.
    role : str
        What the scenario uses it for (``"input"``, ``"position output"``...).
    path : Path
        FMU file, for messages.

    Returns
    -------
    ScalarVariable

    Raises
    ------
    FmuError
        If it is missing (with close candidates), not Real, or of the wrong causality.
    """
    allowed = tuple(causalities)
    variables = {v.name: v for v in description.modelVariables}
    variable = variables.get(name)
    if variable is None:
        fitting = [n for n, v in variables.items() if v.causality in allowed]
        close = difflib.get_close_matches(name, fitting, n=4, cutoff=0.4)
        hint = f"; close: {', '.join(close)}" if close else ""
        raise FmuError(f"{path}: no variable {name!r} for the {role}{hint}")
    if variable.type != "Real":
        raise FmuError(f"{path}: {name!r} ({role}) is {variable.type}, not Real")
    if variable.causality not in allowed:
        raise FmuError(
            f"{path}: {name!r} ({role}) has causality {variable.causality}, "
            f"needs {' or '.join(allowed)}"
        )
    return variable


class ModelExchangePlant:
    """An FMI 2.0 model-exchange plant FMU, instantiated and initialised.

    Use as a context manager, or call :meth:`close`; both terminate and free the
    instance and remove the extracted files, on error too.

    Parameters
    ----------
    config : PlantConfig
        FMU, parameters and the variable mapping.
    joints : int
        Number of joints n the controller expects.
    """

    def __init__(self, config: PlantConfig, joints: int) -> None:
        self.path = plant_fmu_path(config)
        check_fmu_archive(self.path)  # reliability hook: refuse unsafe zips before fmpy reads them
        self.description = model_description_of(self.path)
        self.identity = FmuIdentity(
            path=str(self.path),
            model_name=self.description.modelName,
            guid=self.description.guid,
            sha256=file_sha256(self.path),
        )
        self.joints = joints
        self.log: list[str] = []
        self._refuse_unsupported()
        self._map_variables(config)
        self._unzipdir: str | None = None
        self._fmu: FMU2Model | None = None
        try:
            self._instantiate(config)
        except BaseException:
            self.close()
            raise

    # -- set-up ---------------------------------------------------------------

    def _refuse_unsupported(self) -> None:
        """Refuse FMUs this master cannot integrate as one continuous ODE."""
        if self.description.fmiVersion != "2.0":
            raise FmuError(f"{self.path}: FMI {self.description.fmiVersion}, need FMI 2.0")
        if self.description.modelExchange is None:
            raise FmuError(f"{self.path}: no model-exchange interface")
        if self.description.numberOfEventIndicators:
            raise FmuError(
                f"{self.path}: has {self.description.numberOfEventIndicators} event indicators; "
                "continuous mode cannot handle state events"
            )

    def _map_variables(self, config: PlantConfig) -> None:
        """Resolve every mapped name to a value reference, once."""
        n = self.joints
        for role, names in (("input", config.inputs), ("position output", config.positions)):
            if len(names) != n:
                raise FmuError(f"{self.path}: {len(names)} names for the {role}s, {n} joints")

        def refs(names: Sequence[str], causalities: tuple[str, ...], role: str) -> Any:
            found = [
                variable_by_name(self.description, nm, causalities, role, self.path) for nm in names
            ]
            return (fmi2ValueReference * len(found))(*(v.valueReference for v in found))

        measured = ("output", "local")
        self._vr_u = refs(config.inputs, ("input",), "input")
        self._vr_y = refs(
            tuple(config.positions) + tuple(config.velocities) + tuple(config.torques),
            measured,
            "measured output",
        )
        self.has_torques = bool(config.torques)
        # reliability hook: FMI names of what outputs()/derivatives() return, for error messages
        self.output_names = (*config.positions, *config.velocities, *config.torques)
        self.derivative_names = tuple(d.variable.name for d in self.description.derivatives)
        self._vr_par = refs(tuple(config.parameters), ("parameter",), "parameter")
        self._par = np.array(list(config.parameters.values()), dtype=float)
        self.state_count = self.description.numberOfContinuousStates
        self._u = np.zeros(n)
        self._y = np.zeros(len(self._vr_y))
        self._x = np.zeros(self.state_count)
        self._dx = np.zeros(self.state_count)
        self._p_u = self._u.ctypes.data_as(POINTER(c_double))
        self._p_y = self._y.ctypes.data_as(POINTER(c_double))
        self._p_x = self._x.ctypes.data_as(POINTER(c_double))
        self._p_dx = self._dx.ctypes.data_as(POINTER(c_double))

    def _instantiate(self, config: PlantConfig) -> None:
        """Extract, instantiate, set parameters, initialise, enter continuous-time mode."""
        self._unzipdir = tempfile.mkdtemp(prefix="fmu-ctrl-")
        extract(str(self.path), unzipdir=self._unzipdir)
        self._callbacks = self._make_callbacks()
        fmu = FMU2Model(
            guid=self.description.guid,
            unzipDirectory=self._unzipdir,
            modelIdentifier=self.description.modelExchange.modelIdentifier,
            instanceName="plant",
        )
        self._fmu = fmu
        self._c = None
        self._call("fmi2Instantiate", lambda: fmu.instantiate(callbacks=self._callbacks))
        self._c = fmu.component
        if len(self._par):
            self._call(
                "fmi2SetReal",
                lambda: fmu.fmi2SetReal(self._c, self._vr_par, len(self._par), self._par_ptr()),
            )
        self._call("fmi2SetupExperiment", lambda: fmu.setupExperiment(startTime=0.0))
        self._call("fmi2EnterInitializationMode", fmu.enterInitializationMode)
        self._call("fmi2ExitInitializationMode", fmu.exitInitializationMode)
        self._settle_initial_event()
        self._call("fmi2EnterContinuousTimeMode", fmu.enterContinuousTimeMode)

    def _par_ptr(self) -> Any:
        return self._par.ctypes.data_as(POINTER(c_double))

    def _settle_initial_event(self) -> None:
        """Run the initial event iteration; refuse time events this mode cannot honour."""
        assert self._fmu is not None
        while True:
            needed, terminate, _, _, time_event, next_time = self._call(
                "fmi2NewDiscreteStates", self._fmu.newDiscreteStates
            )
            if terminate:
                raise SimulationError(f"{self.path}: the FMU asked to terminate at initialisation")
            if not needed:
                break
        if time_event:
            raise FmuError(
                f"{self.path}: schedules a time event at t = {next_time:g}; "
                "continuous mode cannot handle time events"
            )

    def _make_callbacks(self) -> fmi2CallbackFunctions:
        """Callbacks whose logger keeps the FMU's last messages for error reports."""
        from fmpy import calloc, free
        from fmpy.logging import addLoggerProxy

        def logger(_env: Any, _name: bytes, status: int, category: bytes, message: bytes) -> None:
            text = message.decode("utf-8", "replace") if message else ""
            self.log.append(f"[{category.decode('utf-8', 'replace')}] {text}")
            del self.log[:-LOG_LINES_KEPT]

        callbacks = fmi2CallbackFunctions()
        callbacks.logger = fmi2CallbackLoggerTYPE(logger)
        callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        addLoggerProxy(byref(callbacks))
        return callbacks

    def _call(self, function: str, thunk: Any) -> Any:
        """Run one FMI call; raise SimulationError quoting the FMU's log if it fails."""
        try:
            return thunk()
        except FMICallException as exc:
            raise self._failure(function, str(exc)) from None
        except Exception as exc:  # fmpy raises bare Exception, e.g. on instantiation
            raise self._failure(function, str(exc) or type(exc).__name__) from None

    def _failure(self, function: str, what: str) -> SimulationError:
        last = f" (FMU says: {self.log[-1]})" if self.log else ""
        return SimulationError(f"{self.path.name}: {function} failed: {what}{last}")

    # -- the hot path -----------------------------------------------------------

    def states(self) -> Vector:
        """Return a copy of the FMU's continuous states."""
        assert self._fmu is not None
        self._call(
            "fmi2GetContinuousStates",
            lambda: self._fmu.fmi2GetContinuousStates(self._c, self._p_x, self.state_count),
        )
        return self._x.copy()

    def evaluate_outputs(self, t: float, x: Vector) -> Vector:
        """Set time and states, return the measured outputs [q, q_dot, (tau)].

        Parameters
        ----------
        t : float
            Time.
        x : ndarray, shape (state_count,)
            Continuous states.

        Returns
        -------
        ndarray
            View of an internal buffer: positions, velocities, then torques if mapped.
        """
        fmu, c = self._fmu, self._c
        try:
            fmu.fmi2SetTime(c, t)
            self._x[:] = x
            fmu.fmi2SetContinuousStates(c, self._p_x, self.state_count)
            fmu.fmi2GetReal(c, self._vr_y, len(self._y), self._p_y)
        except FMICallException as exc:
            raise self._failure("evaluating outputs", str(exc)) from None
        return self._y

    def read_outputs(self) -> Vector:
        """Return the measured outputs again, after a new command was applied.

        Returns
        -------
        ndarray
            View of the same buffer :meth:`evaluate_outputs` returns.
        """
        try:
            self._fmu.fmi2GetReal(self._c, self._vr_y, len(self._y), self._p_y)
        except FMICallException as exc:
            raise self._failure("reading outputs", str(exc)) from None
        return self._y

    def derivatives(self, u: Vector) -> Vector:
        """Apply the command u and return the state derivatives at the current point.

        Parameters
        ----------
        u : ndarray, shape (n,)
            Command for the mapped inputs.

        Returns
        -------
        ndarray, shape (state_count,)
            View of an internal buffer.
        """
        fmu, c = self._fmu, self._c
        try:
            self._u[:] = u
            fmu.fmi2SetReal(c, self._vr_u, self.joints, self._p_u)
            fmu.fmi2GetDerivatives(c, self._p_dx, self.state_count)
        except FMICallException as exc:
            raise self._failure("evaluating derivatives", str(exc)) from None
        return self._dx

    # -- tear-down ---------------------------------------------------------------

    def close(self) -> None:
        """Terminate and free the instance and delete the extracted files (idempotent)."""
        fmu, self._fmu = self._fmu, None
        if fmu is not None:
            try:
                if self._c is not None:
                    fmu.fmi2Terminate(self._c)
            except Exception:  # a failed terminate must not keep the instance alive
                pass
            try:
                if self._c is not None:
                    fmu.freeInstance()
                else:
                    fmu.freeLibrary()
            except Exception:
                pass
        if self._unzipdir is not None:
            shutil.rmtree(self._unzipdir, ignore_errors=True)
            self._unzipdir = None

    def __enter__(self) -> "ModelExchangePlant":
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()
