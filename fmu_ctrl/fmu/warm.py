"""Plant FMU instances kept across the runs of one process: reset, not extracted and reloaded.

A sweep worker runs one plant FMU many times.  Cold, every run extracts the
archive, loads its shared library (fmpy binds each fmi2 function), instantiates,
and at the end frees the instance, unloads the library and deletes the
folder: tens of milliseconds a run, more than a short run's own loop.  Inside
:func:`reusing_instances`, :func:`fmu_ctrl.fmu.plant.open_plant` gives plants that
keep the extracted folder, the loaded library and the instance in an
:class:`InstancePool` when a run ends, and start the next run of the same FMU
from that instance after ``fmi2Reset``, as FMPy's own examples for many runs do.

**A reset is trusted only where it is checked.**  FMI 2.0 says ``fmi2Reset``
returns the instance to the state right after ``fmi2Instantiate``, but an FMU
may not honour it (the reliability tests' fault plant returns ``fmi2OK`` and
does nothing).  So the first run of an FMU in a process starts on a fresh
instance, as a cold run does, and right after its initialization every
variable of its model description is read: the *reference start*.  Each time a
run ends, before the instance is kept, it is reset, given the first run's
parameters, initialized and read again; it is kept only when every value is
bit for bit the reference start.  When it is not, the next try is a fresh
instance from the loaded library (``fmi2FreeInstance``, ``fmi2Instantiate``),
checked the same way; when that differs too (state in the library's globals),
the FMU is run cold from then on in this process.  The check sees what the
FMU exposes as variables: hidden state that leaves every variable at its
start value is not detected (the sweep tests compare warm rows with cold ones
for the built-in arms, the pythonfmu vendor arm and the fault FMUs).

A run whose FMU call failed, or that returned ``fmi2Fatal``, is never reused:
its instance, library and folder are released as in a cold run.  FMI 3.0
plants always run cold here.
"""

import ctypes
import multiprocessing.util
import os
import shutil
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass, field
from typing import Any

from fmpy.fmi2 import fmi2Boolean, fmi2Integer, fmi2Real, fmi2ValueReference

from fmu_ctrl.fmu.fmi_log import LOG_SINKS
from fmu_ctrl.fmu.plant import (
    PLANT_KIND_CHOOSER,
    CoSimulationPlant,
    ModelExchangePlant,
    PlantFMU,
)
from fmu_ctrl.fmu.preflight import ResolvedFmu
from fmu_ctrl.process.interrupts import forget_temp_dir

#: How many FMUs one process keeps loaded at most (the least recently used one goes first).
MAX_KEPT = 4
#: The FMI types a start snapshot reads, with fmpy's getter's ctypes element type.
SNAPSHOT_TYPES = (("Real", "fmi2GetReal", fmi2Real), ("Integer", "fmi2GetInteger", fmi2Integer),
                  ("Boolean", "fmi2GetBoolean", fmi2Boolean))  # fmt: skip
#: How a kept instance is made ready for its next run.
RESET, REINSTANTIATE = "fmi2Reset", "a fresh instance from the loaded library"


@dataclass
class KeptFmu:
    """One FMU's folder, loaded library and parked instance, between two runs.

    Attributes
    ----------
    key : tuple
        Which FMU and interface (:func:`fmu_key`).
    unzipdir : str
        The extracted archive.
    fmu : fmpy FMU2Slave or FMU2Model
        The loaded library and its instance (``fmu.component``), reset.
    callbacks : fmi2CallbackFunctions
        The instance's callbacks (the FMU may keep the pointer).
    log_key : int
        Its logger's key in :data:`fmu_ctrl.fmu.fmi_log.LOG_SINKS`.
    reference : bytes
        Every variable right after the first run's initialization (:func:`start_snapshot`).
    parameters : dict
        The first run's parameters, as ``PlantFMU._typed_parameters`` groups them.
    renewal : str
        :data:`RESET` or :data:`REINSTANTIATE`.
    """

    key: tuple
    unzipdir: str
    fmu: Any
    callbacks: Any
    log_key: int
    reference: bytes
    parameters: dict
    renewal: str = RESET
    log: list[str] = field(default_factory=list)


