"""Small tuning files for the tests: two short runs per trial, a handful of trials."""

import json
from pathlib import Path

from fmu_ctrl.tune.file import load_tune
from fmu_ctrl.tune.outputs import trials_csv
from fmu_ctrl.tune.run import tune_directory, tune_study
from helpers import SCENARIOS

BASE = SCENARIOS / "unknown_direction_deployed.json"
#: Half a second of the deployed sign-switching PID: enough to tell gains apart.
SHORT = {"simulation.stop_time": 0.5, "simulation.output_interval": 0.01}


def tune_file(folder: Path, **changes: object) -> Path:
    """Write a tuning file over two payloads (held out: a third), 4 trials in batches of 2."""
    document = {
        "name": "small",
        "study": {
            "base": str(BASE),
            "set": SHORT,
            "axes": [{"path": "plant.parameters.m2", "values": [2.0, 3.0]}],
        },
        "held_out": {
            "base": str(BASE),
            "set": SHORT,
            "axes": [{"path": "plant.parameters.m2", "values": [2.5]}],
        },
        "parameters": {
            "controller.gamma": {"low": 0.2, "high": 3.0, "log": True},
            "controller.gain": [50.0, 400.0],
        },
        "objective": {"metric": "iae"},
        "constraints": {"max_abs_u": 150.0, "tracks": False},
        "sampler": {"type": "tpe", "seed": 3, "startup_trials": 2},
        "trials": 4,
        "batch": 2,
    } | changes
    path = folder / "tune.json"
    path.write_text(json.dumps(document, indent=1))
    return path


def study_csv(path: Path, out: Path, executor, resume: bool = False, trials=None) -> bytes:
    """Run (or resume) the study of tuning file `path` in `out`; return its trials.csv."""
    tune = load_tune(path)
    with tune_directory(out, tune, resume) as directory:
        outcome = tune_study(tune, directory, executor, resume=resume, trials=trials)
    return trials_csv(outcome.study, tune)
