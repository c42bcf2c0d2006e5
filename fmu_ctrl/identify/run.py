"""The experiment plan of ``fmu-ctrl identify``: probe, pulses over a pose grid, first second.

1. A probe from the first grid pose with unit pulses sizes the pulses, so that
   each moves the arm by about :data:`~fmu_ctrl.identify.estimate.TARGET_DISPLACEMENT`
   whatever the mapping's unit.
2. From every pose of the grid, a zero-command run and one pulse run per input,
   each a fresh instance: the mobility A and the gravity acceleration there.
3. A zero-command run of one second from the scenario's own start pose: how far
   the arm moves when released, the first of the mapping checks.
"""

from dataclasses import dataclass

import numpy as np

from fmu_ctrl.identify.estimate import (
    PoseResponse,
    inertia_range,
    pose_grid,
    pose_response,
    pulse_sizes,
    window_samples,
)
from fmu_ctrl.identify.experiments import Bench, bench_for, response
from fmu_ctrl.scenario.scenario import Scenario

#: Angles per joint of the default pose grid (pi/2 apart).
DEFAULT_GRID_POINTS = 4
#: The released arm is watched this long, s (the first-second prior).
RELEASE_TIME = 1.0


@dataclass(frozen=True)
class Identification:
    """What the experiments measured.

    Attributes
    ----------
    bench : Bench
    responses : tuple of PoseResponse
        One per grid pose.
    inertia_range : (float, float)
        (m-, m+) of B = kappa^-1 M over the grid, in the command's unit per rad/s^2.
    pulse_sizes : tuple of float
        The pulse on each input, in the command's unit.
    release : ndarray, shape (k, n)
        q over the first second from the scenario's start pose with zero command.
    experiments : int
        FMU instances run.
    """

    bench: Bench
    responses: tuple[PoseResponse, ...]
    inertia_range: tuple[float, float]
    pulse_sizes: tuple[float, ...]
    release: np.ndarray
    experiments: int


def responses_at(bench: Bench, pose: tuple[float, ...], sizes: list[float]) -> PoseResponse:
    """Return the response at `pose`: a zero run and one pulse run per input (fresh instances)."""
    n, samples = bench.joints, window_samples(bench.period)
    times = np.arange(samples + 1) * bench.period
    zero = response(bench, pose, [0.0] * n, samples)
    pulses = [response(bench, pose, list(np.eye(n)[j] * sizes[j]), samples) for j in range(n)]
    return pose_response(pose, times, zero, pulses, sizes)


def identify(scenario: Scenario, grid_points: int = DEFAULT_GRID_POINTS) -> Identification:
    """Run the experiments of ``fmu-ctrl identify`` on the scenario's plant.

    Parameters
    ----------
    scenario : Scenario
    grid_points : int
        Angles per joint of the pose grid (``grid_points ** n`` poses).

    Returns
    -------
    Identification
    """
    bench = bench_for(scenario)
    n = bench.joints
    poses = pose_grid(n, grid_points)
    window = window_samples(bench.period) * bench.period
    probe = responses_at(bench, poses[0], [1.0] * n)
    sizes = pulse_sizes(probe.mobility, window)
    responses = tuple(responses_at(bench, pose, sizes) for pose in poses)
    release = response(bench, None, [0.0] * n, round(RELEASE_TIME / bench.period))
    return Identification(
        bench=bench,
        responses=responses,
        inertia_range=inertia_range(responses),
        pulse_sizes=tuple(sizes),
        release=release,
        experiments=(len(poses) + 1) * (n + 1) + 1,
    )
