"""Is the mapping plausible?  The identified plant held against stated priors.

Each check is ``ok``, ``flag`` (the mapping is probably wrong, and how) or
``unknown`` (the experiments cannot say).  The priors, for a manipulator with
revolute joints driven in joint torque:

- **start pose**: the pose set through ``plant.start_positions`` is the pose
  read through ``plant.positions`` (their scales agree);
- **first second**: released at rest from its start pose, no joint turns more
  than :data:`RELEASE_RANGE` (two turns) in the first second;
- **gravity per unit of q**: a revolute joint's gravity torque is a sum of
  sinusoids of joint angles in radians, so over a grid a quarter turn apart it
  changes by about 2/pi of its largest value per radian (a single sinusoid:
  exactly 2/pi); below :data:`GRAVITY_SLOPE_MIN` the unit of q is too fine by the
  factor (2/pi) / slope: 57.3 for degrees read as radians, N for a motor angle
  read without its gear ratio N;
- **gear**: an FMU parameter named like a gear ratio N != 1 is accounted for
  by the input scale (1/N for a motor-torque input);
- **gain window**: the inertia range the scenario states (``design.inertia_range``)
  is within a factor :data:`STATED_FACTOR` of the identified one; the window
  [K_min, K_max(h)] of the scenario's gains over the identified range is open
  and reachable under a stated ``controller.deployment.gain_bound``; the arm can
  hold itself within the deployment's ``u_max``.  The command's unit cannot be
  seen from the FMU (an arm with M/N and G/N moves the same), so only these
  stated values or the FMU's own gear parameters can reveal a factor left out.
"""

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from fmu_ctrl.analysis.scenario_design import scenario_gain_bounds
from fmu_ctrl.fmu.mapping_hints import GearParameter, scale_includes_gear
from fmu_ctrl.identify.estimate import PoseResponse
from fmu_ctrl.identify.run import Identification
from fmu_ctrl.scenario.scenario import Scenario

RAD_PER_DEG = math.pi / 180.0
RELEASE_RANGE = 4.0 * math.pi  # rad in the first second
GRAVITY_SLOPE_MIN = 0.1  # per rad, against 2/pi for a sinusoid over a quarter-turn grid
SINUSOID_SLOPE = 2.0 / math.pi
START_POSE_TOLERANCE = 0.01  # relative
STATED_FACTOR = 1.5


@dataclass(frozen=True)
class Check:
    """One plausibility check: its name, ``ok``/``flag``/``unknown`` and one line on it."""

    name: str
    verdict: str
    text: str


def factor_words(factor: float, where: str) -> str:
    """Return what a unit factor of `factor` probably is, for a flag's text."""
    if abs(factor / (1.0 / RAD_PER_DEG) - 1.0) < 0.1:
        return f"degrees read as radians in {where} (scale {RAD_PER_DEG:.6g})"
    return f"a factor of about {factor:.3g} left out of {where}'s scale (a gear ratio?)"


def start_pose_check(responses: Sequence[PoseResponse]) -> Check:
    """Check that the pose set equals the pose read: their scales agree."""
    set_ = np.array([r.pose for r in responses])
    read = np.array([r.measured for r in responses])
    usable = np.abs(set_) > 0.1
    if not usable.any():
        return Check("start pose", "unknown", "no grid pose away from 0")
    ratio = float(np.median(read[usable] / set_[usable]))
    if abs(ratio - 1.0) <= START_POSE_TOLERANCE:
        return Check("start pose", "ok", "the pose set is the pose read")
    factor = ratio if abs(ratio) >= 1.0 else 1.0 / ratio
    where = "plant.positions" if abs(ratio) >= 1.0 else "plant.start_positions"
    return Check(
        "start pose", "flag",
        f"q(0) read = {ratio:.4g} x the pose set: {factor_words(abs(factor), where)}",
    )  # fmt: skip


def release_check(release: np.ndarray, period: float) -> Check:
    """Check the first second of the released arm against :data:`RELEASE_RANGE`."""
    spans = release.max(axis=0) - release.min(axis=0)
    worst = int(np.argmax(spans))
    span = float(spans[worst])
    seconds = (len(release) - 1) * period
    text = f"q{worst + 1} spans {span:.4g} rad in the first {seconds:.3g} s released at rest"
    if not math.isfinite(span):
        return Check("first second", "flag", "the released arm's q is not finite")
    if span <= RELEASE_RANGE:
        return Check("first second", "ok", text)
    guess = " (degrees read as radians?)" if span * RAD_PER_DEG <= RELEASE_RANGE else ""
    return Check("first second", "flag", f"{text}: more than two turns{guess}")


def gravity_slope(responses: Sequence[PoseResponse]) -> tuple[float, float]:
    """Return (largest |dG_i/dq_j| between grid neighbours / largest |G|, largest |G|)."""
    measured = np.array([r.measured for r in responses])
    torques = np.array([r.gravity_torque for r in responses])
    largest = float(np.max(np.abs(torques)))
    slope = 0.0
    for a in range(len(responses)):
        for b in range(a + 1, len(responses)):
            step = measured[b] - measured[a]
            moved = np.flatnonzero(np.abs(step) > 1e-9 * (1.0 + np.abs(measured[a])))
            if len(moved) != 1:  # neighbours along one joint only
                continue
            change = np.max(np.abs(torques[b] - torques[a])) / abs(step[moved[0]])
            slope = max(slope, float(change))
    return (slope / largest if largest > 0.0 else math.nan), largest


