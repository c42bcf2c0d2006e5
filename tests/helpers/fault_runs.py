"""Runs of the paper's controller on the fault-injection FMUs: scenario files and their results."""

import csv
import json
from pathlib import Path

import pytest

from helpers import PAPER

# The same faults in-process and in a watched child: the child reports the same line.
PLACES = [pytest.param("--no-isolate", id="in-process"), pytest.param("--isolate", id="isolated")]


def fault_scenario(directory: Path, fmu: Path, stop_time: float = 3.0, **simulation) -> Path:
    """The paper's controller on a fault FMU with the default mapping u[i], q[i], qd[i]."""
    doc = json.loads(PAPER.read_text())
    doc["name"] = fmu.stem
    doc["plant"] = {"fmu": str(fmu)}
    doc["simulation"].update(stop_time=stop_time, **simulation)
    doc["output"] = {"directory": str(directory / "results"), "figures": False}
    path = directory / f"{fmu.stem}.json"
    path.write_text(json.dumps(doc))
    return path


def results(directory: Path) -> tuple[list[list[float]], dict]:
    with (directory / "results" / "results.csv").open(newline="") as handle:
        rows = [[float(v) for v in row] for row in list(csv.reader(handle))[1:]]
    return rows, json.loads((directory / "results" / "summary.json").read_text())
