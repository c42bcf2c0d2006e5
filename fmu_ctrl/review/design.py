"""The inputs of a design review, gathered from a scenario or the command line.

The review itself (:mod:`fmu_ctrl.review.stability`) needs constant PID gains, an
inertia range [m-, m+] and, for a sampled controller, the period h.  This
module finds them: the linked gains from the scenario's controller, the
inertia range from the built-in arm's mass matrix (its one description in
:mod:`fmu_ctrl.builtin.arm_catalogue`) or from the scenario's
``design.inertia_range``, the period from ``simulation.period`` in sampled mode;
and which control directions kappa the scenario's controller covers
(:mod:`fmu_ctrl.analysis.direction_coverage`), against the plant's kappa when
the scenario knows it (a built-in arm).
"""

import hashlib
import io
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from types import MappingProxyType

import numpy as np

from fmu_ctrl.analysis.direction_coverage import COVERED_SETS, covered
from fmu_ctrl.analysis.gain_window import continuous_window, sampled_window
from fmu_ctrl.analysis.switch_detectability import wrong_sign_detectability
from fmu_ctrl.builtin.arm_catalogue import arm_model
from fmu_ctrl.controllers.deployment import enforced_gain_bound
from fmu_ctrl.exceptions import InputError
from fmu_ctrl.review.stability import Check, GainReview, PIDGains, linked_gains
from fmu_ctrl.scenario.scenario import BUILTIN_DEFAULT_MODEL, Scenario, load_scenario

#: Points per relative joint angle over [-pi, pi] at which M(q) is evaluated, by
#: the number of relative angles (n - 1): 0.1 degree apart for two links, 1 degree
#: for three, 10 degrees beyond (a grid of n - 1 dimensions).  For the paper's arm
#: both extreme eigenvalues are at q2 = 0, which is on every grid (odd counts), as
#: are +-pi; a grid rather than that formula keeps other parameters honest.
GRID_POINTS = {1: 3601, 2: 361}
GRID_POINTS_BEYOND = 37


def joint_angle_grid(n_links: int) -> np.ndarray:
    """Return the grid of joint angles, shape (points, n), q_1 = 0 (M does not depend on it)."""
    relative = n_links - 1
    axis = np.linspace(-math.pi, math.pi, GRID_POINTS.get(relative, GRID_POINTS_BEYOND))
    mesh = np.meshgrid(*([axis] * relative), indexing="ij")
    angles = [np.zeros(mesh[0].size)] + [m.ravel() for m in mesh]
    return np.stack(angles, axis=-1)


def builtin_inertia_range(
    parameters: Mapping[str, float], model: str = BUILTIN_DEFAULT_MODEL
) -> tuple[float, float]:
    """Return (m-, m+): the extreme eigenvalues of a built-in arm's M(q) over its joint angles.

    Parameters
    ----------
    parameters : mapping
        FMI parameter values of the plant (others are ignored); the arm's
        defaults (:mod:`fmu_ctrl.builtin.arm_catalogue`) fill any that are missing.
    model : str, optional
        The built-in arm (``TwoLinkArm`` by default).

    Returns
    -------
    (float, float)

    Raises
    ------
    InputError
        If the parameters make M(q) not positive definite somewhere.
    """
    arm = arm_model(model)
    eigenvalues = np.linalg.eigvalsh(arm.mass_matrix(joint_angle_grid(arm.n_links), parameters))
    low, high = float(eigenvalues.min()), float(eigenvalues.max())
    if not low > 0.0:
        raise InputError("the plant parameters make M(q) not positive definite")
    return low, high


def checked_inertia_range(low: float, high: float) -> tuple[float, float]:
    """Return (m-, m+) after checking 0 < m- <= m+, both finite.

    Raises
    ------
    InputError
    """
    if not (math.isfinite(low) and math.isfinite(high) and 0.0 < low <= high):
        raise InputError(f"inertia range must satisfy 0 < MMIN <= MMAX, got {low:g} {high:g}")
    return low, high


