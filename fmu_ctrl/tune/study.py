"""The Optuna study: stored, asked in fixed batches, told in trial order.

Reproducible with parallel workers: a batch of ``batch`` trials is asked
before any of them runs, its runs go to the workers together, and the trials
are told in trial-number order whatever order their runs finished in.  Each
trial is asked by a new sampler seeded from ``(seed, trial number)``, which
knows only what the storage holds: Optuna does not store a sampler's state
(its random generator), so a sampler carried from trial to trial would ask
other trials after ``--resume`` than in one uninterrupted run.  With a fresh
sampler per trial, a resumed study asks exactly the trials an uninterrupted
one asks.  On ``--resume``, an interrupted batch is finished first: the trials
it had asked (their parameters are stored) and the rest of the batch, asked
while those are still running, as in an uninterrupted study; then all are told.
"""

import json
import warnings
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import optuna
from optuna.distributions import (
    BaseDistribution,
    CategoricalDistribution,
    FloatDistribution,
    IntDistribution,
)
from optuna.trial import Trial, TrialState

from fmu_ctrl.exceptions import InputError
from fmu_ctrl.files import refuse_unsafe_target
from fmu_ctrl.tune.file import TuneFile
from fmu_ctrl.tune.objective import TrialScore, told_value

#: The study's file in the output folder, by ``storage``.
STUDY_FILES = {"journal": "study.journal", "sqlite": "study.db"}
#: The study's user attribute holding the tuning file it was made from (all but ``trials``).
FINGERPRINT = "fmu_ctrl_tune_file"
#: Scores a batch of trials: (trial key, parameters) pairs -> score per key.
Evaluate = Callable[[list[tuple[str, dict[str, Any]]]], dict[str, TrialScore]]


def quiet_optuna() -> None:
    """Keep Optuna's per-trial log lines and experimental-feature warnings off the terminal."""
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    warnings.filterwarnings("ignore", category=optuna.exceptions.ExperimentalWarning)
    # Known and meant: CMA-ES is told a penalised value (fmu_ctrl.tune.objective).
    warnings.filterwarnings("ignore", "Constraints have been set, but CmaEsSampler")


def distributions(tune: TuneFile) -> dict[str, BaseDistribution]:
    """Return the search space: one Optuna distribution per parameter path."""
    space: dict[str, BaseDistribution] = {}
    for p in tune.parameters:
        if p.choices is not None:
            space[p.path] = CategoricalDistribution(p.choices)
        elif p.integer:
            space[p.path] = IntDistribution(int(p.low), int(p.high), log=p.log)
        else:
            space[p.path] = FloatDistribution(p.low, p.high, log=p.log)
    return space


def trial_seed(seed: int, number: int) -> int:
    """Return the seed of the sampler that asks trial `number`, from the file's seed."""
    return int(np.random.SeedSequence([seed, number]).generate_state(1)[0])


def trial_sampler(tune: TuneFile, number: int) -> optuna.samplers.BaseSampler:
    """Return a new sampler for trial `number` (TPE, CMA-ES or random), seeded for it."""
    seed = trial_seed(tune.seed, number)
    startup = {} if tune.startup_trials is None else {"n_startup_trials": tune.startup_trials}
    if tune.sampler == "tpe":
        return optuna.samplers.TPESampler(seed=seed, **startup)
    if tune.sampler == "cmaes":
        return optuna.samplers.CmaEsSampler(seed=seed, warn_independent_sampling=False, **startup)
    return optuna.samplers.RandomSampler(seed=seed)


def study_storage(tune: TuneFile, folder: Path) -> Any:
    """Return the study's storage: a journal file (default) or SQLite, in `folder`."""
    path = folder / STUDY_FILES[tune.storage]
    refuse_unsafe_target(path)  # never through a link; Optuna appends to it
    if tune.storage == "sqlite":
        return optuna.storages.RDBStorage(f"sqlite:///{path}")
    from optuna.storages.journal import JournalFileBackend, JournalStorage

    return JournalStorage(JournalFileBackend(str(path)))


