"""Writing a run's results: results.csv, summary.json and the figures.

Every file is written to a temporary name in the target folder and renamed
into place, so an interrupted write never leaves a file that looks complete.
The figures are drawn by a figure worker when ``simulate`` started one
(:mod:`fmu_ctrl.outputs.figure_worker`): it draws them while results.csv is written
here, and summary.json waits for its last file.
"""

import hashlib
import io
import json
from collections.abc import Callable, Iterator
from functools import partial
from os import PathLike
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from fmu_ctrl.files import file_sha256
from fmu_ctrl.outputs.directory import (
    OutputDirectory,
    OutputWriteError,
    atomic_write_bytes,
    os_reason,
)
from fmu_ctrl.outputs.summary import summary_document
from fmu_ctrl.scenario.scenario import Scenario
from fmu_ctrl.sim.recording import SimulationResult

if TYPE_CHECKING:
    from fmu_ctrl.outputs.figure_worker import FigureFiles, FigureWorker

CSV_FORMAT = "%.17g"  # round-trips every double: no precision lost


def results_csv(data: np.ndarray) -> bytes:
    """Return the results as CSV: a header of FMI-style names, ``time`` first."""
    buffer = io.StringIO()
    header = ",".join(f'"{name}"' for name in data.dtype.names)
    table = np.column_stack([data[name] for name in data.dtype.names]) if len(data) else None
    buffer.write(header + "\n")
    if table is not None:
        # + 0.0 turns -0.0 into 0.0, which otherwise prints as "-0".
        np.savetxt(buffer, table + 0.0, fmt=CSV_FORMAT, delimiter=",")
    return buffer.getvalue().encode("ascii")


def results_mat(data: np.ndarray) -> bytes:
    """Return ``results.mat`` (:mod:`fmu_ctrl.outputs.mat`, imported on use: scipy.io)."""
    from fmu_ctrl.outputs.mat import results_mat as mat_bytes

    return mat_bytes(data)


def run_labels(result: SimulationResult, scenario: Scenario) -> dict[str, Any]:
    """Return what the figures say besides the data (:class:`~.plots.RunLabels`' fields)."""
    # The units travel in the FMU's identity: the FMU is not opened again after the run.
    unit = result.fmu.command_unit(scenario.plant.inputs)
    return {"scenario": scenario.name, "status": str(result.status),
            "end_time": result.end_time, "command_unit": unit}  # fmt: skip


def run_figure_files(
    result: SimulationResult,
    scenario: Scenario,
    summary: dict[str, Any],
    directory: OutputDirectory,
    worker: "FigureWorker | None",
) -> "FigureFiles":
    """Return the run's figure files: drawn by `worker` if given, else in this process."""
    from fmu_ctrl.outputs.figure_worker import FigureFiles, render_request

    times = summary["nussbaum"]["N_sign_change_times"]
    labels = run_labels(result, scenario)

    def draw_here() -> dict[str, Callable[[], bytes]]:
        from fmu_ctrl.outputs.plots import RunLabels, figure_files  # matplotlib: only now

        formats, dpi = scenario.output.figure_formats, scenario.output.dpi
        return figure_files(result.data, RunLabels(**labels), times, formats, dpi)

    request = render_request(result.data, labels, times, directory.path)
    return FigureFiles(worker, request, draw_here)


def json_safe(value: Any) -> Any:
    """Return `value` with every non-finite float replaced by None (JSON has no NaN)."""
    if isinstance(value, float):
        return value if np.isfinite(value) else None
    if isinstance(value, dict):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_safe(v) for v in value]
    return value


def write_outputs(
    result: SimulationResult,
    scenario: Scenario,
    directory: "OutputDirectory | str | PathLike[str]",
    late_interrupt: Callable[[], bool] | None = None,
    figure_worker: "FigureWorker | None" = None,
) -> list[Path]:
    """Write the files the scenario asks for into `directory`; return them.

    The previous run's files there are removed first (summary.json before
    anything else), so old and new files never stand side by side; each new
    file is written atomically; summary.json comes last.

    Parameters
    ----------
    result : SimulationResult
        A complete or partial run.
    scenario : Scenario
    directory : OutputDirectory, str or path
        Checked and locked (:class:`fmu_ctrl.outputs.directory.OutputDirectory`), or a
        plain folder, which is created, checked and locked here for the write.
    late_interrupt : callable, optional
        Asked just before summary.json is written: when it says an interrupt
        arrived while the files were written, a complete run is recorded as
        ``interrupted`` (the exit status is 130 then, and the two must agree).
    figure_worker : FigureWorker, optional
        Draws the figures while the other files are written
        (:func:`fmu_ctrl.outputs.figure_worker.figure_worker_for`); without one they
        are drawn here.

    Returns
    -------
    list of Path

    Raises
    ------
    OutputWriteError
        Naming the file that could not be written and why; the files written
        before it are kept (and listed in the message).

    Examples
    --------
    >>> import fmu_ctrl
    >>> scenario = fmu_ctrl.load_scenario("scenarios/paper.json")  # doctest: +SKIP
    >>> result = fmu_ctrl.simulate(scenario)  # doctest: +SKIP
    >>> files = fmu_ctrl.write_outputs(result, scenario, "results/paper")  # doctest: +SKIP
    """
    if not isinstance(directory, OutputDirectory):
        with OutputDirectory(Path(directory)) as opened:
            return write_outputs(result, scenario, opened, late_interrupt, figure_worker)
    writers, figures = file_writers(result, scenario, directory, late_interrupt, figure_worker)
    return files_in_order(directory, writers, figures)


