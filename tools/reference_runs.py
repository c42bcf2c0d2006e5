"""The four reference runs of fmu-ctrl and their short stored results.

The runs: ``scenarios/paper.json``, ``paper_kappa_neg.json``, ``three_link.json``
and ``paper.json`` switched to sampled co-simulation at 0.2 ms.
``tests/sim/test_reference_results.py`` runs each for ``STOP_TIME`` seconds and
compares every column, by name, with the file stored in
``tests/data/reference_results/`` (every ``EVERY``-th row) to 1e-12.

``python tools/reference_runs.py`` regenerates those files.  A change that alters
the numbers on purpose regenerates them in the same commit and says why.
"""

import copy
import csv
import io
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
STORED = ROOT / "tests" / "data" / "reference_results"
RUNS = ("paper", "paper_kappa_neg", "three_link", "paper_sampled_cs")
STOP_TIME = 2.0  #: seconds simulated by the stored runs (short: the test stays cheap)
EVERY = 10  #: one stored row per EVERY output samples


def scenario_document(name: str) -> dict:
    """Return the scenario document of one of the four reference runs (full length)."""
    if name != "paper_sampled_cs":
        return json.loads((ROOT / "scenarios" / f"{name}.json").read_text())
    document = copy.deepcopy(scenario_document("paper"))
    document["name"] = name
    document["plant"]["interface"] = "co_simulation"
    document["simulation"].update(mode="sampled", period=2e-4)
    return document


def short_document(name: str) -> dict:
    """Return the reference run shortened to ``STOP_TIME``, as stored."""
    document = scenario_document(name)
    document["simulation"]["stop_time"] = STOP_TIME
    return document


def run_short(name: str, directory: Path) -> np.ndarray:
    """Run the short reference run in-process; return its results (structured array)."""
    from fmu_ctrl.scenario.scenario import load_scenario
    from fmu_ctrl.sim.master import simulate

    path = directory / f"{name}.json"
    path.write_text(json.dumps(short_document(name)))
    result = simulate(load_scenario(path))
    if result.status != "ok":
        raise RuntimeError(f"{name}: {result.status}: {result.message}")
    return result.data


def stored_text(data: np.ndarray) -> str:
    """Return every EVERY-th row as CSV with exact (repr) floats."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(data.dtype.names)
    for row in data[::EVERY]:
        writer.writerow([repr(float(v)) for v in row])
    return buffer.getvalue()


def read_stored(name: str) -> dict[str, np.ndarray]:
    """Return a stored reference file as columns by name."""
    with (STORED / f"{name}.csv").open(newline="") as handle:
        rows = list(csv.reader(handle))
    table = np.array(rows[1:], dtype=float)
    return {column: table[:, k] for k, column in enumerate(rows[0])}


def main() -> int:
    """Regenerate every stored reference file."""
    import tempfile

    STORED.mkdir(exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        for name in RUNS:
            data = run_short(name, Path(tmp))
            (STORED / f"{name}.csv").write_text(stored_text(data))
            print(f"{name:18s} {len(data[::EVERY]):4d} rows x {len(data.dtype.names)} columns")
    return 0


if __name__ == "__main__":
    sys.exit(main())
