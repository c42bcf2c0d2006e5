"""``fmu-ctrl tune``: run the study on the sweep's workers, then the held-out check.

The study's folder is checked and locked as ``simulate``'s and a sweep's
(:class:`~fmu_ctrl.outputs.directory.OutputDirectory`); the study itself is
stored there (``study.journal`` or ``study.db``) as trials are told, so a
killed or interrupted study keeps every told trial and ``--resume`` goes on.
After the trials: the default gains (the scenarios' own) on the study's and
the held-out scenarios and the best gains on the held-out ones, in one batch.
"""

import os
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from fmu_ctrl.exceptions import InputError, ScenarioError
from fmu_ctrl.outputs.directory import OutputDirectory
from fmu_ctrl.tune.file import TuneFile, scenario_set
from fmu_ctrl.tune.objective import TrialScore, trial_score
from fmu_ctrl.tune.runs import group_rows
from fmu_ctrl.tune.study import STUDY_FILES, Evaluate, best_trial, open_study, run_study

#: What a study writes beside its storage (``tune.json`` last: it means the rest is there).
OUTPUT_NAMES = ("trials.csv", "best_controller.json", "optimization_history.png",
                "param_importances.png", "review.md", "review_poles.png", "review_step.png",
                "tune.json")  # fmt: skip


@dataclass
class TuneOutcome:
    """What a ``tune`` invocation found.

    Attributes
    ----------
    study : optuna.Study
    best : optuna.trial.FrozenTrial or None
        The best feasible trial; None when none met the constraints.
    checks : dict of str to TrialScore
        ``default-study``, ``default-held_out`` and (with a best trial) ``best-held_out``.
    counts : dict of str to int
        Scenarios per set: ``study``, ``held_out``.
    resumed : int
        Trials told before this invocation.
    interrupted : bool
    """

    study: Any
    best: Any
    checks: dict[str, TrialScore] = field(default_factory=dict)
    counts: dict[str, int] = field(default_factory=dict)
    resumed: int = 0
    interrupted: bool = False


@contextmanager
def tune_directory(out: Path, tune: TuneFile, resume: bool) -> Iterator[OutputDirectory]:
    """Check and lock the study's folder; refuse files of its names fmu-ctrl did not write.

    Without `resume`, a study file fmu-ctrl finished writing is replaced by a
    new study; one it did not (a killed study, or not fmu-ctrl's) is refused:
    ``--resume`` continues it.  With `resume`, the study file must be there.
    """
    study_file = STUDY_FILES[tune.storage]
    with OutputDirectory(out, names=(study_file, "tune.json"), last="tune.json") as directory:
        directory.refuse_foreign(OUTPUT_NAMES)
        path = directory.path / study_file
        if resume and not os.path.lexists(path):
            raise InputError(f"{out}: --resume: no {study_file} there to continue")
        if not resume and os.path.lexists(path):
            if not directory.wrote(study_file):
                raise InputError(
                    f"{out}: cannot start a study there: {study_file} is there and is not a "
                    "study fmu-ctrl finished (a killed study, or not fmu-ctrl's): --resume "
                    "continues it; or move it"
                )
            path.unlink()
        yield directory


def scored_batches(tune: TuneFile, executor: Any, isolate: bool | None, timeout: float) -> Evaluate:
    """Return the function scoring a batch of trials on `executor` (the study's scenarios)."""

    def evaluate(pairs: list[tuple[str, dict[str, Any]]]) -> dict[str, TrialScore]:
        rows = set_rows([(key, "study", params) for key, params in pairs], tune, executor,
                        isolate, timeout)  # fmt: skip
        return {key: trial_score(group, tune) for key, group in rows.items()}

    return evaluate


def set_rows(
    wanted: list[tuple[str, str, dict[str, Any]]],
    tune: TuneFile,
    executor: Any,
    isolate: bool | None,
    timeout: float,
) -> dict[str, list[dict[str, Any]]]:
    """Return the rows of each (key, scenario set, parameters), run together on `executor`.

    Gains a scenario refuses (a combination the bounds check could not see)
    are one failed row for that key, with the message.
    """
    groups, rows = [], {}
    for key, which, params in wanted:
        try:
            groups.append((key, scenario_set(tune, which, params)))
        except ScenarioError as exc:
            rows[key] = [{"status": "failed", "end_time": 0.0, "message": str(exc)}]
    return rows | group_rows(groups, executor, isolate, timeout)


def tune_study(
    tune: TuneFile,
    directory: OutputDirectory,
    executor: Any,
    *,
    resume: bool = False,
    trials: int | None = None,
    isolate: bool | None = None,
    timeout: float = 60.0,
    progress: Callable[[int], None] | None = None,
) -> TuneOutcome:
    """Run (or continue) the study in `directory`, then the held-out check.

    Parameters
    ----------
    tune : TuneFile
    directory : OutputDirectory
        From :func:`tune_directory`.
    executor : LocalExecutor or DaskExecutor
    resume : bool
        Continue the study stored there.
    trials : int, optional
        Trials the study has when this invocation ends (default: the file's ``trials``).
    isolate, timeout :
        As for ``fmu-ctrl sweep``.
    progress : callable, optional
        Called with the number of trials told after each batch.

    Returns
    -------
    TuneOutcome
        With ``interrupted`` set after Ctrl-C (the told trials are stored).
    """
    study = open_study(tune, directory.path, resume)
    outcome = TuneOutcome(study, None, resumed=len(told_trials(study)))
    outcome.counts = {w: len(scenario_set(tune, w, {}).runs) for w in ("study", "held_out")}
    evaluate = scored_batches(tune, executor, isolate, timeout)
    try:
        run_study(study, tune, tune.trials if trials is None else trials, evaluate, progress)
    except KeyboardInterrupt:
        outcome.interrupted = True
    outcome.best = best_trial(study)
    if outcome.interrupted:
        return outcome
    wanted = [("default-study", "study", {}), ("default-held_out", "held_out", {})]
    if outcome.best is not None:
        wanted.append(("best-held_out", "held_out", dict(outcome.best.params)))
    try:
        rows = set_rows(wanted, tune, executor, isolate, timeout)
    except KeyboardInterrupt:
        outcome.interrupted = True
        return outcome
    outcome.checks = {key: trial_score(group, tune) for key, group in rows.items()}
    return outcome


def told_trials(study: Any) -> list[Any]:
    """Return the study's complete trials."""
    from optuna.trial import TrialState

    return study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
