"""The one registry of simulation loops, keyed by mode and controller implementation.

:func:`fmu_ctrl.sim.master.simulate` asks :func:`loop_for` which loop runs a
scenario: :data:`LOOPS` maps (``simulation.mode``, implementation) to the
function that runs it, and :func:`implementation` is the one place
``simulation.controller_implementation`` is decided:

============  ==========  ===================================================
mode          implementa  loop
============  ==========  ===================================================
continuous    python      :class:`fmu_ctrl.sim.continuous.ClosedLoop`
continuous    compiled    :class:`fmu_ctrl.sim.continuous_compiled.CompiledClosedLoop`
                          where it applies (see :func:`closed_loop`)
sampled       python      :class:`fmu_ctrl.sim.sampled.SampledRun`
sampled       compiled    :class:`fmu_ctrl.sim.sampled_compiled.CompiledSampledRun`
============  ==========  ===================================================

A new loop is one entry here; every loop takes the same arguments
(:data:`LoopRunner`) and returns a :class:`~fmu_ctrl.sim.recording.SimulationResult`.
"""

import importlib
import sys
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, cast

from fmu_ctrl.compiled.controller import compiler_available, library_path
from fmu_ctrl.exceptions import InputError
from fmu_ctrl.fmu.plant import ModelExchangePlant, PlantFMU
from fmu_ctrl.scenario.scenario import Scenario
from fmu_ctrl.sim.recording import Recorder, SimulationResult
from fmu_ctrl.sim.status import Progress

if TYPE_CHECKING:
    from fmu_ctrl.sim.continuous import ClosedLoop

PYTHON, COMPILED = "python", "compiled"

#: (scenario, plant, controller, recorder, progress) -> the run's result.
LoopRunner = Callable[[Scenario, PlantFMU, Any, Recorder, Progress | None], SimulationResult]


def closed_loop(
    scenario: Scenario, plant: PlantFMU, controller: Any, chosen: str | None = None
) -> "ClosedLoop":
    """Return the ODE of a continuous run: the law in C where it applies and is chosen.

    Parameters
    ----------
    scenario : Scenario
    plant : PlantFMU
        A model-exchange plant.
    controller : object
        The scenario's controller (:func:`fmu_ctrl.sim.master.build_controller`).
    chosen : str, optional
        :data:`COMPILED` or :data:`PYTHON`; :func:`implementation` when not given.

    Returns
    -------
    ClosedLoop
        :class:`~fmu_ctrl.sim.continuous_compiled.CompiledClosedLoop` for the Nussbaum
        PID without deployment layer on a model-exchange plant whose mapping scales
        nothing and that measures its velocities (no filter)
        (:func:`~fmu_ctrl.sim.continuous_compiled.compiled_loop_applies`), when the
        compiled controller is chosen; else :class:`~fmu_ctrl.sim.continuous.ClosedLoop`.
    """
    from fmu_ctrl.sim.continuous import ClosedLoop
    from fmu_ctrl.sim.continuous_compiled import CompiledClosedLoop, compiled_loop_applies

    estimator = scenario.plant.velocity_estimator
    me_plant = cast(ModelExchangePlant, plant)
    if scenario.controller.deployment is not None:  # sampled mode only; the C law has none
        return ClosedLoop(me_plant, controller, scenario.reference, estimator)
    compiled = (chosen or implementation(scenario)) == COMPILED
    if compiled and compiled_loop_applies(plant, controller, estimator is not None):
        return CompiledClosedLoop(me_plant, controller, scenario.reference)
    return ClosedLoop(me_plant, controller, scenario.reference, estimator)


def continuous_runner(chosen: str) -> LoopRunner:
    """Return the continuous-mode loop of implementation `chosen` (:func:`closed_loop`)."""

    def run(
        scenario: Scenario, plant: PlantFMU, controller: Any, recorder: Recorder,
        progress: Progress | None,
    ) -> SimulationResult:  # fmt: skip
        from fmu_ctrl.sim.continuous import ContinuousRun

        loop = closed_loop(scenario, plant, controller, chosen)
        return ContinuousRun(scenario, loop, recorder, progress).result()

    return run


def run_sampled_python(
    scenario: Scenario, plant: PlantFMU, controller: Any, recorder: Recorder,
    progress: Progress | None,
) -> SimulationResult:  # fmt: skip
    """Run sampled mode with the Python controller (:mod:`fmu_ctrl.sim.sampled`)."""
    from fmu_ctrl.sim.sampled import SampledRun

    return SampledRun(scenario, plant, controller, recorder, progress).result()