def files_in_order(
    directory: OutputDirectory,
    writers: dict[str, Callable[[Path], None]],
    figures: "FigureFiles | None",
) -> list[Path]:
    """Write the files of :func:`write_outputs` (the previous run's removed first); return them."""
    from fmu_ctrl.outputs.figure_worker import FigureFailed

    written: list[Path] = []
    try:
        directory.remove_previous(keep=set(writers))
        if figures is not None:
            figures.start()  # the worker draws while results.csv is written here
        # Appended one by one, so a failure part-way still reports the files before it.
        for path in files_written(directory, writers):
            written.append(path)
    except FigureFailed as exc:  # the worker could not write one: say what it did write
        kept = written + [directory.path / n for n in figures.delivered() if n not in
                          {p.name for p in written}]  # fmt: skip
        raise failure(directory, exc.name, exc.reason, kept) from None
    except OSError as exc:
        raise write_failure(exc, directory, written) from None
    return written


def file_writers(
    result: SimulationResult,
    scenario: Scenario,
    directory: OutputDirectory,
    late_interrupt: Callable[[], bool] | None,
    figure_worker: "FigureWorker | None",
) -> tuple[dict[str, Callable[[Path], None]], "FigureFiles | None"]:
    """Return the writer of each file the scenario asks for, in writing order, and the figures."""
    summary = summary_document(result, scenario)
    writers: dict[str, Callable[[Path], None]] = {}
    formats = scenario.output.formats
    if scenario.output.csv and "csv" in formats:
        writers["results.csv"] = lambda path: atomic_write_bytes(path, results_csv(result.data))
    if "mat" in formats:
        writers["results.mat"] = lambda path: atomic_write_bytes(path, results_mat(result.data))
    figures = None
    if scenario.output.figures and len(result.data) > 1:
        figures = run_figure_files(result, scenario, summary, directory, figure_worker)
        writers |= {name: partial(figures.write, name) for name in figures.names}
    if scenario.output.summary:
        # Last, so a summary.json on disk means every other file is already in place.
        writers["summary.json"] = PayloadWriter(lambda: summary_json(summary, late_interrupt))
    return writers, figures


class PayloadWriter:
    """A writer whose bytes are known before the file is written (the manifest records them)."""

    def __init__(self, make: Callable[[], bytes]) -> None:
        self.make = make

    def __call__(self, path: Path) -> None:
        """Write the bytes to `path`."""
        atomic_write_bytes(path, self.make())


def files_written(
    directory: OutputDirectory, writers: dict[str, Callable[[Path], None]]
) -> Iterator[Path]:
    """Write the files in order and yield each once in place; the manifest lists them all.

    The manifest records each file's sha256 as written (read back: the figure
    worker writes its own), so a later run removes only files it can show are
    fmu-ctrl's.
    """
    files: dict[str, str | None] = {}
    for name, write in writers.items():
        path = directory.path / name
        if isinstance(write, PayloadWriter):  # the manifest first: it must list the summary too
            payload = write.make()
            files[name] = hashlib.sha256(payload).hexdigest()
            directory.write_manifest(files)
            atomic_write_bytes(path, payload)
        else:
            write(path)
            files[name] = file_sha256(path, follow_links=False)
        yield path
    if "summary.json" not in writers:
        directory.write_manifest(files)


def summary_json(summary: dict[str, Any], late_interrupt: Callable[[], bool] | None) -> bytes:
    """Return summary.json, marked interrupted when a signal came while files were written."""
    if late_interrupt is not None and late_interrupt() and summary["status"] == "ok":
        summary = summary | {
            "status": "interrupted",
            "message": "interrupted by the user while the results were written "
            "(the run itself reached its stop time)",
        }
    text = json.dumps(json_safe(summary), indent=2, allow_nan=False, default=str) + "\n"
    return text.encode("utf-8")


def write_failure(
    exc: OSError, directory: OutputDirectory, written: list[Path]
) -> OutputWriteError:
    """Return the one-line error for a file that could not be written after the run."""
    name = Path(exc.filename).name if exc.filename else "a results file"
    if name.startswith(".") and name.endswith(".part"):
        name = name[1:].rsplit(".", 2)[0]  # the temporary name of the file being written
    return failure(directory, name, os_reason(exc), written)


def failure(
    directory: OutputDirectory, name: str, reason: str, written: list[Path]
) -> OutputWriteError:
    """Return ``could not write DIR/NAME: REASON (kept: ...)``."""
    kept = ", ".join(p.name for p in written) or "nothing"
    return OutputWriteError(f"could not write {directory.path / name}: {reason} (kept: {kept})")


def output_file_names(scenario: Scenario) -> tuple[str, ...]:
    """Return every file name a run of `scenario` may write into its output folder.

    ``simulate`` refuses a folder where one of them is a file fmu-ctrl did not
    write (:meth:`~fmu_ctrl.outputs.directory.OutputDirectory.refuse_foreign`):
    the user's own ``positions.png`` is never replaced, as their results.csv is not.
    """
    from fmu_ctrl.outputs.figure_data import figure_file_names

    output = scenario.output
    names = ["results.csv", "results.mat"]
    if output.figures:
        names += figure_file_names(output.figure_formats)
    return (*names, "summary.json")
