"""``fmu-ctrl sweep``: run every run of a sweep, keep each finished row, write the results.

Each finished run is appended to ``runs.jsonl`` in the output folder the
moment it arrives, so Ctrl-C, a kill or a crash of the client loses no
finished run, and ``--resume`` skips them.  ``runs.csv``, ``sweep.json`` and
the figures are (re)written from that journal at the end, also after Ctrl-C.
"""

import errno
import hashlib
import json
import os
import stat
import time
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from fmu_ctrl.exceptions import FmuCtrlWarning, InputError
from fmu_ctrl.files import file_sha256
from fmu_ctrl.outputs.directory import OutputDirectory, os_reason
from fmu_ctrl.outputs.progress import RunsBar
from fmu_ctrl.outputs.write import atomic_write_bytes
from fmu_ctrl.scenario.builtin_name import builtin_model_named
from fmu_ctrl.scenario.scenario import scenario_from_document
from fmu_ctrl.sweep.file import Sweep
from fmu_ctrl.sweep.output import runs_csv, sweep_document
from fmu_ctrl.sweep.plots import sweep_figures
from fmu_ctrl.sweep.worker import UNFINISHED, RunOutcome, RunTask

JOURNAL = "runs.jsonl"
#: The tables and figures a sweep writes beside its journal (``sweep.json`` last).
ENVELOPE_FIGURES = ("envelope_line.png", "envelope_heatmap.png", "envelope_histogram.png",
                    "envelope_fraction.png")  # fmt: skip
OUTPUT_NAMES = ("runs.csv", *ENVELOPE_FIGURES, "sweep.json")
#: Largest journal ``--resume`` reads (about 1 KiB a run: a million runs).
MAX_JOURNAL_BYTES = 1 << 30


@contextmanager
def sweep_directory(out: Path, resume: bool) -> Iterator[OutputDirectory]:
    """Check and lock a sweep's output folder for the whole sweep, as ``simulate``'s.

    Refused with one line (exit status 2), before any run: a folder that
    cannot hold the results, one another sweep or run holds the lock of, a
    journal, ``runs.csv`` or ``sweep.json`` that is not a regular file (a
    symbolic link), a table or figure of a sweep's names that the manifest
    does not show fmu-ctrl wrote (the user's own), and, without `resume`, a
    journal fmu-ctrl did not finish writing (``--resume`` keeps its runs).
    """
    names = (JOURNAL, "runs.csv", "sweep.json")
    with OutputDirectory(out, names=names, last="sweep.json") as directory:
        directory.refuse_foreign(OUTPUT_NAMES)
        journal = directory.path / JOURNAL
        if not resume and os.path.lexists(journal) and not directory.wrote(JOURNAL):
            raise InputError(
                f"{out}: cannot write results there: {JOURNAL} is there and is not the journal "
                "of a sweep fmu-ctrl finished (a killed sweep, or not fmu-ctrl's): --resume "
                "keeps its runs; or move it"
            )
        yield directory


def open_journal(path: Path, resume: bool) -> tuple[Any, str]:
    """Open the journal for appending (truncated unless `resume`); return it and its text.

    Never through a symbolic link (``O_NOFOLLOW``), a regular file only, at
    most :data:`MAX_JOURNAL_BYTES` read.  A last line without its newline (a
    sweep killed while writing it) is cut off the file and said in a warning,
    so the next record starts on a line of its own.

    Raises
    ------
    InputError
        A link, not a regular file, too large or unreadable.
    """
    flags = os.O_RDWR | os.O_CREAT | os.O_APPEND | os.O_CLOEXEC | getattr(os, "O_NOFOLLOW", 0)
    try:
        fd = os.open(path, flags | getattr(os, "O_NONBLOCK", 0) | (0 if resume else os.O_TRUNC),
                     0o666)  # fmt: skip
    except OSError as exc:
        kind = "a symbolic link" if exc.errno == errno.ELOOP else os_reason(exc)
        raise InputError(f"{path}: cannot use it as the sweep's journal: {kind}") from None
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            raise InputError(f"{path}: cannot use it as the sweep's journal: not a regular file")
        data = os.pread(fd, MAX_JOURNAL_BYTES + 1, 0) if resume else b""
        if len(data) > MAX_JOURNAL_BYTES:
            raise InputError(f"{path}: larger than {MAX_JOURNAL_BYTES >> 30} GiB, not read")
        if data and not data.endswith(b"\n"):
            kept = data.rfind(b"\n") + 1
            os.ftruncate(fd, kept)
            warnings.warn(
                f"{path}: its last line was cut short (a sweep killed while writing it): "
                f"dropped {len(data) - kept} bytes; that run runs again",
                FmuCtrlWarning, stacklevel=2,
            )  # fmt: skip
            data = data[:kept]
        os.set_blocking(fd, True)
        return os.fdopen(fd, "a", encoding="utf-8"), data.decode("utf-8", "replace")
    except BaseException:
        os.close(fd)
        raise