def scenario_inertia_range(scenario: Scenario) -> tuple[float, float] | None:
    """Return the scenario's inertia range: its ``design.inertia_range``, else the built-in arm's.

    Returns
    -------
    (float, float) or None
        None for a vendor FMU without ``design.inertia_range``.
    """
    if scenario.inertia_range is not None:
        return scenario.inertia_range
    model = scenario.plant.builtin_model
    if model is not None:
        return builtin_inertia_range(scenario.plant.parameters, model)
    return None


def scenario_period(scenario: Scenario) -> float | None:
    """Return the controller period h of a sampled-mode scenario, None in continuous mode."""
    if scenario.simulation.mode != "sampled":
        return None
    # Sampled mode and its period arrive with another change; read it tolerantly.
    period = getattr(scenario.simulation, "period", None)
    return float(period) if period is not None else None


def scenario_gains(scenario: Scenario) -> PIDGains:
    """Return the linked constant gains of the scenario's controller (K plays k_Delta's part)."""
    return linked_gains(*scenario_linked_gains(scenario))


@dataclass(frozen=True)
class GainBounds:
    """K_min and K_max(h) of a scenario's design, for judging a run's K(t).

    Attributes
    ----------
    k_min : float or None
        None when the inertia range is unknown or no gain stabilises.
    k_max : float or None
        None in continuous mode (no upper bound) or when unknown.
    note : str
        Why a bound is missing, ``""`` otherwise.
    """

    k_min: float | None
    k_max: float | None
    note: str = ""


def scenario_gain_bounds(scenario: Scenario) -> GainBounds:
    """Return the gain window a scenario's design should keep K(t) in.

    Computed with numpy alone (:mod:`fmu_ctrl.analysis.gain_window`): every ``simulate``
    writes it into summary.json, and python-control would cost more than the run.

    Parameters
    ----------
    scenario : Scenario

    Returns
    -------
    GainBounds
    """
    if scenario.controller.type == "computed_torque":
        return GainBounds(None, None, "computed_torque has no linked PID gains")
    inertia = scenario_inertia_range(scenario)
    if inertia is None:
        return GainBounds(None, None, "inertia range unknown: set design.inertia_range")
    gains = scenario_gains(scenario)
    continuous = continuous_window(inertia, gains)
    period = scenario_period(scenario)
    if period is None:
        return GainBounds(continuous.k_min, None)
    sampled = sampled_window(inertia, gains, period, scenario.simulation.one_sample_delay)
    return GainBounds(continuous.k_min, sampled.k_max)


@dataclass(frozen=True)
class DesignRequest:
    """What a design review reviews, and where each input came from.

    Attributes
    ----------
    name : str
        The scenario's name, or ``"command-line"``.
    content_hash : str
        The scenario's content hash, or the sha256 of the command-line inputs.
    gains : PIDGains
    inertia_range : (float, float)
    period : float or None
    sources : mapping of str to str
        For ``"gains"``, ``"inertia"``, ``"period"`` and ``"delay"``: where the value came from.
    delay : bool
        Review the sampled loop with the one-sample computation delay
        (``simulation.one_sample_delay`` or ``--one-sample-delay``).
    direction : DirectionReview or None
        Which kappa the controller covers, and the plant's kappa when known.
    """

    name: str
    content_hash: str
    gains: PIDGains
    inertia_range: tuple[float, float]
    period: float | None
    sources: Mapping[str, str]
    delay: bool = False
    direction: "DirectionReview | None" = None


