"""Table inputs of a scenario: a reference table and a disturbance-torque table.

``reference: {"type": "table", "file": "ref.csv"}`` and ``disturbance: {"type":
"table", "file": "tau.csv"}`` name CSV files in FMPy's input layout: a header
row ``time,q_d[1],q_d[2],...`` (``time,tau_d[1],...``), then one row of numbers
per sample.  Each file is read through the one bounded reader
(:func:`fmu_ctrl.files.read_regular_file`) and checked here; every problem is
one :class:`~fmu_ctrl.exceptions.ScenarioError` naming the scenario, the field
and the file (a missing column, a value that is not a finite number, too few
rows, times out of order, a joint count that differs from the reference's, a
table that does not cover the run).  A relative file name is relative to the
scenario's folder, as ``plant.fmu`` is.
"""

import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from fmu_ctrl.controllers.disturbance import MIN_DISTURBANCE_ROWS, TableDisturbance
from fmu_ctrl.controllers.reference import MIN_TABLE_ROWS, TableReference
from fmu_ctrl.exceptions import ScenarioError
from fmu_ctrl.files import FileRefused, read_regular_file

TABLE = "table"
#: Largest table file read, bytes (about two million rows of two joints).
MAX_TABLE_BYTES = 64 << 20
COLUMN = re.compile(r"\A(?P<base>[A-Za-z_][A-Za-z0-9_]*)\[(?P<index>[1-9][0-9]*)\]\Z")


@dataclass(frozen=True)
class TableSpec:
    """What one kind of table holds: its scenario key, column base name, rows and times."""

    key: str  # "reference" or "disturbance"
    column: str  # "q_d" or "tau_d"
    min_rows: int
    steps: bool  # a time may repeat once (a step) in the table


REFERENCE_TABLE = TableSpec("reference", "q_d", MIN_TABLE_ROWS, steps=False)
DISTURBANCE_TABLE = TableSpec("disturbance", "tau_d", MIN_DISTURBANCE_ROWS, steps=True)


class TableProblem(Exception):
    """What is wrong in a table file, before the scenario and field are named."""


def is_table(block: Any) -> bool:
    """Return whether a scenario block (``reference``, ``disturbance``) is a table."""
    return isinstance(block, dict) and block.get("type") == TABLE


def table_path(block: dict[str, Any], scenario_path: Path) -> Path:
    """Return the table's file: relative names are relative to the scenario's folder."""
    path = Path(block["file"]).expanduser()
    return path if path.is_absolute() else (scenario_path.parent / path).resolve()


def read_table(
    spec: TableSpec, block: dict[str, Any], source: str, scenario_path: Path, stop_time: float
) -> tuple[np.ndarray, np.ndarray]:
    """Read and check one table file: its times (k,) and values (k, n).

    Raises
    ------
    ScenarioError
        Naming the scenario, ``<key>.file`` and the file.
    """
    path = table_path(block, scenario_path)
    try:
        raw = read_regular_file(path, MAX_TABLE_BYTES)
        times, values = parse_table(raw, spec)
        check_times(times, spec, stop_time)
    except FileRefused as exc:
        raise ScenarioError(source, f"{spec.key}.file", f"{block['file']}: {exc.reason}") from None
    except TableProblem as exc:
        raise ScenarioError(source, f"{spec.key}.file", f"{block['file']}: {exc}") from None
    return times, values


def parse_table(raw: bytes, spec: TableSpec) -> tuple[np.ndarray, np.ndarray]:
    """Return the times and values of a CSV table's bytes, its columns checked.

    Raises
    ------
    TableProblem
    """
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise TableProblem(f"not UTF-8 text (byte {exc.start})") from None
    lines = [(k, line) for k, line in enumerate(text.splitlines(), 1) if line.strip()]
    if not lines:
        raise TableProblem(f"is empty (expected a header: time,{spec.column}[1],...)")
    header = [cell.strip().strip('"').strip() for cell in lines[0][1].split(",")]
    columns = column_order(header, spec)
    rows = [row_values(k, line, header) for k, line in lines[1:]]
    if len(rows) < spec.min_rows:
        raise TableProblem(f"has {len(rows)} rows, at least {spec.min_rows} are needed")
    table = np.array(rows, dtype=float)
    return table[:, 0], table[:, columns]


def column_order(header: list[str], spec: TableSpec) -> list[int]:
    """Return the header positions of ``<column>[1] .. [n]``, checking the header.

    Raises
    ------
    TableProblem
        The first column is not ``time``; a column is unknown, repeated or missing.
    """
    if header[0] != "time":
        raise TableProblem(f"the first column is {header[0]!r}, expected 'time'")
    found: dict[int, int] = {}
    for position, name in enumerate(header[1:], 1):
        match = COLUMN.match(name)
        if match is None or match["base"] != spec.column:
            raise TableProblem(f"unknown column {name!r} (expected {spec.column}[1], ...)")
        index = int(match["index"])
        if index in found:
            raise TableProblem(f"column {name!r} appears twice")
        found[index] = position
    if not found:
        raise TableProblem(f"has no {spec.column}[i] column")
    missing = [i for i in range(1, max(found) + 1) if i not in found]
    if missing:
        raise TableProblem(f"column {spec.column}[{missing[0]}] is missing")
    return [found[i] for i in range(1, len(found) + 1)]


