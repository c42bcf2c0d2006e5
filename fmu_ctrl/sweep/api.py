"""``fmu_ctrl.sweep(...)``: a sweep from Python, its ``runs.csv`` rows returned.

The same expansion, workers and rows as ``fmu-ctrl sweep``
(:func:`fmu_ctrl.sweep.run.run_sweep`); the journal goes to a temporary
folder unless `out` is given, in which case ``runs.csv``, ``sweep.json`` and
the figures are written there as the command line writes them.

:func:`run_scenarios` is the execution alone, for callers that make their own
scenarios (``fmu-ctrl tune``'s trials): a list of scenario documents in, one
row each out, on the same warm workers, local or Dask, with no journal.
"""

import copy
import os
import tempfile
from collections.abc import Mapping, Sequence
from os import PathLike
from pathlib import Path
from typing import TYPE_CHECKING, Any

from fmu_ctrl.exceptions import ScenarioError
from fmu_ctrl.scenario.builtin_name import builtin_model_named
from fmu_ctrl.scenario.overrides import json_value
from fmu_ctrl.scenario.scenario import resolve_relative
from fmu_ctrl.sweep.file import Sweep, check_run, load_sweep, run_id, sweep_from_document

if TYPE_CHECKING:
    from fmu_ctrl.sweep.run import SweepProgress
    from fmu_ctrl.sweep.worker import RunTask

#: How messages name a sweep given as a dict, and its default name.
DICT_SOURCE, DICT_NAME = "<sweep dict>", "sweep"


def sweep(
    source: str | PathLike | Mapping[str, Any],
    workers: int | None = None,
    out: str | PathLike | None = None,
    *,
    overrides: Mapping[str, Any] | None = None,
    base_dir: str | PathLike = ".",
    isolate: bool | None = None,
    timeout: float = 60.0,
) -> list[dict[str, Any]]:
    """Run a sweep and return the rows of its ``runs.csv``, sorted by run id.

    Parameters
    ----------
    source : str, path or dict
        A sweep file (``docs/sweeps.md``) or the same content as a dict.
    workers : int, optional
        Local worker processes (default: the CPU count).
    out : str or path, optional
        Write ``runs.csv``, ``sweep.json``, the figures and the journal there;
        None: nothing is kept on disk.
    overrides : mapping of str to Any, optional
        Scenario paths set in the base scenario after the sweep's ``set``.
    base_dir : str or path
        For a dict: the folder a relative ``base`` (and the FMU path in an inline
        base) is relative to.
    isolate : bool, optional
        Each run's FMU in a child process (None: FMU files only, as ``fmu-ctrl sweep``).
    timeout : float
        Watchdog of an isolated run [s].

    Returns
    -------
    list of dict
        One dict per finished run, the columns of ``runs.csv`` as keys, values
        as numbers, booleans and strings (None for an empty cell).

    Raises
    ------
    ScenarioError
        A bad sweep file, base scenario or override (the messages of ``fmu-ctrl sweep``).
    KeyboardInterrupt
        After Ctrl-C, once the finished runs are written (with `out`).

    Examples
    --------
    >>> import fmu_ctrl
    >>> rows = fmu_ctrl.sweep("scenarios/sweeps/gamma.json", workers=2)  # doctest: +SKIP
    >>> [(row["gamma"], row["tracks"]) for row in rows]  # doctest: +SKIP
    """
    from fmu_ctrl.sweep.output import run_rows

    plan = sweep_plan(source, overrides, Path(base_dir))
    records, progress = local_sweep(plan, workers, out, isolate, timeout)
    if progress.interrupted:
        raise KeyboardInterrupt
    return run_rows(records, plan)


def local_sweep(
    plan: Sweep, workers: int | None, out: str | PathLike | None, isolate: bool | None,
    timeout: float,
) -> tuple[dict[str, dict[str, Any]], "SweepProgress"]:  # fmt: skip
    """Return the records and progress of `plan` run on local workers (:func:`sweep`'s run).

    The journal goes to a temporary folder, or with `out` to `out` with the outputs.
    """
    from fmu_ctrl.sweep.executor import LocalExecutor
    from fmu_ctrl.sweep.run import run_sweep, sweep_directory, write_sweep_outputs

    executor = LocalExecutor(workers or os.cpu_count() or 1)
    facts = {"kind": "local", "workers": executor.workers}
    with tempfile.TemporaryDirectory(prefix="fmu-ctrl-sweep-") as scratch:
        folder = Path(scratch) if out is None else Path(out)
        with sweep_directory(folder, resume=False) as directory:  # checked and locked first
            records, progress = run_sweep(plan, directory.path, executor, isolate=isolate,
                                          timeout=timeout, quiet=True)  # fmt: skip
            if out is not None:
                write_sweep_outputs(records, plan, progress, directory, facts)
    return records, progress