def design_request(
    scenario_path: Path | Scenario | None = None,
    gamma: float | None = None,
    k_delta: float | None = None,
    unlinked: tuple[float, float, float] | None = None,
    inertia: tuple[float, float] | None = None,
    period: float | None = None,
    delay: bool = False,
) -> DesignRequest:
    """Gather a review's inputs: a scenario, overridden by whatever the command line gives.

    Parameters
    ----------
    scenario_path : Path or Scenario, optional
        Scenario file (or the scenario, loaded already); without it the gains must be given.
    gamma, k_delta : float, optional
        Linked gains; each overrides the scenario's.
    unlinked : (k_p, k_i, k_d), optional
        Gains given separately, instead of (gamma, k_delta).
    inertia : (m-, m+), optional
        Overrides the scenario's or the built-in arm's inertia range.
    period : float, optional
        Controller period h; overrides the scenario's ``simulation.period``.
    delay : bool, optional
        ``--one-sample-delay``: review with the delay whatever the scenario says.

    Returns
    -------
    DesignRequest

    Raises
    ------
    InputError
        For missing, conflicting or out-of-range inputs (ScenarioError for the file).
    """
    scenario = scenario_path
    if scenario_path is not None and not isinstance(scenario_path, Scenario):
        scenario = load_scenario(scenario_path)
    gains, gain_source = requested_gains(scenario, gamma, k_delta, unlinked)
    inertia_range, inertia_source = requested_inertia(scenario, inertia)
    if period is not None:
        if not (math.isfinite(period) and period > 0.0):
            raise InputError(f"--period must be a finite number > 0, got {period:g}")
        period_source = "--period"
    elif scenario is not None and scenario_period(scenario) is not None:
        period, period_source = scenario_period(scenario), "scenario simulation.period"
    else:
        period_source = "continuous controller"
    delay, delay_source = requested_delay(scenario, delay)
    sources = MappingProxyType(
        {"gains": gain_source, "inertia": inertia_source, "period": period_source,
         "delay": delay_source}
    )  # fmt: skip
    if scenario is not None:
        name, digest = scenario.name, scenario.content_hash
    else:
        name, digest = "command-line", inputs_hash(gains, inertia_range, period, delay)
    direction = with_detectability(direction_review(scenario), scenario, inertia_range, period)
    return DesignRequest(name, digest, gains, inertia_range, period, sources, delay, direction)


def requested_delay(scenario: Scenario | None, delay: bool) -> tuple[bool, str]:
    """Return whether the sampled loop has the one-sample delay, and where that came from."""
    if delay:
        return True, "--one-sample-delay"
    if scenario is not None and scenario.simulation.one_sample_delay:
        return True, "scenario simulation.one_sample_delay"
    return False, "none (simulation.one_sample_delay or --one-sample-delay adds it)"


def requested_gains(
    scenario: Scenario | None,
    gamma: float | None,
    k_delta: float | None,
    unlinked: tuple[float, float, float] | None,
) -> tuple[PIDGains, str]:
    """Return the gains to review and where they came from."""
    if unlinked is not None:
        if gamma is not None or k_delta is not None:
            raise InputError("give either --gamma/--k-delta or --kp/--ki/--kd, not both")
        k_p, k_i, k_d = unlinked
        if not all(math.isfinite(v) for v in unlinked) or not k_d > 0.0:
            raise InputError("--kp, --ki, --kd must be finite and --kd > 0")
        return PIDGains(k_p=k_p, k_i=k_i, k_d=k_d), "--kp/--ki/--kd (unlinked)"
    if scenario is None and (gamma is None or k_delta is None):
        raise InputError("give a scenario, or --gamma and --k-delta, or --kp, --ki and --kd")
    given = scenario_linked_gains(scenario) if scenario is not None else None
    g = gamma if gamma is not None else given[0]  # type: ignore[index]
    k = k_delta if k_delta is not None else given[1]  # type: ignore[index]
    if not (math.isfinite(g) and math.isfinite(k) and k > 0.0):
        raise InputError("--gamma must be finite and --k-delta finite and > 0")
    overridden = [flag for flag, v in (("--gamma", gamma), ("--k-delta", k_delta)) if v is not None]
    if scenario is None:
        source = "--gamma/--k-delta"
    elif overridden:
        source = f"scenario controller, {' and '.join(overridden)} from the command line"
    else:
        source = "scenario controller"
    if scenario is not None and scenario.controller.gains is None:
        source += f" ({scenario.controller.type}: k_Delta is its gain K)"
    return linked_gains(g, k), source


def scenario_linked_gains(scenario: Scenario) -> tuple[float, float]:
    """Return (gamma, k_Delta) of the scenario's linked PID (a fixed or switched gain K is k_Delta).

    Raises
    ------
    InputError
        For a controller without linked PID gains (computed torque).
    """
    controller = scenario.controller
    if controller.switching is not None:
        return controller.switching.gamma, controller.switching.gain
    if controller.gains is not None:
        return controller.gains.gamma, controller.gains.k_delta
    values = controller.baseline.values if controller.baseline is not None else {}
    if "gamma" in values and "gain" in values:
        return float(values["gamma"]), float(values["gain"])
    raise InputError(
        f"{scenario.source}: controller.type {controller.type} has no linked PID gains to "
        "review: give --kp, --ki and --kd"
    )


