"""``fmu-ctrl tune``: the results a user gets, and one line with exit status 2 for bad input."""

import json

import pytest
from helpers import run_cli
from helpers.tune_cases import tune_file

from fmu_ctrl.cli.main import main


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    folder = tmp_path_factory.mktemp("tune")
    done = run_cli("tune", tune_file(folder), "-o", folder / "out", "--workers", "2")
    return done, folder


def test_tune_writes_the_best_block_trials_figures_review_and_held_out_check(finished):
    done, folder = finished
    assert done.returncode == 0, done.stderr
    out = folder / "out"
    names = {p.name for p in out.iterdir()}
    assert {"trials.csv", "best_controller.json", "optimization_history.png",
            "param_importances.png", "review.md", "review_poles.png", "tune.json",
            "study.journal"} <= names  # fmt: skip
    summary = json.loads((out / "tune.json").read_text())
    best = summary["best"]
    block = json.loads((out / "best_controller.json").read_text())
    assert block["controller"]["type"] == "sign_switching_pid"
    assert block["controller"]["gamma"] == best["params"]["controller.gamma"]
    assert block["controller"]["deployment"]["u_max"] == 150.0  # the rest of the block kept
    assert summary["scenarios"] == {"study": 2, "held_out": 1}
    assert len(summary["best"]["held_out"]["metrics"]) == 1
    assert len(summary["default"]["study"]["metrics"]) == 2
    # The best trial's score is the least feasible objective of trials.csv.
    rows = [line.split(",") for line in (out / "trials.csv").read_text().splitlines()[1:]]
    feasible = [float(r[5]) for r in rows if r[6] == "true"]
    assert best["study"]["objective"] == min(feasible)
    assert "held-out    max iae over 1 scenarios: default " in done.stdout
    assert "review      check-gains of the best gains:" in done.stdout
    assert "# " in (out / "review.md").read_text()


def test_a_second_study_without_resume_replaces_the_first(finished):
    done, folder = finished
    # One batch (--trials 2) is enough to replace the first study's four trials.
    again = run_cli("tune", folder / "tune.json", "-o", folder / "out", "--quiet", "--trials", "2")
    assert again.returncode == 0, again.stderr
    trials = json.loads((folder / "out" / "tune.json").read_text())["trials"]
    assert trials["resumed"] == 0
    assert len((folder / "out" / "trials.csv").read_text().splitlines()) == 1 + 2


def test_a_users_file_of_a_result_name_is_refused(tmp_path):
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "trials.csv").write_text("mine\n")
    done = run_cli("tune", tune_file(tmp_path), "-o", tmp_path / "out")
    assert (
        done.returncode == 2 and "trials.csv is there and fmu-ctrl did not write it" in done.stderr
    )
    assert (tmp_path / "out" / "trials.csv").read_text() == "mine\n"


def test_resume_without_a_study_is_refused(tmp_path):
    done = run_cli("tune", tune_file(tmp_path), "-o", tmp_path / "out", "--resume")
    assert done.returncode == 2 and "--resume: no study.journal there" in done.stderr


BAD = [
    ({"sampler": {"type": "cmaes"},
      "parameters": {"controller.gamma": [0.2, 3.0], "controller.gain": [50, 400],
                     "controller.switching.threshold": {"choices": [0.05, 0.1]}}},
     "parameters.controller.switching.threshold: CMA-ES (sampler.type cmaes) takes no categorical"),
    ({"sampler": {"type": "cmaes"}, "parameters": {"controller.gamma": [0.2, 3.0]}},
     "parameters: CMA-ES (sampler.type cmaes) needs at least 2 parameters"),
    ({"trials": 3}, "trials: 3 is not a multiple of batch (2)"),
    ({"trials": 10001}, "trials: 10001 is greater than the maximum of 10000"),
    ({"parameters": {"controller.gamma": [3.0, 0.2]}},
     "parameters.controller.gamma: must be low < high"),
    ({"parameters": {"controller.gamma": {"low": 0.0, "high": 1.0, "log": True}}},
     "parameters.controller.gamma: a log scale needs low > 0"),
    ({"parameters": {"controller.gamma": [-1.0, 1.0]}},
     "parameters.controller.gamma: -1.0 is refused"),
    ({"parameters": {"controller.gama": [0.1, 1.0]}}, "parameters.controller.gama: 0.1 is refused"),
    ({"parameters": {"plant.parameters.m2": [1.0, 2.0]}},
     "parameters.plant.parameters.m2: also an axis of study"),
    ({"parameters": {"controller.gamma": "big"}},
     "parameters.controller.gamma: expected [low, high]"),
    ({"objective": {"metric": "speed"}}, "objective.metric:"),
    ({"colour": 1}, "colour: unknown key"),
    ({"study": {"base": "nowhere.json", "axes": []}}, "study.axes:"),
]  # fmt: skip


@pytest.mark.parametrize(("change", "message"), BAD, ids=[m.split(":")[0] for _, m in BAD])
def test_bad_tuning_file_is_one_line_naming_the_field(tmp_path, change, message, capsys):
    """In this process (the CLI's own main): each process of ``tune`` imports optuna and
    scipy.stats before it reads the file; the console's exit status and stderr are
    those of the run_cli tests below."""
    path = tune_file(tmp_path, **change)
    status = main(["tune", str(path), "-o", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert status == 2, err
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"fmu-ctrl: error: {path}: "), lines
    assert message in lines[0]
    assert not (tmp_path / "out").exists()


def test_trials_flag_must_be_whole_batches(tmp_path):
    done = run_cli("tune", tune_file(tmp_path), "-o", tmp_path / "out", "--trials", "3")
    assert done.returncode == 2 and "--trials: 3 is not a multiple of batch (2)" in done.stderr


def test_the_shipped_example_is_a_valid_tuning_file():
    from helpers import SCENARIOS

    from fmu_ctrl.tune.file import load_tune, scenario_set

    tune = load_tune(SCENARIOS / "tune" / "deployed.json")
    assert (tune.sampler, tune.trials, tune.batch) == ("tpe", 32, 4)
    assert len(scenario_set(tune, "study", {}).runs) == 6
    assert len(scenario_set(tune, "held_out", {}).runs) == 3