def sweep_plan(
    source: str | PathLike | Mapping[str, Any], overrides: Mapping[str, Any] | None, base_dir: Path
) -> Sweep:
    """Return the expanded sweep of a file or dict, `overrides` applied to its base."""
    if not isinstance(source, Mapping):
        return load_sweep(source, overrides)
    document = json_value(dict(source), DICT_SOURCE, "")
    if not isinstance(document, dict):
        raise ScenarioError(DICT_SOURCE, "", "the top level must be a JSON object")
    return sweep_from_document(document, base_dir / f"{DICT_NAME}.json", DICT_SOURCE, overrides)


def run_scenarios(
    documents: Sequence[Mapping[str, Any]],
    executor: Any = None,
    *,
    base_dir: str | PathLike = ".",
    isolate: bool | None = None,
    timeout: float = 60.0,
    tracking_tolerance: float | None = None,
) -> list[dict[str, Any]]:
    """Run each scenario document once and return one row per document, in their order.

    Parameters
    ----------
    documents : sequence of dict
        Scenario documents (the content of scenario files); each is validated
        as ``fmu-ctrl validate`` validates a file before any run starts.
    executor : LocalExecutor or DaskExecutor, optional
        Where the runs execute.  Pass one kept open across calls
        (``with LocalExecutor(2) as executor:``) so its workers stay warm
        between batches; None: a local executor with a worker per CPU, for this call.
    base_dir : str or path
        The folder a relative FMU path in a document is relative to.
    isolate : bool, optional
        Each run's FMU in a child process (None: FMU files only, as ``fmu-ctrl sweep``).
    timeout : float
        Watchdog of an isolated run [s].
    tracking_tolerance : float, optional
        The tolerance of ``tracks`` [rad]; None: each document's
        ``output.tracking_tolerance`` (default 0.1).

    Returns
    -------
    list of dict
        The worker's row of each run (``runs.csv``'s result columns: ``status``,
        ``tracks``, ``end_time``, the metrics, ``joint_time_to_track``,
        ``message``) plus ``run_id`` (the content hash, as in a sweep) and
        ``wall_time`` (of the run in its worker [s]).  A run that fails is a
        row with status ``failed``; nothing is raised for it.

    Raises
    ------
    ScenarioError
        A document that does not validate, naming ``documents[i]`` and the field.
    KeyboardInterrupt
        After Ctrl-C (the runs in flight are stopped).
    """
    from fmu_ctrl.sweep.executor import LocalExecutor

    tasks = scenario_tasks(documents, Path(base_dir), isolate, timeout, tracking_tolerance)
    if executor is None:
        with LocalExecutor(os.cpu_count() or 1) as local:
            options = {"isolate": isolate, "timeout": timeout}
            return run_scenarios(documents, local, base_dir=base_dir,
                                 tracking_tolerance=tracking_tolerance, **options)  # fmt: skip
    rows = rows_by_run(executor, tasks)
    return [{"run_id": task.run_id.partition("-")[2], **rows[task.run_id]} for task in tasks]


def scenario_tasks(
    documents: Sequence[Mapping[str, Any]], base_dir: Path, isolate: bool | None,
    timeout: float, tracking_tolerance: float | None,
) -> list["RunTask"]:  # fmt: skip
    """Return the worker's task of each document (validated), named by index and run id."""
    from fmu_ctrl.sweep.run import fmu_digest
    from fmu_ctrl.sweep.worker import RunTask

    tasks, digests = [], {}
    for index, given in enumerate(documents):
        document = scenario_document(given, index, base_dir)
        sha = fmu_digest(document["plant"]["fmu"], digests)
        tasks.append(RunTask(f"{index}-{run_id(document)}", document, sha, isolate, timeout,
                             tracking_tolerance=tracking_tolerance))  # fmt: skip
    return tasks


def rows_by_run(executor: Any, tasks: list["RunTask"]) -> dict[str, dict[str, Any]]:
    """Return each task's row by task id, ``wall_time`` added; Ctrl-C cancels the runs."""
    rows: dict[str, dict[str, Any]] = {}
    try:
        for outcome in executor.outcomes(tasks):
            row = {**outcome.row, "status": str(outcome.row["status"])}
            rows[outcome.run_id] = {**row, "wall_time": outcome.wall_time}
    except KeyboardInterrupt:
        executor.cancel()
        raise
    return rows


def scenario_document(given: Mapping[str, Any], index: int, base_dir: Path) -> dict[str, Any]:
    """Return a validated copy of the `index`-th document, its FMU path made absolute.

    Raises
    ------
    ScenarioError
        Naming ``documents[index]`` and the field.
    """
    source = f"documents[{index}]"
    document = json_value(copy.deepcopy(dict(given)), source, "")
    plant = document.get("plant") if isinstance(document, dict) else None
    fmu = plant.get("fmu") if isinstance(plant, dict) else None
    if isinstance(fmu, str) and builtin_model_named(fmu) is None:
        plant["fmu"] = str(resolve_relative(base_dir / "scenario.json", fmu))
    check_run(document, str(base_dir / "scenario.json"), source)
    return document