@dataclass(frozen=True)
class DirectionReview:
    """Which control directions kappa the reviewed controller covers.

    Attributes
    ----------
    controller : str
        The controller type (``nussbaum_pid`` for gains from the command line).
    covers : str
        The kappa it covers, in words.
    kappa : tuple of tuple of float, or None
        The plant's kappa when the scenario knows it (a built-in arm), else None.
    covered : bool or None
        Whether it covers that kappa; None when kappa is unknown.
    reason : str
        Why (one line), or the note for an unknown kappa.
    """

    controller: str
    covers: str
    kappa: tuple[tuple[float, ...], ...] | None
    covered: bool | None
    reason: str
    detectable: bool | None = None
    detectability: str = ""


#: The note for a kappa the review does not know (a vendor FMU, gains without a scenario).
UNKNOWN_KAPPA_NOTE = (
    "kappa unknown to the review ({why}): mixed joint directions (a motor wired reversed, "
    "a gear mounted the other way) need the per-joint controller, "
    'controller.type "sign_switching_pid"'
)


def direction_review(scenario: Scenario | None) -> DirectionReview | None:
    """Return what the scenario's controller covers and, for a known kappa, whether it covers it.

    Returns
    -------
    DirectionReview or None
        None for a controller type with no coverage rule.
    """
    kind = scenario.controller.type if scenario is not None else "nussbaum_pid"
    if kind not in COVERED_SETS:
        return None
    kappa = scenario_kappa(scenario) if scenario is not None else None
    if kappa is None:
        why = "a vendor FMU" if scenario is not None else "gains without a scenario"
        note = UNKNOWN_KAPPA_NOTE.format(why=why)
        return DirectionReview(kind, COVERED_SETS[kind], None, None, note)
    baseline = scenario.controller.baseline  # type: ignore[union-attr]
    direction = baseline.direction if baseline is not None else None
    verdict = covered(kappa, kind, direction, name="plant.kappa")
    return DirectionReview(kind, COVERED_SETS[kind], kappa, verdict.covered, verdict.reason)


def scenario_kappa(scenario: Scenario) -> tuple[tuple[float, ...], ...] | None:
    """Return the built-in arm's kappa (its ``kappa[i,j]`` parameters, I by default), else None."""
    if scenario.plant.builtin_model is None:
        return None
    parameters, n = scenario.plant.parameters, scenario.joints
    rows = range(1, n + 1)
    return tuple(
        tuple(float(parameters.get(f"kappa[{i},{j}]", float(i == j))) for j in rows) for i in rows
    )


def with_direction_check(review: GainReview, request: DesignRequest) -> GainReview:
    """Return `review` with the direction checks appended where they apply.

    ``controller_covers_kappa`` when the plant's kappa is known;
    ``wrong_sign_detectable`` for the sign-switching PID.
    """
    direction = request.direction
    checks = []
    if direction is not None and direction.covered is not None:
        checks.append(Check("controller_covers_kappa", direction.covered))
    if direction is not None and direction.detectable is not None:
        checks.append(Check("wrong_sign_detectable", direction.detectable))
    return replace(review, checks=(*review.checks, *checks)) if checks else review


def with_detectability(
    direction: DirectionReview | None,
    scenario: Scenario | None,
    inertia_range: tuple[float, float],
    period: float | None,
) -> DirectionReview | None:
    """Return `direction` with whether the sign-switching PID's monitor sees a wrong sign.

    The gain that acts is K, or the gain guard's bound when the scenario's
    deployment layer has one and it is lower (sampled mode).
    """
    switching = scenario.controller.switching if scenario is not None else None
    if direction is None or switching is None:
        return direction
    gain = min(switching.gain, guarded_gain_bound(scenario, period))
    kappa = direction.kappa
    kappa_min = min(abs(kappa[i][i]) for i in range(len(kappa))) if kappa is not None else 1.0
    logic = switching.logic
    result = wrong_sign_detectability(gain, switching.gamma, inertia_range[1], kappa_min,
                                      logic.ratio, logic.time_constant)  # fmt: skip
    assumed = "" if kappa is not None else ", assuming |kappa_ii| >= 1 in the mapped units"
    text = (
        f"a wrong sign of the heaviest joint grows at about {result.growth_rate:.3g}/s "
        f"(K = {gain:.4g}, m+ = {inertia_range[1]:.4g}{assumed}); the monitor needs "
        f"{result.needed_rate:.3g}/s (docs/theory.md §11.4)"
    )
    if not result.detectable:
        text += ": raise K within the window, the rate, or controller.switching.time_constant"
    return replace(direction, detectable=result.detectable, detectability=text)