def run_sampled_in_c(
    scenario: Scenario, plant: PlantFMU, controller: Any, recorder: Recorder,
    progress: Progress | None,
) -> SimulationResult:  # fmt: skip
    """Run sampled mode with the compiled controller (:mod:`fmu_ctrl.sim.sampled_compiled`)."""
    from fmu_ctrl.sim.sampled_compiled import CompiledSampledRun

    return CompiledSampledRun(scenario, plant, controller, recorder, progress).result()


#: The modules each mode's loops import when they run (:func:`import_loop_modules`).
LOOP_MODULES: dict[str, tuple[str, ...]] = {
    "continuous": ("fmu_ctrl.sim.continuous", "fmu_ctrl.sim.continuous_compiled"),
    "sampled": ("fmu_ctrl.sim.sampled", "fmu_ctrl.sim.sampled_compiled"),
}


def import_loop_modules(mode: str) -> None:
    """Import the loop modules of `mode` now rather than when the loop starts.

    An isolation child calls this before its watchdog's stall clock starts, so
    that importing scipy's solvers on a loaded machine is not taken for a stall.
    """
    for name in LOOP_MODULES[mode]:
        importlib.import_module(name)


#: The loops, by (simulation.mode, implementation).
LOOPS: dict[tuple[str, str], LoopRunner] = {
    ("continuous", PYTHON): continuous_runner(PYTHON),
    ("continuous", COMPILED): continuous_runner(COMPILED),
    ("sampled", PYTHON): run_sampled_python,
    ("sampled", COMPILED): run_sampled_in_c,
}


def loop_for(scenario: Scenario) -> LoopRunner:
    """Return the loop that runs `scenario` (its mode, :func:`implementation`).

    Raises
    ------
    BuildError
        For ``controller_implementation: "compiled"`` when the library cannot be built.
    InputError
        For ``"compiled"`` with a feature only the Python controller has.
    """
    return LOOPS[(scenario.simulation.mode, implementation(scenario))]


def implementation(scenario: Scenario) -> str:
    """Return which controller runs: :data:`COMPILED` or :data:`PYTHON`.

    ``"compiled"`` insists (a missing compiler is an error), ``"auto"`` takes it
    when it can be built and else falls back to the Python controller (one line
    on stderr, once per process, says so: no C compiler or no C sources), ``"python"``
    never does.  A feature only the Python controller has (:func:`python_only_feature`)
    is the Python controller under ``"auto"`` and an error under ``"compiled"``.
    """
    choice = scenario.simulation.controller_implementation
    python_only = python_only_feature(scenario)
    if python_only:
        if choice == COMPILED:
            raise InputError(
                f"{scenario.source}: simulation.controller_implementation: 'compiled' has no "
                f"{python_only}; use 'auto' or 'python'"
            )
        return PYTHON
    if choice == COMPILED:
        library_path()  # builds it, or raises BuildError
        return COMPILED
    if choice != "auto":
        return PYTHON
    if compiler_available():
        return COMPILED
    if not _FELL_BACK:
        _FELL_BACK.append(True)
        print(
            "fmu-ctrl: the compiled controller cannot be built here (no C compiler or no C "
            "sources); running the Python controller",
            file=sys.stderr,
        )
    return PYTHON


#: Set once the line of :func:`implementation`'s fallback was written.
_FELL_BACK: list[bool] = []


def python_only_feature(scenario: Scenario) -> str:
    """Return what of the scenario only the Python path implements, or ``""``."""
    kind, mode = scenario.controller.type, scenario.simulation.mode
    if kind == "sign_switching_pid" and mode == "continuous":
        return "sign_switching_pid in continuous mode (its switch events are located in Python)"
    if kind in ("known_sign_pid", "computed_torque") and mode == "continuous":
        return f"{kind} in continuous mode (its C twin is a sampler)"
    if kind not in ("nussbaum_pid", "sign_switching_pid", "known_sign_pid", "computed_torque"):
        return f"controller {kind}"
    if scenario.plant.measurement_noise is not None:
        return "measurement noise (plant.measurement_noise)"
    return ""  # a table reference and a disturbance run in C too (docs/theory.md §12)