class InstancePool:
    """The FMUs one process keeps between runs, at most :data:`MAX_KEPT`; thread-safe.

    A kept FMU is taken by one run at a time (a Dask worker's threads may run
    two runs of the same FMU at once: the second one starts cold).
    """

    def __init__(self) -> None:
        self._kept: dict[tuple, KeptFmu] = {}
        self._cold: set[tuple] = set()  # FMUs whose reset and re-instantiation both failed
        self._lock = threading.Lock()
        self.pid = os.getpid()  # a forked child starts a pool of its own
        self.renewals: dict[str, int] = {RESET: 0, REINSTANTIATE: 0, "cold": 0}

    def __len__(self) -> int:
        """Return how many FMUs are kept now."""
        return len(self._kept)

    def take(self, key: tuple) -> KeptFmu | None:
        """Return the kept FMU of `key` for one run (None: load it anew)."""
        with self._lock:
            return self._kept.pop(key, None)

    def runs_cold(self, key: tuple) -> bool:
        """Whether `key` is to be run cold in this process (its resets did not check out)."""
        return key in self._cold

    def keep(self, kept: KeptFmu) -> None:
        """Keep a reset FMU for the next run (one kept already for the key is released)."""
        with self._lock:
            self.renewals[kept.renewal] += 1
            evicted = [self._kept.pop(kept.key, None)]
            self._kept[kept.key] = kept
            while len(self._kept) > MAX_KEPT:
                evicted.append(self._kept.pop(next(iter(self._kept))))
        for old in evicted:
            if old is not None:
                release_kept(old)

    def refuse(self, key: tuple) -> None:
        """Run `key` cold from now on in this process."""
        with self._lock:
            self._cold.add(key)
            self.renewals["cold"] += 1

    def close(self) -> None:
        """Release every kept FMU: free the instances, unload, delete the folders."""
        with self._lock:
            kept, self._kept = list(self._kept.values()), {}
        for old in kept:
            release_kept(old)


def release_kept(kept: KeptFmu) -> None:
    """Free a kept FMU's instance, unload its library and delete its folder."""
    try:
        kept.fmu.freeInstance()
    except Exception:  # noqa: BLE001 - a failing free must not keep the folder
        pass
    LOG_SINKS.pop(kept.log_key, None)
    shutil.rmtree(kept.unzipdir, ignore_errors=True)
    forget_temp_dir(kept.unzipdir)


_POOL: ContextVar[InstancePool | None] = ContextVar("fmu_ctrl_instance_pool", default=None)
_PROCESS_POOL: list[InstancePool] = []


def process_pool() -> InstancePool:
    """Return this process's pool, released when the process ends (a multiprocessing finalizer)."""
    return process_object(_PROCESS_POOL, InstancePool)


def process_object(holder: list, make: Callable[[], Any]) -> Any:
    """Return this process's object in `holder`, made by `make` if none or a parent's is there.

    The object has ``pid`` (the process that made it: a forked child makes its
    own) and ``close()``, called when the process ends (a multiprocessing finalizer).
    """
    if not holder or holder[0].pid != os.getpid():
        made = make()
        multiprocessing.util.Finalize(made, made.close, exitpriority=10)
        holder[:] = [made]
    return holder[0]


@contextmanager
def reusing_instances(pool: InstancePool | None = None) -> Iterator[InstancePool]:
    """Open plants in the block from (and back into) `pool` (default: this process's)."""
    pool = pool if pool is not None else process_pool()
    token, chooser = _POOL.set(pool), PLANT_KIND_CHOOSER.set(instance_reusing_kind)
    try:
        yield pool
    finally:
        PLANT_KIND_CHOOSER.reset(chooser)
        _POOL.reset(token)


def fmu_key(fmu: ResolvedFmu, interface: str) -> tuple:
    """Return what identifies a loaded FMU: its file (path, size, modification time), interface."""
    info = os.stat(fmu.path)
    return (str(fmu.path), info.st_size, info.st_mtime_ns, interface, fmu.description.guid)


def instance_reusing_kind(kind: type[PlantFMU], fmu: ResolvedFmu) -> type[PlantFMU]:
    """Return the plant class :func:`~fmu_ctrl.fmu.plant.open_plant` instantiates.

    `kind` itself outside :func:`reusing_instances` and for FMI 3.0; else its
    instance-reusing subclass.
    """
    pool = _POOL.get()
    if pool is None or not fmu.description.fmiVersion.startswith("2."):
        return kind
    if pool.runs_cold(fmu_key(fmu, kind.interface)):
        return kind
    return REUSING_KINDS[kind]


def start_snapshot(plant: PlantFMU) -> bytes:
    """Return every Real, Integer and Boolean variable of the plant now, as raw bytes."""
    fmu, description = plant._fmu, plant.description
    parts = []
    for kind, getter, ctype in SNAPSHOT_TYPES:
        refs = [v.valueReference for v in description.modelVariables
                if v.type == kind and v.causality != "independent"]  # fmt: skip
        if refs:
            count = len(refs)
            values = (ctype * count)()
            vr = (fmi2ValueReference * count)(*refs)
            plant._call(getter, lambda g=getter, r=vr, n=count, v=values:
                        getattr(fmu, g)(fmu.component, r, n, v))  # fmt: skip
            parts.append(ctypes.string_at(values, ctypes.sizeof(values)))
    return b"".join(parts)