def guarded_gain_bound(scenario: Scenario, period: float | None) -> float:
    """Return the gain guard's bound on K for a sampled deployment (inf when none applies).

    ``margin * K_max(h)`` with K_max(h) of the scenario's window, as the layer computes it.
    """
    deployment = scenario.controller.deployment
    if deployment is None or period is None:
        return math.inf
    return enforced_gain_bound(deployment, scenario_gain_bounds(scenario).k_max)


def requested_inertia(
    scenario: Scenario | None, inertia: tuple[float, float] | None
) -> tuple[tuple[float, float], str]:
    """Return the inertia range to review and where it came from."""
    if inertia is not None:
        return checked_inertia_range(*inertia), "--inertia"
    if scenario is None:
        return builtin_inertia_range({}), "built-in arm (docs/theory.md §3.3): eigenvalues of M(q2)"
    if scenario.inertia_range is not None:
        return checked_inertia_range(*scenario.inertia_range), "scenario design.inertia_range"
    model = scenario.plant.builtin_model
    if model is not None:
        return (
            builtin_inertia_range(scenario.plant.parameters, model),
            f"built-in {model} with the scenario's parameters: eigenvalues of M(q)",
        )
    raise InputError(
        f"{scenario.source}: plant.fmu is a vendor FMU: give --inertia MMIN MMAX "
        "or design.inertia_range in the scenario"
    )


def inputs_hash(
    gains: PIDGains,
    inertia_range: tuple[float, float],
    period: float | None,
    delay: bool = False,
) -> str:
    """Return the sha256 of the reviewed inputs' canonical JSON (a review without a scenario)."""
    document = {
        "gains": {"k_p": gains.k_p, "k_i": gains.k_i, "k_d": gains.k_d},
        "inertia_range": list(inertia_range),
        "period": period,
    }
    if delay:  # only then: the hashes of reviews without it stay what they were
        document["one_sample_delay"] = True
    canonical = json.dumps(document, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(canonical.encode("ascii")).hexdigest()


#: Largest results.csv that --k-eff reads, bytes.
MAX_RESULTS_BYTES = 1 << 30


def recorded_gain_trace(path: Path) -> tuple[str, np.ndarray, np.ndarray]:
    """Read the ``time`` and ``K_eff`` columns of a results.csv written by ``fmu-ctrl simulate``.

    Parameters
    ----------
    path : Path

    Returns
    -------
    (str, ndarray, ndarray)
        The file name, the times and K(t).

    Raises
    ------
    InputError
        If the file is missing, unreadable or lacks the columns.
    """
    from fmu_ctrl.files import FileRefused, read_regular_file

    try:  # a regular file, bounded: never a device, a FIFO or a /proc file that never ends
        text = read_regular_file(path, MAX_RESULTS_BYTES).decode("utf-8")
    except FileRefused as exc:
        raise InputError(f"{exc} (--k-eff takes a results.csv)") from None
    except UnicodeDecodeError as exc:
        raise InputError(f"{path}: not a results.csv: {exc}") from None
    first, _, rest = text.partition("\n")
    header = [name.strip().strip('"') for name in first.split(",")]
    try:
        table = np.loadtxt(io.StringIO(rest), delimiter=",", ndmin=2)
    except ValueError as exc:
        raise InputError(f"{path}: not a results.csv: {exc}") from None
    missing = [c for c in ("time", "K_eff") if c not in header]
    if missing or len(table) < 2 or table.shape[1] != len(header):
        what = f"no {' or '.join(missing)} column" if missing else "fewer than two rows"
        raise InputError(f"{path}: not a results.csv of fmu-ctrl simulate: {what}")
    return str(path), table[:, header.index("time")], table[:, header.index("K_eff")]
