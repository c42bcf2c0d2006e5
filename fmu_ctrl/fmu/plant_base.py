"""The plant FMU at run time, both interfaces: mapping, set-up, values in and out, clean-up.

:class:`PlantFMU` takes an FMI 2.0 or FMI 3.0 FMU resolved once by
:func:`fmu_ctrl.fmu.preflight.resolve_fmu`, checks it against the scenario's
mapping before anything is instantiated, maps the variable names to value
references once (:mod:`fmu_ctrl.fmu.plant_mapping`), and exposes the calls a
master needs on its hot path over buffers allocated once; what differs between
the versions is bound once at set-up (:meth:`PlantFMU._bind`).  Its two interfaces are in
:mod:`fmu_ctrl.fmu.plant` (:class:`~fmu_ctrl.fmu.plant.ModelExchangePlant`,
:class:`~fmu_ctrl.fmu.plant.CoSimulationPlant`, :func:`~fmu_ctrl.fmu.plant.open_plant`).
"""

import os
import shutil
import sys
import tempfile
import zipfile
from collections.abc import Sequence
from ctypes import byref
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np
from fmpy import extract
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Model,
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2Fatal,
)
from fmpy.fmi3 import FMU3Model, FMU3Slave

from fmu_ctrl.exceptions import FmuError, SimulationError
from fmu_ctrl.fmu.archive import binary_platform
from fmu_ctrl.fmu.fmi_log import (
    _LOG_KEYS,
    LOG_SINKS,
    SHARED_LOGGER,
    FmiFailure,
    keep_log_message,
    loader_reason,
)
from fmu_ctrl.fmu.fmi_logging import call_logger, fmi_settings
from fmu_ctrl.fmu.plant_mapping import PlantMapping
from fmu_ctrl.fmu.preflight import ResolvedFmu
from fmu_ctrl.isolation.heartbeat import beat, busy
from fmu_ctrl.process.interrupts import forget_temp_dir, masked, register_temp_dir
from fmu_ctrl.scenario.scenario import MODEL_EXCHANGE, PlantConfig

Vector = np.ndarray