class InstanceReusing:
    """Mixin of the plant classes: start from a kept instance, keep it at the end (see above)."""

    def __init__(self, fmu: ResolvedFmu, *args: Any, **kwargs: Any) -> None:
        pool = _POOL.get()  # an empty pool is falsy (len 0): compared with None
        self._pool = pool if pool is not None else process_pool()
        self._key = fmu_key(fmu, self.interface)
        self._kept: KeptFmu | None = None
        self._reference: tuple[bytes, dict] | None = None
        self._spoiled = False  # an FMI call failed: released as cold, never kept
        super().__init__(fmu, *args, **kwargs)

    def _extract(self) -> None:
        # Taken here, inside the set-up that closes the plant on any error: never lost.
        self._kept = self._pool.take(self._key)
        if self._kept is None:
            super()._extract()
        else:
            self._unzipdir = self._kept.unzipdir

    def _new_instance(self) -> None:
        kept = self._kept
        if kept is None:
            super()._new_instance()
            return
        self._fmu, self._callbacks, self._log_key = kept.fmu, kept.callbacks, kept.log_key
        LOG_SINKS[kept.log_key] = self.log  # the instance's messages are this run's now
        self._bind(kept.fmu)
        self._c = kept.fmu.component

    def _initialize(self, parameters: dict) -> None:
        super()._initialize(parameters)
        if self._kept is None:  # a fresh instance: its start is the reference
            self._reference = (start_snapshot(self), parameters)

    def _failure(self, function: str, what: str) -> Any:
        self._spoiled = True
        return super()._failure(function, what)

    def _release(self) -> None:
        if self._kept is not None and self._fmu is None:  # failed before it was adopted
            release_kept(self._kept)
        usable = self._kept is not None or self._reference is not None
        if self._spoiled or self._fatal or self._fmu is None or self._c is None or not usable:
            super()._release()  # as cold: nothing of a failed instance is kept
            return
        kept = self._kept or KeptFmu(self._key, self._unzipdir, self._fmu, self._callbacks,
                                     self._log_key, *self._reference)  # fmt: skip
        LOG_SINKS[kept.log_key] = kept.log
        self._fmu = self._c = None
        self._unzipdir = None
        try:
            renewed = renew(self, kept)
        except Exception:  # noqa: BLE001 - an FMU failing its reset runs cold from now on
            renewed = False
        if renewed:
            self._pool.keep(kept)
        else:
            self._pool.refuse(kept.key)
            release_kept(kept)


def renew(plant: PlantFMU, kept: KeptFmu) -> bool:
    """Make `kept`'s instance ready for a new run; return whether it checked out.

    Terminates the run's instance, renews it (:data:`RESET`, falling back to
    :data:`REINSTANTIATE`), initializes it with the reference parameters and
    compares every variable with the reference start; on a match, renews it
    once more for the next run, which sets its own parameters.
    """
    fmu = kept.fmu
    plant._fmu, plant._c = fmu, fmu.component
    plant._call("fmi2Terminate", fmu.terminate)
    for renewal in (kept.renewal, REINSTANTIATE):
        renew_instance(plant, kept, renewal)
        plant._initialize(kept.parameters)
        if start_snapshot(plant) == kept.reference:
            plant._call("fmi2Terminate", fmu.terminate)
            renew_instance(plant, kept, renewal)
            kept.renewal = renewal
            plant._fmu = plant._c = None
            return True
        plant._call("fmi2Terminate", fmu.terminate)
    plant._fmu = plant._c = None
    return False


def renew_instance(plant: PlantFMU, kept: KeptFmu, renewal: str) -> None:
    """Return the instance to its state after instantiation: fmi2Reset, or free and instantiate."""
    fmu = kept.fmu
    if renewal == RESET:
        plant._call("fmi2Reset", fmu.reset)
    else:
        fmu.fmi2FreeInstance(fmu.component)
        fmu.component = None
        plant._call("fmi2Instantiate", lambda: fmu.instantiate(callbacks=kept.callbacks))
    plant._c = fmu.component


class ReusingCoSimulationPlant(InstanceReusing, CoSimulationPlant):
    """A co-simulation plant started from a kept instance when there is one."""


class ReusingModelExchangePlant(InstanceReusing, ModelExchangePlant):
    """A model-exchange plant started from a kept instance when there is one."""


REUSING_KINDS: dict[type, type[PlantFMU]] = {
    CoSimulationPlant: ReusingCoSimulationPlant,
    ModelExchangePlant: ReusingModelExchangePlant,
}