def open_study(tune: TuneFile, folder: Path, resume: bool) -> optuna.Study:
    """Create the study in `folder`, or load it to continue (`resume`).

    Raises
    ------
    InputError
        Resuming with no study there, or one made from another tuning file.
    """
    quiet_optuna()
    storage = study_storage(tune, folder)
    if not resume:
        study = optuna.create_study(study_name=tune.name, storage=storage, direction="minimize")
        study.set_user_attr(FINGERPRINT, tune.fingerprint())
        return study
    try:
        study = optuna.load_study(study_name=tune.name, storage=storage)
    except KeyError:
        raise InputError(f"{folder}: --resume: no study named {tune.name!r} there") from None
    if study.user_attrs.get(FINGERPRINT) != tune.fingerprint():
        raise InputError(
            f"{folder}: --resume: the study there was made from another version of "
            f"{tune.source} (only trials may change); use a new output folder"
        )
    return study


def run_study(
    study: optuna.Study,
    tune: TuneFile,
    trials: int,
    evaluate: Evaluate,
    progress: Callable[[int], None] | None = None,
) -> None:
    """Finish an interrupted batch, then run whole batches until the study has `trials` trials.

    Parameters
    ----------
    study : optuna.Study
    tune : TuneFile
    trials : int
        Trials the study has when it ends (a multiple of the batch).
    evaluate : callable
        Scores a batch: [(key, params)] -> {key: TrialScore}.
    progress : callable, optional
        Called with the number of trials told so far after each batch.
    """
    space = distributions(tune)
    waiting = [t for t in study.get_trials(deepcopy=False) if t.state == TrialState.RUNNING]
    if waiting:  # asked, not told: the rest of their batch is asked as it would have been
        missing = -len(study.get_trials(deepcopy=False)) % tune.batch
        asked = [Trial(study, t._trial_id) for t in waiting]  # noqa: SLF001
        tell_batch(study, tune, asked + [ask_trial(study, tune, space) for _ in range(missing)],
                   evaluate)  # fmt: skip
    while (number := len(study.get_trials(deepcopy=False))) < trials:
        asked = [ask_trial(study, tune, space) for _ in range(tune.batch)]
        tell_batch(study, tune, asked, evaluate)
        if progress is not None:
            progress(number + tune.batch)


def ask_trial(study: optuna.Study, tune: TuneFile, space: dict[str, BaseDistribution]) -> Trial:
    """Ask the next trial with a new sampler seeded for its number (all it knows is stored)."""
    study.sampler = trial_sampler(tune, len(study.get_trials(deepcopy=False)))
    return study.ask(space)


def tell_batch(study: optuna.Study, tune: TuneFile, asked: list[Trial], evaluate: Evaluate) -> None:
    """Score a batch of asked trials together and tell them in trial-number order."""
    asked = sorted(asked, key=lambda trial: trial.number)
    scores = evaluate([(trial_key(t.number), dict(t.params)) for t in asked])
    for trial in asked:
        score = scores[trial_key(trial.number)]
        trial.set_user_attr("objective", score.objective)
        trial.set_user_attr("metrics", list(score.metrics))
        for name, value in score.constraints.items():
            trial.set_constraint(name, value)
        study.tell(trial, told_value(score, tune))


def trial_key(number: int) -> str:
    """Return the key naming trial `number`'s runs (``trial-0007``)."""
    return f"trial-{number:04d}"


def best_trial(study: optuna.Study) -> optuna.trial.FrozenTrial | None:
    """Return the feasible complete trial of least objective (the lower number on a tie).

    None when no trial met the constraints.  Chosen here, not by the sampler's
    value, so TPE and the penalised samplers pick alike.
    """
    feasible = [t for t in study.get_trials(states=(TrialState.COMPLETE,))
                if all(v <= 0.0 for v in t.constraints.values())]  # fmt: skip
    if not feasible:
        return None
    return min(feasible, key=lambda t: (t.user_attrs["objective"], t.number))


def params_json(params: Mapping[str, Any]) -> str:
    """Return parameters as compact JSON, for messages."""
    return json.dumps(dict(params), separators=(", ", ": "))