class PlantFMU(PlantMapping):
    """What model-exchange and co-simulation plants share: preflight, mapping, clean-up.

    Use as a context manager, or call :meth:`close`; both terminate and free the
    instance and remove the extracted files, on error too.

    Parameters
    ----------
    fmu : ResolvedFmu
        The FMU, its archive checked and its model description read.
    config : PlantConfig
        Parameters and the variable mapping.
    joints : int
        Number of joints n the controller expects.
    interface : str
        ``"model_exchange"`` or ``"co_simulation"``.
    """

    interface: str = ""
    #: Added to the scaled command at every input write (a disturbance: fmu_ctrl.sim.disturbance).
    input_offset: list[float] | None = None

    @property
    def call_logging(self) -> bool:
        """Whether fmpy traces this plant's calls (--fmi-logging): the raw calls would not be."""
        return self._fmu is not None and self._fmu.fmiCallLogger is not None

    def __init__(
        self, fmu: ResolvedFmu, config: PlantConfig, joints: int, load: bool = True
    ) -> None:
        self.path = fmu.path
        self.description = fmu.description
        self._libraries = fmu.libraries  # compiled from a source-only FMU's sources
        self.fmi3 = fmu.description.fmiVersion.startswith("3.")
        self._fmi = "fmi3" if self.fmi3 else "fmi2"  # prefix of the FMI function names
        self.identity = fmu.identity.with_interface(self.interface)
        self.joints = joints
        self.log: list[str] = []
        self._unzipdir: str | None = None
        self._fmu: Any = None
        self._c: Any = None
        self._fatal = False  # the FMU returned fmi2Fatal: nothing more may be called
        self._refuse_unsupported()
        self._map_variables(config)
        if not load:  # the preflight only (fmu-ctrl validate): nothing extracted or loaded
            return
        try:
            self._extract()
            self._instantiate_and_initialize(config)
        except BaseException:
            self.close()
            raise

    # -- preflight ------------------------------------------------------------------

    @property
    def model_identifier(self) -> str:
        """The model identifier of the chosen interface (the shared library's name)."""
        element = (
            self.description.modelExchange
            if self.interface == MODEL_EXCHANGE
            else self.description.coSimulation
        )
        return element.modelIdentifier

    def _refuse_unsupported(self) -> None:
        """Refuse FMUs this master cannot drive."""
        if self.description.fmiVersion != "2.0" and not self.fmi3:
            raise FmuError(f"{self.path}: FMI {self.description.fmiVersion}, need FMI 2.0 or 3.0")
        if self.interface == MODEL_EXCHANGE and self.description.numberOfEventIndicators:
            raise FmuError(
                f"{self.path}: has {self.description.numberOfEventIndicators} event indicators; "
                "this master cannot handle state events (use its co_simulation interface)"
            )

    def _extract(self) -> None:
        """Unpack the FMU and check it has a binary for this platform."""
        self._unzipdir = tempfile.mkdtemp(prefix="fmu-ctrl-")
        register_temp_dir(self._unzipdir)  # removed even on a third interrupt's hasty exit
        try:
            with busy():  # no FMU call, but progress: the watchdog must not take it for a stall
                extract(str(self.path), unzipdir=self._unzipdir)
        except (OSError, ValueError, zipfile.BadZipFile) as exc:
            raise FmuError(f"{self.path}: cannot extract: {loader_reason(exc, '')}") from None
        binaries = Path(self._unzipdir, "binaries")
        platform, suffix = binary_platform(self.description.fmiVersion)
        library = binaries / platform / f"{self.model_identifier}{suffix}"
        compiled = self._libraries.get(self.model_identifier)
        if compiled is not None and not library.is_file():
            library.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(compiled, library)
        if not library.is_file():
            present = sorted(p.name for p in binaries.iterdir()) if binaries.is_dir() else []
            raise FmuError(
                f"{self.path}: no binary for {platform} (binaries/{platform}/"
                f"{self.model_identifier}{suffix}; has: {', '.join(present) or 'none'})"
            )

    # -- set-up -----------------------------------------------------------------------

    def _instantiate_and_initialize(self, config: PlantConfig) -> None:
        """Instantiate, set parameters, initialise (both interfaces and versions alike)."""
        self._new_instance()
        self._initialize(self._parameters)

    def _new_instance(self) -> None:
        """Load the FMU's library and instantiate it (the instance in ``_fmu`` and ``_c``)."""
        classes = ((FMU2Model, FMU2Slave), (FMU3Model, FMU3Slave))[self.fmi3]
        kind = classes[0] if self.interface == MODEL_EXCHANGE else classes[1]
        platform, suffix = binary_platform(self.description.fmiVersion)
        library = f"binaries/{platform}/{self.model_identifier}{suffix}"
        cwd = os.getcwd()  # fmpy changes into the library's folder and, on failure, stays there
        try:
            fmu = kind(
                guid=self.description.guid,
                unzipDirectory=self._unzipdir,
                modelIdentifier=self.model_identifier,
                instanceName="plant",
                fmiCallLogger=call_logger(),  # --fmi-logging; None: no trace
            )
        except Exception as exc:  # noqa: BLE001 - fmpy wraps the loader's OSError in Exception
            reason = loader_reason(exc, str(Path(self._unzipdir, library)))
            raise FmuError(f"{self.path}: cannot load {library}: {reason}") from None
        finally:
            os.chdir(cwd)
        self._fmu = fmu
        self._bind(fmu)
        debug = fmi_settings().debug
        if self.fmi3:
            which = "ModelExchange" if self.interface == MODEL_EXCHANGE else "CoSimulation"
            log = self._make_log_message()
            self._call(f"fmi3Instantiate{which}",
                       lambda: fmu.instantiate(loggingOn=debug, logMessage=log))  # fmt: skip
        else:
            self._callbacks = self._make_callbacks()
            callbacks = self._callbacks
            self._call("fmi2Instantiate",
                       lambda: fmu.instantiate(callbacks=callbacks, loggingOn=debug))  # fmt: skip
        self._c = fmu.component
        if debug:  # no category named: all the FMU declares (FMI 2.0 and 3.0 alike)
            self._call(f"{self._fmi}SetDebugLogging", lambda: fmu.setDebugLogging(True, []))

    def _initialize(self, parameters: dict[str, tuple[list[int], list]]) -> None:
        """Set the `parameters` (as :meth:`_typed_parameters` groups them) and initialise."""
        fmu = self._fmu
        for setter, (refs, values) in parameters.items():
            if refs:
                self._call(setter, lambda s=setter, r=refs, v=values: getattr(fmu, s)(r, v))
        if self.fmi3:  # FMI 3.0: the experiment is an argument of fmi3EnterInitializationMode
            self._call("fmi3EnterInitializationMode", lambda: fmu.enterInitializationMode())
        else:
            self._call("fmi2SetupExperiment", lambda: fmu.setupExperiment(startTime=0.0))
            self._call("fmi2EnterInitializationMode", fmu.enterInitializationMode)
        self._call(f"{self._fmi}ExitInitializationMode", fmu.exitInitializationMode)

    def _bind(self, fmu: Any) -> None:
        """Bind the hot path's calls of this FMI version, with FMI 2.0's argument lists.

        FMI 2.0: fmpy's functions themselves.  FMI 3.0: ``fmi3GetFloat64`` and
        ``fmi3SetFloat64`` take the value count after the buffer (every mapped
        variable is a scalar, so it is the number of value references).
        """
        if not self.fmi3:
            self._get_real, self._set_real = fmu.fmi2GetReal, fmu.fmi2SetReal
            return
        get_float64, set_float64 = fmu.fmi3GetFloat64, fmu.fmi3SetFloat64

        def get_real(c: Any, vr: Any, n: Any, values: Any) -> int:
            return get_float64(c, vr, n, values, n)

        def set_real(c: Any, vr: Any, n: Any, values: Any) -> int:
            return set_float64(c, vr, n, values, n)

        self._get_real, self._set_real = get_real, set_real

    def _make_log_message(self) -> Any:
        """FMI 3.0: a logMessage callback keeping this instance's messages for error reports."""
        log = self.log

        def log_message(_environment: Any, _status: int, category: bytes, message: bytes) -> None:
            keep_log_message(log, category, message)

        return log_message

    def _make_callbacks(self) -> fmi2CallbackFunctions:
        """Callbacks whose logger keeps this instance's messages for error reports."""
        from fmpy import calloc, free
        from fmpy.logging import addLoggerProxy

        callbacks = fmi2CallbackFunctions()
        callbacks.logger = SHARED_LOGGER
        callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        self._log_key = next(_LOG_KEYS)
        LOG_SINKS[self._log_key] = self.log
        callbacks.componentEnvironment = self._log_key
        # fmpy's proxy formats the variadic message, then calls the one logger it
        # keeps in a C global: SHARED_LOGGER, which never dies and routes by key.
        addLoggerProxy(byref(callbacks))
        return callbacks

    def _call(self, function: str, thunk: Any) -> Any:
        """Run one FMI call; raise SimulationError quoting the FMU's log if it fails."""
        beat()
        try:
            return thunk()
        except FMICallException as exc:
            raise self._failure(function, str(exc)) from None
        except Exception as exc:  # fmpy raises bare Exception, e.g. on instantiation
            raise self._failure(function, str(exc) or type(exc).__name__) from None

    def raw_call_failure(self, what: str, function: str, status: int) -> SimulationError:
        """Return the error of an fmi2 function called past fmpy's wrapper that returned `status`.

        Worded as the wrapper's failure (``"<function> failed with status 3 (error)."``).
        """
        if status == fmi2Fatal:
            self._fatal = True
        return self._failure(what, str(FMICallException(function=function, status=status)))

    def _failure(self, function: str, what: str) -> SimulationError:
        # Called while an FMI failure is handled: after fmi2Fatal nothing may be called.
        if getattr(sys.exc_info()[1], "status", None) == fmi2Fatal:
            self._fatal = True
        last = f" (FMU says: {self.log[-1]})" if self.log else ""
        return SimulationError(f"{self.path.name}: {function} failed: {what}{last}")

    # -- shared hot-path calls ------------------------------------------------------------

    def set_inputs(self, u: Sequence[float]) -> None:
        """Apply the command u (scaled) to the mapped inputs."""
        self._put_inputs(u)
        with FmiFailure(self, "setting inputs"):
            self._set_real(self._c, self._vr_u, self._n_u, self._u)

    def read_outputs(self) -> list[float]:
        """Return the measured outputs, scaled: positions, velocities if mapped, torques if mapped.

        Returns
        -------
        list of float
        """
        with FmiFailure(self, "reading outputs"):
            self._get_real(self._c, self._vr_y, self._n_y, self._y)
        return self._measured()

    def read_recorded(self) -> list[float]:
        """Return the ``output.plant_variables`` as they are now (unscaled, FMU units)."""
        with FmiFailure(self, "reading output.plant_variables"):
            self._get_real(self._c, self._vr_rec, self._n_rec, self._rec)
        return self._rec[:]

    def read_torques(self) -> list[float] | None:
        """Return the mapped joint torques (scaled) as they are now, or None if none are mapped."""
        return self.read_outputs()[self._torques] if self.has_torques else None

    def _put_inputs(self, u: Sequence[float]) -> None:
        """Write the scaled command, plus the input offset if one is set, into the input buffer."""
        scaled = [a * b for a, b in zip(u, self._u_scale, strict=True)] if self._scale_u else u
        offset = self.input_offset  # after the scale: in the FMU input's unit
        if offset is not None:
            scaled = [a + b for a, b in zip(scaled, offset, strict=True)]
        self._u[:] = scaled

    def _measured(self) -> list[float]:
        """Return the output buffer, scaled."""
        y = self._y[:]
        return [a * b for a, b in zip(y, self._y_scale, strict=True)] if self._scale_y else y

    # -- tear-down ------------------------------------------------------------------------

    def close(self) -> None:
        """Terminate and free the instance and delete the extracted files (idempotent)."""
        with masked():  # an interrupt must not leave the instance or its folder behind
            self._release()

    def _release(self) -> None:
        fmu, self._fmu = self._fmu, None
        if fmu is not None and self._fatal:
            fmu = None  # FMI 2.0: no call after fmi2Fatal, not even terminate or free
        if fmu is not None:
            try:
                if self._c is not None:
                    getattr(fmu, f"{self._fmi}Terminate")(self._c)
            except Exception:  # a failed terminate must not keep the instance alive
                pass
            try:
                if self._c is not None:
                    fmu.freeInstance()
                else:
                    fmu.freeLibrary()
            except Exception:
                pass
        LOG_SINKS.pop(getattr(self, "_log_key", None), None)
        if self._unzipdir is not None:
            shutil.rmtree(self._unzipdir, ignore_errors=True)
            forget_temp_dir(self._unzipdir)
            self._unzipdir = None

    def __enter__(self) -> "PlantFMU":
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()
