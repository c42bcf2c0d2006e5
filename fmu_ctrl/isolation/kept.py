"""Isolation children kept between runs: a sweep worker's runs of one FMU file in one child.

An isolated run (:mod:`fmu_ctrl.isolation.child`) starts a child process, which
extracts, loads and instantiates the FMU, runs once and exits.  A sweep runs
the same FMU many times: a :class:`KeptChild` is started once and runs each
scenario its parent sends it (:func:`fmu_ctrl.isolation.runner.serve_scenarios`),
with the FMU's folder, library and instance kept between runs and reset as a
worker keeps them in its own process (:mod:`fmu_ctrl.fmu.warm`: the reset is
trusted only when every variable after reset and initialization equals the
first fresh instance's, bit for bit; else a fresh instance from the loaded
library; else cold).

Containment is as for one run: each run is watched by the same watchdog, the
child streams the same messages (data only), and a child that dies, hangs,
overruns or sends anything malformed is killed with its process group, that
run is its failed row, and the next run starts a new child.  What differs:
processes an FMU starts live until the child ends (the worker's exit, or a
failed run), not until the run ends, since they may belong to the kept
instance; and a hang or crash in the reset after a run (``fmi2Reset`` and the
re-initialization the check does) fails the run that just ended.

:func:`simulate_kept` is what a sweep worker calls: at most :data:`MAX_CHILDREN`
children per worker process, the least recently used one closed first, all
closed when the process ends.  A Dask worker's threads may run two runs of
one FMU at once: the second starts a child of its own, and only one is kept.
"""

import os
import threading

from fmu_ctrl.fmu.fmi_logging import fmi_settings
from fmu_ctrl.fmu.preflight import ResolvedFmu
from fmu_ctrl.fmu.warm import process_object
from fmu_ctrl.isolation.child import DEFAULT_STALL_TIMEOUT, IsolatedChild
from fmu_ctrl.scenario.scenario import Scenario
from fmu_ctrl.sim.recording import SimulationResult
from fmu_ctrl.sim.status import Progress

#: How many kept children one worker process holds at most.
MAX_CHILDREN = 4


class KeptChild(IsolatedChild):
    """An isolation child that runs many scenarios of one FMU, one after the other.

    Used as :class:`~fmu_ctrl.isolation.child.IsolatedChild` is, but entering
    starts a child that waits for scenarios, and :meth:`run_scenario` may be
    called again as long as :attr:`alive`: a run whose child did not deliver its
    result or error (it died, hung, overran, was interrupted) closes it.

    Parameters
    ----------
    fmu : ResolvedFmu
        The FMU every scenario run here uses, resolved.
    stall_timeout : float
        As for :func:`fmu_ctrl.isolation.child.simulate_isolated`; each run may set its own.
    method : {"fork", "spawn"}, optional
        How to start the child; :func:`~fmu_ctrl.isolation.child.start_method` by default.
    """

    def __init__(
        self,
        fmu: ResolvedFmu,
        stall_timeout: float = DEFAULT_STALL_TIMEOUT,
        method: str | None = None,
    ) -> None:
        super().__init__(None, stall_timeout, method, fmu=fmu)  # type: ignore[arg-type]
        self.runs = 0

    @property
    def alive(self) -> bool:
        """Whether the child is there to take a run."""
        return self.child is not None and self.child.is_alive()

    def child_scenario(self) -> None:
        """Return None: the child waits for each run's scenario."""
        return None

    def go_message(self) -> Scenario:
        """Return the run's scenario (pickled into the child: the parent is fmu-ctrl)."""
        return self.scenario

    def after_run(self, delivered: bool) -> None:
        """Keep the child when it delivered; otherwise kill it (a new one takes the next run)."""
        self.runs += 1
        if not delivered:
            self.close()

    def run_scenario(
        self, scenario: Scenario, stall_timeout: float, progress: Progress | None = None
    ) -> SimulationResult:
        """Run `scenario` in the child under the watchdog; return its result or its rows.

        Raises
        ------
        FmuError, SimulationError
            As :meth:`IsolatedChild.run` does; the child is kept.
        """
        self.scenario, self.stall_timeout = scenario, stall_timeout
        return self.run(progress)


class KeptChildren:
    """One process's kept children, by FMU (thread-safe; see the module docstring)."""

    def __init__(self) -> None:
        self._kept: dict[tuple, KeptChild] = {}
        self._lock = threading.Lock()
        self.pid = os.getpid()
        self.started = 0  # children started, for the tests and the benchmark

    def take(self, key: tuple, fmu: ResolvedFmu, stall_timeout: float) -> KeptChild:
        """Return the kept child of `key` for one run, or a new one, started."""
        with self._lock:
            kept = self._kept.pop(key, None)
        if kept is not None and kept.alive:
            return kept
        if kept is not None:
            kept.close()
        child = KeptChild(fmu, stall_timeout)
        child.__enter__()
        self.started += 1
        return child

    def put(self, key: tuple, child: KeptChild) -> None:
        """Keep `child` for the next run of `key` if it is alive (at most :data:`MAX_CHILDREN`)."""
        closing = []
        with self._lock:
            if child.alive and key not in self._kept:
                self._kept[key] = child
                while len(self._kept) > MAX_CHILDREN:
                    closing.append(self._kept.pop(next(iter(self._kept))))
            else:
                closing.append(child)
        for old in closing:
            old.close()

    def close(self) -> None:
        """Kill every kept child with its process group (each idle, waiting for a run)."""
        with self._lock:
            kept, self._kept = list(self._kept.values()), {}
        for child in kept:
            child.close()


_CHILDREN: list[KeptChildren] = []


def process_children() -> KeptChildren:
    """Return this process's kept children, closed when the process ends."""
    return process_object(_CHILDREN, KeptChildren)


def simulate_kept(
    scenario: Scenario, fmu: ResolvedFmu, key: tuple, stall_timeout: float = DEFAULT_STALL_TIMEOUT
) -> SimulationResult:
    """Run `scenario` isolated, in this process's kept child of its FMU (`key` names it).

    `key` must identify the resolved FMU (file, content, how it was checked);
    the FMI logging in force is added to it.  Returns and raises as
    :func:`fmu_ctrl.isolation.child.simulate_isolated`.
    """
    children = process_children()
    key = (*key, fmi_settings())
    child = children.take(key, fmu, stall_timeout)
    try:
        return child.run_scenario(scenario, stall_timeout)
    finally:
        children.put(key, child)