def gravity_check(responses: Sequence[PoseResponse]) -> Check:
    """Check gravity's change per unit of q against a revolute joint's (see the module)."""
    slope, largest = gravity_slope(responses)
    if not largest > 0.0 or not math.isfinite(slope):
        return Check("gravity per unit of q", "unknown", "no gravity torque measured")
    text = f"|dG/dq| up to {slope:.3g} x max |G| per unit of q (revolute: ~{SINUSOID_SLOPE:.2f})"
    if slope >= GRAVITY_SLOPE_MIN:
        return Check("gravity per unit of q", "ok", text)
    factor = SINUSOID_SLOPE / slope  # the unit's factor only if the grid spans a real turn
    return Check(
        "gravity per unit of q", "flag",
        f"{text}: q's unit is about {factor:.3g} x too fine for radians: degrees read as "
        f"radians (scale {RAD_PER_DEG:.6g})? a motor angle without its gear ratio?",
    )  # fmt: skip


def gear_check(scenario: Scenario, gears: Sequence[GearParameter]) -> Check:
    """Check that each gear-ratio parameter of the FMU is in some input's scale."""
    if not gears:
        return Check("gear", "unknown", "no parameter named like a gear ratio")
    scales = [s.scale for s in scenario.plant.inputs]
    missing = [g for g in gears if not any(scale_includes_gear(s, g) for s in scales)]
    if not missing:
        return Check("gear", "ok", "the input scales include the gear ratios")
    named = ", ".join(f"{g.name} = {g.ratio:g}" for g in missing)
    return Check(
        "gear", "flag",
        f"plant.inputs scales ({', '.join(f'{s:g}' for s in scales)}) leave out {named}: "
        f"a motor-torque input takes u / ratio (scale {1.0 / missing[0].ratio:.6g})",
    )  # fmt: skip


def stated_range_check(scenario: Scenario, identified: tuple[float, float]) -> Check:
    """Check a stated ``design.inertia_range`` against the identified one."""
    stated = scenario.inertia_range
    if stated is None:
        return Check(
            "stated inertia range", "unknown", "the scenario states no design.inertia_range"
        )
    factors = [s / i for s, i in zip(stated, identified, strict=True)]
    text = (f"design.inertia_range [{stated[0]:.4g}, {stated[1]:.4g}] is "
            f"{factors[0]:.3g} / {factors[1]:.3g} x the identified one")  # fmt: skip
    if all(1.0 / STATED_FACTOR <= f <= STATED_FACTOR for f in factors):
        return Check("stated inertia range", "ok", text)
    factor = math.sqrt(factors[0] * factors[1])
    return Check("stated inertia range", "flag", f"{text}: {factor_words(factor, 'plant.inputs')}")


def holding_check(scenario: Scenario, responses: Sequence[PoseResponse]) -> Check:
    """Check that the deployment's u_max can hold the arm against gravity at every grid pose."""
    deployment = scenario.controller.deployment
    if deployment is None or deployment.u_max is None:
        return Check("holding torque", "unknown", "no controller.deployment.u_max to compare")
    need = np.max(np.abs([r.gravity_torque for r in responses]), axis=0)
    short = [i for i, (g, u) in enumerate(zip(need, deployment.u_max, strict=True)) if g > u]
    text = "holding the arm takes up to " + ", ".join(f"{g:.4g}" for g in need)
    if not short:
        return Check("holding torque", "ok", f"{text}, within u_max")
    where = f"above u_max on joint {short[0] + 1} (a gear counted twice in plant.inputs?)"
    return Check("holding torque", "flag", f"{text}: {where}")


def gain_window_check(scenario: Scenario, identified: tuple[float, float]) -> Check:
    """Check the gain window of the scenario's gains over the identified range.

    The window must be open (K_min below K_max(h) in sampled mode), and a bound
    the scenario states on K (``controller.deployment.gain_bound``) must reach K_min.
    """
    from dataclasses import replace

    from fmu_ctrl.exceptions import InputError

    try:
        bounds = scenario_gain_bounds(replace(scenario, inertia_range=identified))
    except InputError as exc:
        return Check("gain window", "unknown", str(exc))
    if bounds.k_min is None:
        return Check("gain window", "unknown", bounds.note or "no constant gain stabilises")
    k_max = math.inf if bounds.k_max is None else bounds.k_max
    upper = "no K_max (continuous mode)" if bounds.k_max is None else f"K_max(h) = {k_max:.4g}"
    text = f"K_min = {bounds.k_min:.4g}, {upper} for the scenario's gains"
    if not bounds.k_min < k_max:
        return Check("gain window", "flag", f"{text}: empty (m- tiny against m+: a unit error?)")
    deployment = scenario.controller.deployment
    bound = deployment.gain_bound if deployment is not None else None
    if bound is not None and bound < bounds.k_min:
        return Check("gain window", "flag", f"{text}: controller.deployment.gain_bound "
                     f"{bound:g} is below K_min (a factor in plant.inputs' scale?)")  # fmt: skip
    return Check("gain window", "ok", text)


def mapping_checks(
    scenario: Scenario, found: Identification, gears: Sequence[GearParameter]
) -> list[Check]:
    """Return every plausibility check of the mapping, in the module's order."""
    return [
        start_pose_check(found.responses),
        release_check(found.release, found.bench.period),
        gravity_check(found.responses),
        gear_check(scenario, gears),
        stated_range_check(scenario, found.inertia_range),
        gain_window_check(scenario, found.inertia_range),
        holding_check(scenario, found.responses),
    ]
