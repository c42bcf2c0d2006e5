"""A trial's score from its runs' rows: the objective, the constraints, the value Optuna is told.

Each run gives the objective's metric from its row (the sweep's row: ``iae``,
``max_abs_u``, ``time_to_track``, ...); a run that did not end ``ok``, or has
no such number (a joint that never settles has no ``time_to_track``), gives
the file's ``penalty`` instead, so a diverged run never looks good.  The
objective is the worst (``max``) or the mean of them over the scenarios.

Constraints, each met when <= 0: the runs not ``ok``, the runs that do not
track, and max |u| over the runs against the limit (``max |u| / limit - 1``).
They are set on the trial as Optuna 5 has it (``Trial.set_constraint``), which
TPE reads (infeasible trials rank behind every feasible one, by total
violation); CMA-ES and random sampling read no constraints, so the value they
are told carries them as a penalty: objective + penalty x total violation.
"""

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from fmu_ctrl.tune.file import TuneFile

#: Constraint names, in the order they are reported.
CONSTRAINTS = ("runs_not_ok", "runs_not_tracking", "max_abs_u_over_limit")
#: Relative slack of the max |u| limit: a command clipped exactly at the limit meets it.
U_LIMIT_SLACK = 1e-9


@dataclass(frozen=True)
class TrialScore:
    """What a trial's runs add up to.

    Attributes
    ----------
    objective : float
        The metric aggregated over the runs (the penalty for a run without it).
    constraints : dict of str to float
        Each constraint the file asks for, met when <= 0.
    metrics : tuple of float
        Each run's metric (or the penalty), in scenario order.
    """

    objective: float
    constraints: dict[str, float]
    metrics: tuple[float, ...]

    @property
    def violation(self) -> float:
        """Return the total violation: the sum of the constraints above zero."""
        return sum(max(value, 0.0) for value in self.constraints.values())

    @property
    def feasible(self) -> bool:
        """Whether every constraint is met."""
        return self.violation == 0.0


def run_metric(row: dict[str, Any], metric: str, penalty: float) -> float:
    """Return a run's metric, or `penalty` when the run is not ok or the number is missing."""
    value = row.get(metric)
    if row.get("status") != "ok" or not isinstance(value, int | float) or isinstance(value, bool):
        return penalty
    return float(value) if math.isfinite(value) else penalty


def trial_score(rows: Sequence[dict[str, Any]], tune: TuneFile) -> TrialScore:
    """Return the score of one trial (or of the default gains) from its runs' rows."""
    metrics = tuple(run_metric(row, tune.metric, tune.penalty) for row in rows)
    if tune.aggregate == "max":
        objective = max(metrics)
    else:
        objective = math.fsum(metrics) / len(metrics)
    constraints: dict[str, float] = {}
    if tune.constraints.get("status_ok"):
        constraints["runs_not_ok"] = float(sum(row.get("status") != "ok" for row in rows))
    if tune.constraints.get("tracks"):
        not_tracking = sum(not (row.get("status") == "ok" and row.get("tracks") is True)
                           for row in rows)  # fmt: skip
        constraints["runs_not_tracking"] = float(not_tracking)
    limit = tune.constraints.get("max_abs_u")
    if limit is not None:
        constraints["max_abs_u_over_limit"] = max(u_excess(row, limit) for row in rows)
    return TrialScore(objective, constraints, metrics)


def u_excess(row: dict[str, Any], limit: float) -> float:
    """Return ``max |u| / limit - 1`` of a run (<= 0 within the limit); 1 when it has none."""
    u = row.get("max_abs_u")
    if not isinstance(u, int | float) or not math.isfinite(u):
        return 1.0
    excess = u / limit - 1.0
    return 0.0 if excess <= U_LIMIT_SLACK else excess


def told_value(score: TrialScore, tune: TuneFile) -> float:
    """Return the value Optuna is told: the objective (TPE), else with the penalty added."""
    if tune.sampler == "tpe":
        return score.objective
    return score.objective + tune.penalty * score.violation
