"""One run of a sweep, as a worker executes it: an ordinary scenario run, reduced to a row.

This is the function a local worker process or a Dask worker calls.  It
loads the run's scenario document as ``fmu-ctrl simulate`` loads a file (same
validation, same limits), runs it through the same functions (the FMU in a
watched child process when isolated), and returns the row of ``runs.csv``
plus the wall time.  Nothing it meets ends the sweep: an error of any kind
becomes a ``failed`` row with its message.
"""

import multiprocessing
import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from fmu_ctrl.scenario.scenario import OutputConfig, scenario_from_document

#: Statuses that are not a finished run: such a row is not kept (``--resume`` reruns it).
UNFINISHED = ("interrupted",)


@dataclass(frozen=True)
class RunTask:
    """What a worker needs for one run.

    Attributes
    ----------
    run_id : str
    document : dict
        The run's scenario document (the FMU path as on the machine that made it).
    fmu_sha256 : str or None
        Content hash of an FMU file plant; None for a built-in plant.
    isolate : bool or None
        Run the FMU in a child process; None: as ``fmu-ctrl simulate`` (FMU files only).
    stall_timeout : float
        The isolation watchdog's timeout [s].
    keep_result : bool
        Return the whole result too (to write per-run outputs).
    tracking_tolerance : float or None
        The sweep's tolerance of ``tracks`` [rad]; None: the run's ``output.tracking_tolerance``.
    warm : bool
        Start an in-process run from the FMU instance the worker kept from its
        last run of that FMU, reset (:mod:`fmu_ctrl.fmu.warm`), and an isolated
        one in the isolation child the worker kept for that FMU, which keeps
        the instance the same way (:mod:`fmu_ctrl.isolation.kept`); False:
        extract, load and instantiate afresh, in a new child when isolated
        (the cold path, for comparison).
    """

    run_id: str
    document: dict[str, Any]
    fmu_sha256: str | None
    isolate: bool | None
    stall_timeout: float
    keep_result: bool = False
    tracking_tolerance: float | None = None
    warm: bool = True


@dataclass
class RunOutcome:
    """A worker's answer: the row, the wall time, and the result when asked for."""

    run_id: str
    row: dict[str, Any]
    wall_time: float
    result: Any = None


def run_task(task: RunTask, fmu_bytes: bytes | None = None) -> RunOutcome:
    """Run one sweep run and return its row; never raises for a failing run.

    Parameters
    ----------
    task : RunTask
    fmu_bytes : bytes, optional
        The FMU file's content, sent by the client when the worker may not see
        its path (Dask); written once per worker into a local cache.

    Returns
    -------
    RunOutcome
    """
    started = time.perf_counter()
    try:
        result, scenario = simulate_task(task, fmu_bytes)
    except Exception as exc:  # noqa: BLE001 - any failure of one run is that run's row
        row = {"status": "failed", "end_time": 0.0, "message": exception_line(exc)}
        return RunOutcome(task.run_id, row, time.perf_counter() - started)
    row = result_row(result, scenario)
    kept = result if task.keep_result else None
    return RunOutcome(task.run_id, row, time.perf_counter() - started, kept)


def exception_line(exc: BaseException) -> str:
    """Return an exception as one line: its message, or its type when it has none."""
    text = " ".join(str(exc).split())
    return text or type(exc).__name__


def simulate_task(task: RunTask, fmu_bytes: bytes | None) -> tuple[Any, Any]:
    """Load the run's scenario and simulate it as ``fmu-ctrl simulate`` would."""
    document = task.document
    if task.fmu_sha256 is not None:
        from fmu_ctrl.sweep.fmu_cache import local_fmu

        local = local_fmu(document["plant"]["fmu"], task.fmu_sha256, fmu_bytes)
        document = {**document, "plant": {**document["plant"], "fmu": str(local)}}
    source = f"run {task.run_id}"
    scenario = scenario_from_document(document, Path(f"{task.run_id}.json"), source)
    # Per-run files are written by the sweep's client, never by the worker.
    tolerance = task.tracking_tolerance
    if tolerance is None:
        tolerance = scenario.output.tracking_tolerance
    output = OutputConfig(Path("."), False, False, False, tracking_tolerance=tolerance)
    scenario = replace(scenario, output=output)
    isolate = task.isolate
    if isolate is None:
        isolate = scenario.plant.builtin_model is None
    if not isolate:
        from fmu_ctrl.fmu.warm import reusing_instances
        from fmu_ctrl.sim.master import simulate

        fmu = resolved_fmu(scenario.plant, task.fmu_sha256)
        if not task.warm:
            return simulate(scenario, fmu=fmu), scenario
        with reusing_instances():  # the FMU's instance kept for the next run, reset
            return simulate(scenario, fmu=fmu), scenario
    allow_child_processes()
    if task.warm:  # in the child this worker keeps for the FMU, reset between runs
        from fmu_ctrl.isolation.kept import simulate_kept

        fmu = resolved_fmu(scenario.plant, task.fmu_sha256)
        key = resolution_key(scenario.plant, task.fmu_sha256)
        return simulate_kept(scenario, fmu, key, task.stall_timeout), scenario
    from fmu_ctrl.isolation.child import simulate_isolated

    return simulate_isolated(scenario, stall_timeout=task.stall_timeout), scenario


