"""``fmu-ctrl tune TUNE.json``: tune controller gains with Optuna on the sweep's workers.

Exit status: 0 a best trial met the constraints, 1 none did, 2 bad input,
130 interrupted (the told trials are kept: ``--resume`` continues).
"""

import argparse
import os
import sys
from pathlib import Path
from typing import Any

from fmu_ctrl.cli.arguments import Commands, add_isolation_flags, positive_int
from fmu_ctrl.exceptions import InputError
from fmu_ctrl.outputs.echo import quote_text
from fmu_ctrl.sim.status import EXIT_FAILED, EXIT_INTERRUPTED, EXIT_OK


def add_parser(commands: Commands) -> None:
    """Add ``tune``: a gain-tuning study."""
    tune = commands.add_parser(
        "tune", help="tune controller gains with Optuna over scenarios (docs/tuning.md)"
    )
    tune.add_argument("tune", type=Path, metavar="TUNE_JSON", help="tuning file")
    tune.add_argument("-o", "--out", type=Path,
                      help="output folder (default: results/tune/<name>)")  # fmt: skip
    tune.add_argument("--workers", type=positive_int, help="local processes (default: CPU count)")
    tune.add_argument("--dask", metavar="ADDRESS", help="run on a Dask scheduler, tcp://host:8786")
    tune.add_argument("--resume", action="store_true", help="continue the study stored in --out")
    tune.add_argument(
        "--trials",
        type=positive_int,
        metavar="N",
        help="end this invocation at N trials (whole batches; default: the file's)",
    )
    tune.add_argument("--quiet", action="store_true", help="no progress, no summary")
    add_isolation_flags(tune)
    tune.set_defaults(handler=run)


def study_executor(args: argparse.Namespace) -> tuple[Any, dict[str, Any]]:
    """Return the executor the command line asks for and how ``tune.json`` describes it."""
    from fmu_ctrl.sweep.dask_cluster import DaskExecutor
    from fmu_ctrl.sweep.executor import LocalExecutor

    if args.dask is not None:
        executor = DaskExecutor(args.dask)
        return executor, {"kind": "dask", "address": args.dask, "workers": executor.workers}
    executor = LocalExecutor(args.workers or os.cpu_count() or 1)
    # Kept for the whole study: the workers keep the plant FMUs and the controller loaded.
    executor.__enter__()
    return executor, {"kind": "local", "workers": executor.workers}


def run(args: argparse.Namespace) -> int:
    """Run ``fmu-ctrl tune``."""
    from fmu_ctrl.isolation.child import DEFAULT_STALL_TIMEOUT
    from fmu_ctrl.process.interrupts import RunSignals, masked
    from fmu_ctrl.tune.file import check_trials, load_tune
    from fmu_ctrl.tune.outputs import best_document, write_tune_outputs
    from fmu_ctrl.tune.review import review_best
    from fmu_ctrl.tune.run import tune_directory, tune_study

    if args.dask is not None and args.workers is not None:
        raise InputError("--workers is for local processes: a Dask cluster has its own")
    tune = load_tune(args.tune)
    if args.trials is not None:
        check_trials(tune, args.trials, "--trials")
    out = args.out if args.out is not None else Path("results/tune") / tune.name
    timeout = args.timeout if args.timeout is not None else DEFAULT_STALL_TIMEOUT
    with tune_directory(out, tune, args.resume) as directory:
        executor, _facts = study_executor(args)
        with RunSignals(leaving_after_interrupt=True) as signals:
            try:
                with signals.interruptible():
                    outcome = tune_study(
                        tune, directory, executor, resume=args.resume, trials=args.trials,
                        isolate=args.isolate, timeout=timeout,
                        progress=None if args.quiet else print_progress,
                    )  # fmt: skip
            finally:
                executor.close()
        review_step = None
        if outcome.best is not None and not outcome.interrupted:
            document = best_document(tune, dict(outcome.best.params))

            def review_step() -> Any:
                return review_best(document, f"{tune.source} (best trial)",
                                   directory.path / "review.md")  # fmt: skip

        with masked():  # never half the files: tune.json is written last
            written, review = write_tune_outputs(directory, tune, outcome, review_step)
    if not args.quiet:
        print("\n".join(summary_lines(tune, outcome, out, written, review)))
    if outcome.interrupted:
        told = len([t for t in outcome.study.trials if t.value is not None])
        print(f"fmu-ctrl: interrupted: {told} told trials kept in {quote_text(str(out))} "
              "(--resume continues)", file=sys.stderr)  # fmt: skip
        return EXIT_INTERRUPTED
    return EXIT_OK if outcome.best is not None else EXIT_FAILED


def print_progress(told: int) -> None:
    """Print one line per finished batch on stderr."""
    print(f"tune: {told} trials told", file=sys.stderr, flush=True)


def summary_lines(
    tune: Any, outcome: Any, out: Path, written: list[Path], review: Any
) -> list[str]:
    """Return what ``tune`` prints: trials, the best gains, the study's and held-out scores."""
    from fmu_ctrl.tune.study import params_json

    complete = [t for t in outcome.study.trials if t.value is not None]
    feasible = [t for t in complete if all(v <= 0.0 for v in t.constraints.values())]
    lines = [f"trials      {len(complete)} told ({outcome.resumed} resumed), "
             f"{len(feasible)} met the constraints"]  # fmt: skip
    best = outcome.best
    if best is None:
        lines.append("best        no trial met the constraints (see trials.csv)")
    else:
        lines.append(f"best        trial {best.number}: {params_json(best.params)}")
        what = f"{tune.aggregate} {tune.metric}"
        checks = outcome.checks
        own = score_text(best.user_attrs["objective"], True)
        for which, label, best_text in (("study", "study", own), ("held_out", "held-out", None)):
            mine = checks.get(f"best-{which}")
            if mine is not None:
                best_text = score_text(mine.objective, mine.feasible)
            default = checks.get(f"default-{which}")
            if best_text is None:  # interrupted before the held-out check
                continue
            default_text = "-" if default is None else score_text(default.objective,
                                                                  default.feasible)  # fmt: skip
            lines.append(f"{label:<11} {what} over {outcome.counts.get(which, 0)} scenarios: "
                         f"default {default_text}, best {best_text}")  # fmt: skip
    if review is not None:
        verdict = "every check passes" if review.passed else "a check FAILS"
        lines.append(f"review      check-gains of the best gains: {verdict} (review.md)")
    lines.append(f"results     {quote_text(str(out))}/ ({len(written)} files)")
    return lines


def score_text(value: float, feasible: bool) -> str:
    """Return a score as printed: 4 significant digits, marked when a constraint is broken."""
    return f"{value:.4g}" + ("" if feasible else " (constraints not met)")
