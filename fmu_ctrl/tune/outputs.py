"""A study's results: ``trials.csv``, the best controller block, figures, review, ``tune.json``.

``trials.csv`` depends on the trials only (no times, numbers in their
shortest round-trip form), so two studies with the same seed, or a resumed
one and an uninterrupted one, give the same bytes.  Every file goes through
the one safe writer, and the folder's manifest records what fmu-ctrl wrote
(written twice: first old and new content, then the new only, as a sweep's).
"""

import copy
import csv
import hashlib
import io
import json
from pathlib import Path
from typing import Any

from fmu_ctrl.outputs.directory import OutputDirectory, file_sha256
from fmu_ctrl.outputs.write import atomic_write_bytes
from fmu_ctrl.scenario.overrides import set_path
from fmu_ctrl.sweep.output import cell
from fmu_ctrl.tune.file import TuneFile, scenario_set
from fmu_ctrl.tune.objective import CONSTRAINTS, TrialScore
from fmu_ctrl.tune.run import OUTPUT_NAMES, TuneOutcome
from fmu_ctrl.tune.study import STUDY_FILES

#: Version of the layout of ``trials.csv`` and ``tune.json`` (docs/tuning.md).
FORMAT_VERSION = 1


def trials_csv(study: Any, tune: TuneFile) -> bytes:
    """Return ``trials.csv``: one row per trial in number order, parameters by path."""
    paths = [p.path for p in tune.parameters]
    names = [name for name in CONSTRAINTS if any(name in t.constraints for t in study.trials)]
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(["trial", "state", *paths, "value", "objective", "feasible", *names])
    for trial in study.get_trials(deepcopy=False):
        constraints = trial.constraints
        feasible = bool(constraints) and all(v <= 0.0 for v in constraints.values())
        if trial.value is None:
            feasible = None
        row = [trial.number, trial.state.name.lower(), *(trial.params.get(p) for p in paths),
               trial.value, trial.user_attrs.get("objective"), feasible,
               *(constraints.get(n) for n in names)]  # fmt: skip
        writer.writerow([cell(value) for value in row])
    return buffer.getvalue().encode("utf-8")


def best_document(tune: TuneFile, params: dict[str, Any]) -> dict[str, Any]:
    """Return the first study scenario's document with `params` set (the reviewed scenario)."""
    return copy.deepcopy(scenario_set(tune, "study", params).runs[0].document)


def best_controller(tune: TuneFile, params: dict[str, Any]) -> dict[str, Any]:
    """Return ``best_controller.json``: the whole controller block with the best gains set.

    Parameters outside ``controller`` (e.g. ``simulation.period``) are listed
    under ``set`` beside it, as the dotted paths a sweep or ``--set`` takes.
    """
    document = best_document(tune, params)
    block = {"controller": document["controller"]}
    others = {path: value for path, value in params.items() if not path.startswith("controller.")}
    for path, value in params.items():
        if path.startswith("controller."):
            set_path(block, path, value, tune.source, f"parameters.{path}")
    return block | ({"set": others} if others else {})


def score_json(score: TrialScore | None) -> dict[str, Any] | None:
    """Return a score as ``tune.json`` shows it."""
    if score is None:
        return None
    return {"objective": score.objective, "feasible": score.feasible,
            "constraints": score.constraints, "metrics": list(score.metrics)}  # fmt: skip


def summary_document(tune: TuneFile, outcome: TuneOutcome, review: Any) -> dict[str, Any]:
    """Return the content of ``tune.json``: the best trial, the study's and held-out scores."""
    best = outcome.best
    complete = [t for t in outcome.study.trials if t.value is not None]
    feasible = sum(all(v <= 0.0 for v in t.constraints.values()) for t in complete)
    return {
        "format_version": FORMAT_VERSION,
        "name": tune.name,
        "source": tune.source,
        "objective": {
            "metric": tune.metric,
            "aggregate": tune.aggregate,
            "penalty": tune.penalty,
            "constraints": tune.constraints,
        },  # fmt: skip
        "sampler": {"type": tune.sampler, "seed": tune.seed, "batch": tune.batch},
        "trials": {
            "told": len(complete),
            "feasible": feasible,
            "resumed": outcome.resumed,
            "interrupted": outcome.interrupted,
        },  # fmt: skip
        "scenarios": outcome.counts,
        "best": None
        if best is None
        else {
            "trial": best.number,
            "params": best.params,
            "study": {"objective": best.user_attrs["objective"], "feasible": True},
            "held_out": score_json(outcome.checks.get("best-held_out")),
        },  # fmt: skip
        "default": {
            "study": score_json(outcome.checks.get("default-study")),
            "held_out": score_json(outcome.checks.get("default-held_out")),
        },  # fmt: skip
        "review": None if review is None else {"passed": review.passed, "report": "review.md"},
        "storage": STUDY_FILES[tune.storage],
    }


def write_tune_outputs(
    directory: OutputDirectory, tune: TuneFile, outcome: TuneOutcome, review_step: Any
) -> tuple[list[Path], Any]:
    """Write the study's results into `directory`; ``tune.json`` last; return them and the review.

    `review_step` writes the review of the best gains (``review.md`` and its
    figures) and returns it, or is None (no best trial, or interrupted).
    """
    from fmu_ctrl.tune.plots import study_figures

    payloads: dict[str, bytes] = {"trials.csv": trials_csv(outcome.study, tune)}
    if outcome.best is not None:
        block = best_controller(tune, dict(outcome.best.params))
        payloads["best_controller.json"] = (json.dumps(block, indent=2) + "\n").encode()
    payloads |= study_figures(outcome.study)
    previous = directory.previous_files()
    keep = set(payloads) | {"review.md", "review_poles.png", "review_step.png", "tune.json"}
    directory.remove_previous(keep=keep | {STUDY_FILES[tune.storage]})
    new = {name: hashlib.sha256(payload).hexdigest() for name, payload in payloads.items()}
    both = {name: sorted(previous.get(name, frozenset()) | {digest})
            for name, digest in new.items()}  # fmt: skip
    directory.write_manifest(previous_kept(previous) | both)
    written = []
    for name, payload in payloads.items():
        written.append(directory.path / name)
        atomic_write_bytes(written[-1], payload)
    review = review_step() if review_step is not None else None
    if review is not None:
        written += review.written
    summary = summary_document(tune, outcome, review)
    written.append(directory.path / "tune.json")
    atomic_write_bytes(written[-1], (json.dumps(summary, indent=2) + "\n").encode())
    recorded = {path.name: file_sha256(path) for path in written}
    recorded[STUDY_FILES[tune.storage]] = file_sha256(directory.path / STUDY_FILES[tune.storage])
    directory.write_manifest(recorded)
    return written, review


def previous_kept(previous: dict[str, frozenset[str]]) -> dict[str, list[str]]:
    """Return the manifest entries of the previous files still there (of the study's names)."""
    return {name: sorted(digests) for name, digests in previous.items()
            if name in OUTPUT_NAMES or name in STUDY_FILES.values()}  # fmt: skip
