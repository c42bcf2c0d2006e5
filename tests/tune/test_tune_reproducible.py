"""A study is a function of its tuning file and seed: rerun, resumed or interrupted, same trials."""

import json

import pytest
from helpers.tune_cases import study_csv, tune_file

from fmu_ctrl.exceptions import InputError
from fmu_ctrl.sweep.executor import LocalExecutor
from fmu_ctrl.tune.file import load_tune
from fmu_ctrl.tune.outputs import trials_csv
from fmu_ctrl.tune.run import tune_directory, tune_study
from fmu_ctrl.tune.study import ask_trial, distributions, open_study


@pytest.fixture(scope="module")
def executor():
    return LocalExecutor(2)


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory, executor):
    folder = tmp_path_factory.mktemp("whole")
    return study_csv(tune_file(folder), folder / "out", executor)


def test_same_seed_gives_identical_trials_csv(tmp_path, executor, uninterrupted):
    again = study_csv(tune_file(tmp_path), tmp_path / "out", executor)
    assert again == uninterrupted
    lines = uninterrupted.decode().splitlines()
    assert lines[0].startswith("trial,state,controller.gamma,controller.gain,value,objective")
    assert len(lines) == 5 and all(",complete," in line for line in lines[1:])
    # Four different trials, not one repeated.
    assert len({line.split(",")[2] for line in lines[1:]}) == 4


def test_another_seed_gives_other_trials(tmp_path, executor, uninterrupted):
    other = study_csv(
        tune_file(tmp_path, sampler={"type": "tpe", "seed": 4}), tmp_path / "o", executor
    )
    assert other != uninterrupted


def test_limited_then_resumed_equals_one_run(tmp_path, executor, uninterrupted):
    path = tune_file(tmp_path)
    first = study_csv(path, tmp_path / "out", executor, trials=2)
    assert len(first.decode().splitlines()) == 3
    assert study_csv(path, tmp_path / "out", executor, resume=True) == uninterrupted


class InterruptedOnce:
    """The executor, but Ctrl-C arrives during its second batch (trials asked, not told)."""

    def __init__(self, executor):
        self.executor, self.calls = executor, 0

    def outcomes(self, tasks):
        self.calls += 1
        if self.calls == 2:
            raise KeyboardInterrupt
        yield from self.executor.outcomes(tasks)

    def cancel(self):
        self.executor.cancel()


def test_interrupted_batch_is_run_on_resume_and_gives_the_same_trials(
    tmp_path, executor, uninterrupted
):
    path = tune_file(tmp_path)
    tune = load_tune(path)
    with tune_directory(tmp_path / "out", tune, resume=False) as directory:
        outcome = tune_study(tune, directory, InterruptedOnce(executor))
    assert outcome.interrupted
    states = [t.state.name for t in outcome.study.trials]
    assert states == ["COMPLETE", "COMPLETE", "RUNNING", "RUNNING"]
    assert trials_csv(outcome.study, tune).decode().count(",running,") == 2
    assert study_csv(path, tmp_path / "out", executor, resume=True) == uninterrupted


def test_cma_es_study_is_reproducible(tmp_path, executor):
    cma = {"type": "cmaes", "seed": 5, "startup_trials": 1}
    first = study_csv(tune_file(tmp_path, sampler=cma), tmp_path / "a", executor)
    second = study_csv(tune_file(tmp_path, sampler=cma), tmp_path / "b", executor)
    assert first == second
    assert len(first.decode().splitlines()) == 5


def test_sqlite_storage_limited_and_resumed_gives_the_journal_study(
    tmp_path, executor, uninterrupted
):
    path = tune_file(tmp_path, storage="sqlite")
    study_csv(path, tmp_path / "out", executor, trials=2)
    assert (tmp_path / "out" / "study.db").is_file()
    assert study_csv(path, tmp_path / "out", executor, resume=True) == uninterrupted


def test_batch_interrupted_while_asked_is_completed_on_resume(tmp_path, executor, uninterrupted):
    path = tune_file(tmp_path)
    study_csv(path, tmp_path / "out", executor, trials=2)
    tune = load_tune(path)
    study = open_study(tune, tmp_path / "out", resume=True)
    ask_trial(study, tune, distributions(tune))  # killed after the batch's first ask
    assert [t.state.name for t in study.trials][-1] == "RUNNING" and len(study.trials) == 3
    assert study_csv(path, tmp_path / "out", executor, resume=True) == uninterrupted


def test_resume_refuses_a_changed_tuning_file_or_scenario_set(tmp_path, executor):
    path = tune_file(tmp_path, trials=2)
    study_csv(path, tmp_path / "out", executor)
    study_csv(tune_file(tmp_path, trials=4), tmp_path / "out", executor, resume=True)  # trials only
    for change in (
        {"batch": 1},
        {
            "held_out": {
                **json.loads(path.read_text())["held_out"],
                "set": {"simulation.stop_time": 0.4},
            }
        },
    ):
        changed = tune_file(tmp_path, trials=4, **change)
        with pytest.raises(InputError, match="made from another version"):
            study_csv(changed, tmp_path / "out", executor, resume=True)