@dataclass
class SweepProgress:
    """Counts and timing of one ``fmu-ctrl sweep`` invocation."""

    total: int
    resumed: int
    done: int = 0
    failed: int = 0
    interrupted: bool = False
    started: float = field(default_factory=time.perf_counter)
    run_wall_times: list[float] = field(default_factory=list)

    def count(self, record: dict[str, Any], wall_time: float) -> None:
        """Count one finished run: its journal `record` and its `wall_time` in its worker."""
        self.done += 1
        self.failed += record["status"] != "ok"
        self.run_wall_times.append(wall_time)


def read_journal(text: str, wanted: set[str]) -> dict[str, dict[str, Any]]:
    """Return the finished records of a journal's text that belong to this sweep, by run id.

    A line that is not a record is ignored (that run is simply run again).
    """
    records: dict[str, dict[str, Any]] = {}
    for line in text.splitlines():
        try:
            record = json.loads(line)
        except json.JSONDecodeError:
            continue
        if isinstance(record, dict) and record.get("run_id") in wanted and current(record):
            records[record["run_id"]] = record
    return records


def current(record: dict[str, Any]) -> bool:
    """Whether a journal record has this layout's row (a run with results has ``tracks``).

    A record of an older fmu-ctrl lacks the tracking verdict: it is run again.
    """
    return record.get("status") == "failed" or "tracks" in record


def run_tasks(
    sweep: Sweep, skip: set[str], isolate: bool | None, timeout: float, warm: bool = True
) -> list[RunTask]:
    """Return the tasks of the runs not finished yet, in sweep order (`warm`: see RunTask)."""
    keep = any(sweep.run_outputs.values())
    tasks = []
    digests: dict[str, str] = {}
    for run in sweep.runs:
        if run.run_id in skip:
            continue
        sha = fmu_digest(run.document["plant"]["fmu"], digests)
        tasks.append(RunTask(run.run_id, run.document, sha, isolate, timeout, keep,
                             sweep.tracking_tolerance, warm))  # fmt: skip
    return tasks


def fmu_digest(fmu: str, digests: dict[str, str]) -> str | None:
    """Return the sha256 of a plant's FMU file (None for a built-in plant), once per path."""
    if builtin_model_named(fmu) is not None:
        return None
    if fmu not in digests:
        digests[fmu] = file_sha256(Path(fmu))
    return digests[fmu]


def run_sweep(
    sweep: Sweep,
    out: Path,
    executor: Any,
    resume: bool = False,
    isolate: bool | None = None,
    timeout: float = 60.0,
    quiet: bool = False,
    warm: bool = True,
) -> tuple[dict[str, dict[str, Any]], SweepProgress]:
    """Run the sweep's unfinished runs on `executor`, journaling each finished one.

    Parameters
    ----------
    sweep : Sweep
    out : Path
        Output folder (created).
    executor : LocalExecutor or DaskExecutor
    resume : bool
        Keep the finished runs of an earlier invocation and skip them.
    isolate : bool or None
        As ``fmu-ctrl simulate --isolate``; None: FMU files isolated.
    timeout : float
        Watchdog timeout of an isolated run [s].
    quiet : bool
        No progress bar.
    warm : bool
        Workers reuse a run's FMU instance for the next run of that FMU, reset
        (:mod:`fmu_ctrl.fmu.warm`); False: every run loads it afresh.

    Returns
    -------
    records : dict
        Every finished run's record by run id (earlier ones included when resuming).
    progress : SweepProgress
    """
    out.mkdir(parents=True, exist_ok=True)
    sink, text = open_journal(out / JOURNAL, resume)
    ids = {run.run_id for run in sweep.runs}
    records = read_journal(text, ids) if resume else {}
    tasks = run_tasks(sweep, set(records), isolate, timeout, warm)
    progress = SweepProgress(total=len(sweep.runs), resumed=len(records))
    labels = {run.run_id: run.labels for run in sweep.runs}
    documents = {run.run_id: run.document for run in sweep.runs}
    with sink, RunsBar(progress.total, progress.resumed, quiet) as bar:
        try:
            for outcome in executor.outcomes(tasks):
                record = keep_outcome(outcome, labels[outcome.run_id], sink)
                if record is None:
                    continue
                records[outcome.run_id] = record
                progress.count(record, outcome.wall_time)
                if outcome.result is not None:
                    write_run_outputs(outcome, documents[outcome.run_id], sweep, out)
                bar.update(progress.failed)
        except KeyboardInterrupt:
            progress.interrupted = True
            executor.cancel()
    return records, progress