#: This worker process's plant FMUs, found, checked and parsed once (see :func:`resolved_fmu`).
_RESOLVED: dict[tuple[Any, ...], Any] = {}


def resolved_fmu(plant: Any, sha256: str | None) -> Any:
    """Return the run's plant FMU resolved as ``simulate`` would, once per worker process.

    A sweep runs one plant many times: finding it (for the built-in arm, the
    hash check of its build), checking its archive and parsing its
    ``modelDescription.xml`` give the same answer every run, and were most of
    a short run's cost outside its loop.  The key holds what the answer
    depends on: the FMU named (and the built-in one's FMI version), its content
    hash (an edited FMU file is a new key), whether its sources may be compiled
    and the archive limits it was checked against.
    """
    from fmu_ctrl.fmu.preflight import resolve_fmu

    key = resolution_key(plant, sha256)
    if key not in _RESOLVED:
        _RESOLVED[key] = resolve_fmu(plant)
    return _RESOLVED[key]


def resolution_key(plant: Any, sha256: str | None) -> tuple[Any, ...]:
    """Return what resolving the plant's FMU depends on (see :func:`resolved_fmu`)."""
    return (plant.fmu, plant.fmi_version, plant.compile_sources, sha256, plant.archive_limits)


def allow_child_processes() -> None:
    """Let this process start the isolation child even if it is a daemonic process.

    A Dask nanny starts its worker as a daemonic ``multiprocessing`` process,
    and ``multiprocessing`` refuses children to daemons because a daemon is
    terminated without waiting for them, which could orphan them.  Our child
    cannot outlive us unnoticed: it is itself a daemon of this process, it
    exits on a broken pipe, and the isolation's watchdog kills it on a stall.
    So the flag is cleared for this process (only the check reads it).
    """
    process = multiprocessing.current_process()
    if process.daemon:
        process._config["daemon"] = False  # noqa: SLF001 - the documented check reads this


def result_row(result: Any, scenario: Any) -> dict[str, Any]:
    """Return the run's status, end time, tracking verdict and summary metrics as a row.

    ``tracks``, ``time_to_track`` and ``late_sign_changes`` are those of summary.json's
    ``tracking`` block (:func:`fmu_ctrl.outputs.metrics.tracking_verdict`);
    ``time_to_track`` is the latest joint's (None when a joint never settles), the
    other metrics are maxima over the joints.
    """
    from fmu_ctrl.outputs.metrics import nussbaum_diagnostics, tracking_metrics, tracking_verdict

    data = result.data
    verdict = tracking_verdict(data, result.status, scenario.output.tracking_tolerance)
    joints = verdict["time_to_track"]
    row: dict[str, Any] = {
        "status": result.status,
        "end_time": float(result.end_time),
        "message": " ".join(result.message.split()),
        "tracks": verdict["tracks"],
        "time_to_track": None if None in joints or not joints else max(joints),
        "joint_time_to_track": joints,
        "late_sign_changes": verdict["late_sign_changes"],
    }
    if len(data) > 1:
        metrics = tracking_metrics(data)
        for key in (
            "max_abs_e_last_quarter",
            "rms_e_last_quarter",
            "final_abs_e",
            "max_abs_u",
            "iae",
        ):  # iae: read by fmu-ctrl tune (the journal keeps it, not runs.csv)
            row[key] = max(metrics[key])
        row["peak_abs_e"] = max(metrics["max_abs_e"])
        nussbaum = nussbaum_diagnostics(data)
        row["final_zeta"] = nussbaum["final_zeta"]
        row["N_sign_changes"] = nussbaum["N_sign_changes"]
    return row
