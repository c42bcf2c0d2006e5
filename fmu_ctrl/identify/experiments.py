"""Open-loop experiments on the plant FMU through the scenario's mapping.

Every experiment is a fresh instance of the plant, started at rest from a pose
set through the FMU parameters the scenario names (``plant.start_positions``),
driven with a command held constant and read through ``plant.positions``: the
controller's units (rad, and u in the unit the mapping gives it).  Each
instance is advanced sample by sample exactly as a sampled-mode run advances it
(:data:`fmu_ctrl.sim.sampled.HELD_INPUT_PLANTS`), so what is measured is the plant
the controller will see, mapping, interface and solver included.
"""

from collections.abc import Sequence
from dataclasses import dataclass, replace
from types import MappingProxyType

import numpy as np

from fmu_ctrl.exceptions import InputError
from fmu_ctrl.fmu.plant import open_plant
from fmu_ctrl.fmu.preflight import ResolvedFmu, resolve_fmu, variable_by_name
from fmu_ctrl.scenario.scenario import PlantConfig, Scenario, Signal
from fmu_ctrl.sim.sampled import HELD_INPUT_PLANTS

#: Tolerances of the model-exchange integration: the pulses move q by ~1e-4 rad,
#: so the integration error must be far below that (a co-simulation FMU uses its own).
RTOL, ATOL = 1.0e-10, 1.0e-12


@dataclass(frozen=True)
class Bench:
    """What every experiment on one plant shares.

    Attributes
    ----------
    fmu : ResolvedFmu
        The plant, resolved once.
    config : PlantConfig
        The scenario's plant block (its mapping and parameters).
    start : tuple of Signal
        The FMU parameters that set the start pose: parameter = q0 / scale.
    joints : int
    period : float
        Sample time of the experiments, s.
    substeps : int
        doStep calls per sample (co-simulation).
    """

    fmu: ResolvedFmu
    config: PlantConfig
    start: tuple[Signal, ...]
    joints: int
    period: float
    substeps: int = 1


def start_pose_signals(scenario: Scenario) -> tuple[Signal, ...]:
    """Return the parameters that set the start pose: ``plant.start_positions``, or q0[i].

    Raises
    ------
    InputError
        For an FMU file whose scenario names none, or names the wrong number.
    """
    plant, n = scenario.plant, scenario.joints
    signals = plant.start_positions
    if not signals and plant.builtin_model is not None:
        signals = tuple(Signal(f"q0[{i}]") for i in range(1, n + 1))
    if not signals:
        raise InputError(
            f"{scenario.source}: plant.start_positions: name the FMU parameters that set the "
            "start pose (one per joint, with the scale that turns each into rad)"
        )
    if len(signals) != n:
        raise InputError(
            f"{scenario.source}: plant.start_positions: {len(signals)} given, {n} joints"
        )
    return signals


def bench_for(scenario: Scenario) -> Bench:
    """Return the experiment bench of a scenario: its plant resolved, its sample time.

    The sample time is the scenario's ``simulation.period`` in sampled mode (the
    plant as the controller will drive it), else 1 ms.
    """
    simulation = scenario.simulation
    sampled = simulation.mode == "sampled" and simulation.period is not None
    fmu = resolve_fmu(scenario.plant)
    start = start_pose_signals(scenario)
    for i, signal in enumerate(start):  # named here, not as plant.parameters, if one is wrong
        role = f"plant.start_positions[{i}]"
        variable_by_name(fmu.description, signal.name, ("parameter",), role, fmu.path)
    return Bench(
        fmu=fmu,
        config=scenario.plant,
        start=start,
        joints=scenario.joints,
        period=float(simulation.period) if sampled else 1.0e-3,
        substeps=simulation.substeps if sampled else 1,
    )


def pose_parameters(bench: Bench, pose: Sequence[float]) -> dict[str, float]:
    """Return the plant parameters with the start pose set to `pose` (rad)."""
    parameters = dict(bench.config.parameters)
    for signal, q in zip(bench.start, pose, strict=True):
        parameters[signal.name] = float(q) / signal.scale
    return parameters


def response(
    bench: Bench, pose: Sequence[float] | None, u: Sequence[float], samples: int
) -> np.ndarray:
    """Return q at samples 0..`samples` of one fresh instance from `pose` at rest with u held.

    Parameters
    ----------
    bench : Bench
    pose : sequence of float or None
        Start pose, rad (through ``plant.start_positions``); None: the scenario's own.
    u : sequence of float
        The command, in the controller's unit (the mapping scales it).
    samples : int
        Number of periods to run.

    Returns
    -------
    ndarray, shape (samples + 1, n)
        The measured positions through ``plant.positions``, rad.
    """
    parameters = bench.config.parameters if pose is None else pose_parameters(bench, pose)
    config = replace(bench.config, parameters=MappingProxyType(dict(parameters)), recorded=())
    q = np.empty((samples + 1, bench.joints))
    with open_plant(config, bench.joints, "sampled", bench.fmu) as plant:
        held = HELD_INPUT_PLANTS[plant.interface](plant, bench.period, bench.substeps, RTOL, ATOL)
        held.apply(list(u))
        q[0] = plant.read_outputs()[: bench.joints]
        for k in range(samples):
            held.advance(k * bench.period)
            q[k + 1] = plant.read_outputs()[: bench.joints]
    return q
