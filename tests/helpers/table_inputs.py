"""Table inputs for the tests: the paper's cosines as a table, a disturbed scenario."""

import copy
import json
from pathlib import Path

import numpy as np

from helpers import DATA, PAPER

TABLES = DATA / "table_inputs"
#: The paper's scenario, q_d from its cosines sampled every 10 ms (paper_cosines.csv), 4 s.
TABLE_SCENARIO = TABLES / "paper_table.json"


def document(path: Path) -> dict:
    return json.loads(path.read_text())


def write_table(path: Path, header: str, rows: list[list[float]]) -> Path:
    lines = [header] + [",".join(repr(float(v)) for v in row) for row in rows]
    path.write_text("\n".join(lines) + "\n")
    return path


def paper_sinusoid(**simulation: object) -> dict:
    doc = document(TABLE_SCENARIO)
    doc["reference"] = document(PAPER)["reference"]
    doc["simulation"].update(simulation)
    return doc


def table_twin(doc: dict) -> dict:
    twin = copy.deepcopy(doc)
    twin["reference"] = {"type": "table", "file": str(TABLES / "paper_cosines.csv")}
    return twin


def max_position_gap(a, b) -> float:
    assert a.status == "ok" and b.status == "ok"
    np.testing.assert_array_equal(a.data["time"], b.data["time"])
    return max(float(np.max(np.abs(a.data[n] - b.data[n]))) for n in ("q[1]", "q[2]"))


def disturbed(tmp_path: Path, mode: str, interface: str | None = None) -> dict:
    """The paper's arm with input scales 2 and 0.5 and a ramp-and-step disturbance, 1 s."""
    doc = paper_sinusoid(stop_time=1.0, rtol=1e-8, atol=1e-10)
    if mode == "sampled":
        doc["simulation"] = {"mode": "sampled", "period": 0.001, "stop_time": 1.0,
                             "output_interval": 0.01}  # fmt: skip
    if interface:
        doc["plant"]["interface"] = interface
    doc["plant"]["inputs"] = [{"name": "u[1]", "scale": 2.0}, {"name": "u[2]", "scale": 0.5}]
    rows = [[0.0, 0.0, 1.0], [0.5, 3.0, 1.0], [0.5, -2.0, 4.0], [1.0, -1.0, 4.0]]
    write_table(tmp_path / "tau.csv", "time,tau_d[1],tau_d[2]", rows)
    doc["disturbance"] = {"type": "table", "file": "tau.csv"}
    return doc