def keep_outcome(outcome: RunOutcome, labels: dict[str, Any], sink: Any) -> dict | None:
    """Append a finished run to the journal (flushed to disk) and return its record."""
    if outcome.row["status"] in UNFINISHED:
        return None
    record = {"run_id": outcome.run_id, "labels": labels, **outcome.row}
    sink.write(json.dumps(record, allow_nan=True) + "\n")
    sink.flush()
    os.fsync(sink.fileno())
    return record


def write_run_outputs(outcome: RunOutcome, document: dict, sweep: Sweep, out: Path) -> None:
    """Write the files ``run_outputs`` asks for into ``runs/<run id>/``."""
    from dataclasses import replace

    from fmu_ctrl.outputs.directory import OutputDirectory
    from fmu_ctrl.outputs.write import write_outputs
    from fmu_ctrl.scenario.scenario import OutputConfig

    scenario = scenario_from_document(document, Path(f"{outcome.run_id}.json"), sweep.source)
    folder = out / "runs" / outcome.run_id
    flags = sweep.run_outputs
    output = OutputConfig(folder, flags["csv"], flags["summary"], flags["figures"],
                          tracking_tolerance=sweep.tracking_tolerance)  # fmt: skip
    # The run's folder has simulate's guarantees: checked, locked, its manifest kept.
    with OutputDirectory(folder) as directory:
        write_outputs(outcome.result, replace(scenario, output=output), directory)


def write_sweep_outputs(
    records: dict[str, dict[str, Any]],
    sweep: Sweep,
    progress: Any,
    out: Path | OutputDirectory,
    executor: dict,
) -> list[Path]:
    """Write ``runs.csv``, the figures, then ``sweep.json`` (last: it means the rest is there).

    `out` is the folder :func:`sweep_directory` checked and locked (a path: it
    is checked and locked here).  The manifest records every file's sha256
    (the journal's too); while they are replaced it holds the old and the new
    content, so a sweep killed part-way leaves nothing the next one refuses.
    The previous sweep's ``sweep.json`` and its figures this one does not draw
    again are removed first, when the manifest shows they are fmu-ctrl's.
    """
    if not isinstance(out, OutputDirectory):
        with sweep_directory(out, resume=True) as directory:
            return write_sweep_outputs(records, sweep, progress, directory, executor)
    payloads = {"runs.csv": runs_csv(records, sweep), **sweep_figures(records, sweep)}
    document = sweep_document(records, sweep, progress, executor)
    text = json.dumps(document, indent=2, allow_nan=False, default=str) + "\n"
    payloads["sweep.json"] = text.encode("utf-8")
    previous = out.previous_files()
    out.remove_previous(keep=set(payloads) | {JOURNAL})
    new = {name: hashlib.sha256(payload).hexdigest() for name, payload in payloads.items()}
    new[JOURNAL] = file_sha256(out.path / JOURNAL, follow_links=False)
    both = {name: sorted(previous.get(name, frozenset()) | {digest}) for name, digest in
            new.items() if digest is not None}  # fmt: skip
    out.write_manifest(both)
    written = []
    for name, payload in payloads.items():
        written.append(out.path / name)
        atomic_write_bytes(written[-1], payload)
    out.write_manifest(new)
    return written