def row_values(number: int, line: str, header: list[str]) -> list[float]:
    """Return one data row's numbers (`number`: its line in the file).

    Raises
    ------
    TableProblem
        A row of another length, a cell that is not a number, NaN or infinite.
    """
    cells = line.split(",")
    if len(cells) != len(header):
        raise TableProblem(f"line {number} has {len(cells)} values, the header {len(header)}")
    values = []
    for name, cell in zip(header, cells, strict=True):
        try:
            value = float(cell)
        except ValueError:
            raise TableProblem(f"line {number}, {name}: {cell.strip()!r} is not a number") from None
        if not math.isfinite(value):
            raise TableProblem(f"line {number}, {name}: {cell.strip()} is not a finite number")
        values.append(value)
    return values


def check_times(times: np.ndarray, spec: TableSpec, stop_time: float) -> None:
    """Check the times increase (a step: one time twice) and cover [0, stop_time].

    Raises
    ------
    TableProblem
    """
    steps = np.diff(times)
    back = np.flatnonzero(steps < 0 if spec.steps else steps <= 0)
    if back.size:
        j = int(back[0]) + 1
        rule = "times must not decrease" if spec.steps else "times must increase"
        raise TableProblem(f"time {times[j]:g} (row {j + 1}) follows {times[j - 1]:g}: {rule}")
    thrice = np.flatnonzero((steps[:-1] == 0) & (steps[1:] == 0))
    if thrice.size:
        raise TableProblem(f"time {times[thrice[0]]:g} appears more than twice (a step: twice)")
    if times[0] > 0.0 or times[-1] < stop_time:
        raise TableProblem(
            f"covers {times[0]:g} to {times[-1]:g} s, the run 0 to {stop_time:g} s "
            "(simulation.stop_time)"
        )


def reference_table(document: dict[str, Any], source: str, path: Path) -> TableReference:
    """Return the table reference of a scenario document (``reference.type`` ``"table"``)."""
    stop = float(document["simulation"]["stop_time"])
    times, values = read_table(REFERENCE_TABLE, document["reference"], source, path, stop)
    return TableReference(times=times, samples=values)


def disturbance_table(
    document: dict[str, Any], source: str, path: Path, joints: int
) -> TableDisturbance | None:
    """Return the disturbance of a scenario document, None without one.

    Raises
    ------
    ScenarioError
        Besides the file's problems: a joint count other than the reference's.
    """
    block = document.get("disturbance")
    if block is None:
        return None
    stop = float(document["simulation"]["stop_time"])
    times, values = read_table(DISTURBANCE_TABLE, block, source, path, stop)
    if values.shape[1] != joints:
        raise ScenarioError(
            source, "disturbance.file",
            f"{block['file']}: has {values.shape[1]} tau_d columns, the reference has "
            f"{joints} joints",
        )  # fmt: skip
    return TableDisturbance(times=times, values=values)


def with_joints(document: dict[str, Any], joints: int) -> dict[str, Any]:
    """Return the document as the joint-counting code reads it: n entries in ``reference.joints``.

    The rest of validation and conversion counts ``reference.joints``; a table
    reference has its joints in its file, so the copy returned has one empty
    entry there per ``q_d[i]`` column.  A sinusoid document is returned as it is.
    """
    if not is_table(document.get("reference")):
        return document
    return {**document, "reference": {**document["reference"], "joints": [{}] * joints}}


def checked_table_inputs(document: dict[str, Any], source: str, path: Path) -> dict[str, Any]:
    """Read and check a document's table files; return it as :func:`with_joints` does.

    Raises
    ------
    ScenarioError
        A table file's problem, a disturbance of another joint count, or
        ``computed_torque`` with a table reference (it takes qdd_d from the cosines).
    """
    reference = document["reference"]
    if is_table(reference) and "joints" in reference:
        raise ScenarioError(
            source, "reference.joints", "is for a sinusoid; a table's joints are its q_d[i] columns"
        )
    if not is_table(reference) and "file" in reference:
        raise ScenarioError(source, "reference.file", 'is for "type": "table"')
    if is_table(reference) and document["controller"].get("type") == "computed_torque":
        raise ScenarioError(
            source, "controller.type", "computed_torque takes qdd_d from a sinusoid "
            "reference; a table reference needs another controller",
        )  # fmt: skip
    joints = (
        reference_table(document, source, path).joints
        if is_table(reference)
        else len(reference["joints"])
    )
    disturbance_table(document, source, path, joints)
    return with_joints(document, joints)


def absolute_table_files(document: dict[str, Any], scenario_path: Path) -> None:
    """Make the table files of a document absolute, in place (a sweep's runs have no folder)."""
    for key in ("reference", "disturbance"):
        block = document.get(key)
        if is_table(block) and isinstance(block.get("file"), str):
            block["file"] = str(table_path(block, scenario_path))


def check_table_coverage(scenario: Any, stop_field: str) -> None:
    """Refuse a stop time changed after the checks (``--stop-time``) past a table's end.

    Raises
    ------
    ScenarioError
        Naming `stop_field` and the table.
    """
    stop = scenario.simulation.stop_time
    for key, table in (("reference", scenario.reference), ("disturbance", scenario.disturbance)):
        times = getattr(table, "times", None)
        if times is not None and times[-1] < stop:
            raise ScenarioError(
                scenario.source, stop_field,
                f"{stop:g} s is past the end of {key}.file ({times[-1]:g} s)",
            )  # fmt: skip
