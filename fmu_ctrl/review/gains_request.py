"""The request of ``fmu-ctrl check-gains``: what its design review reviews, and from where.

:func:`design_request` gathers a review's inputs from a scenario (its design:
:mod:`fmu_ctrl.analysis.scenario_design`) overridden by check-gains' options
(``gamma``, ``k_delta``, ``unlinked``, ``inertia``, ``period``, ``delay``), and
records where each came from; which control directions kappa the scenario's
controller covers (:mod:`fmu_ctrl.analysis.direction_coverage`) and, for the
sign-switching PID, whether its monitor sees a wrong sign.  The inputs are the
command line's, so its errors name check-gains' flags (``--gamma``, ``--inertia``...).
"""

import io
import math
from collections.abc import Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from types import MappingProxyType

import numpy as np

from fmu_ctrl.analysis.direction_coverage import COVERED_SETS, covered
from fmu_ctrl.analysis.gains import Check, PIDGains, linked_gains
from fmu_ctrl.analysis.scenario_design import (
    builtin_inertia_range,
    checked_inertia_range,
    guarded_gain_bound,
    scenario_kappa,
    scenario_linked_gains,
    scenario_period,
)
from fmu_ctrl.analysis.switch_detectability import wrong_sign_detectability
from fmu_ctrl.exceptions import InputError
from fmu_ctrl.review.gain_review import GainReview
from fmu_ctrl.scenario.scenario import Scenario, load_scenario
from fmu_ctrl.scenario.strict_json import canonical_sha256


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
    given = linked_gains_to_review(scenario) if scenario is not None else None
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


def linked_gains_to_review(scenario: Scenario) -> tuple[float, float]:
    """Return (gamma, k_Delta) of the scenario's controller; without them, say what to give."""
    try:
        return scenario_linked_gains(scenario)
    except InputError as exc:
        raise InputError(f"{exc}: give --kp, --ki and --kd") from None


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
    return canonical_sha256(document)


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
