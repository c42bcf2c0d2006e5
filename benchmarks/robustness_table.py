"""The robustness table of docs/deployment.md: the paper's law and the deployment layer, sampled.

Runs kappa x period x command limit (4 x 3 x 3 = 36 cells), each with the layer
off (the paper's law; with a limit, u plainly clipped: the layer with only
``u_max`` and ``anti_windup: "none"``) and on (``scenarios/deployed.json``'s
layer with that cell's limit), 60 s of sampled co-simulation of the built-in
arm through :func:`fmu_ctrl.sim.master.simulate`, two runs at a time in separate
processes.  Then the pythonfmu vendor arm of ``tests/data/vendor/`` with kappa = -I at
0.2 ms, layer on.  Writes the Markdown table between the markers of
docs/deployment.md and prints it.

    .venv/bin/python benchmarks/robustness_table.py            # the full table (~1 h on 2 cores)
    .venv/bin/python benchmarks/robustness_table.py --stop 5   # a quick look, not written
    .venv/bin/python benchmarks/robustness_table.py --only on --rows on.jsonl
        # rerun the layer-on cells and the vendor arm (the cells that did not track
        # first); the layer-off rows are read back from the table in the doc
"""

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from fmu_ctrl.controllers.deployment import Deployment  # noqa: E402
from fmu_ctrl.scenario.scenario import Scenario, load_scenario  # noqa: E402
from fmu_ctrl.sim.master import simulate  # noqa: E402

DOC = ROOT / "docs" / "deployment.md"
BEGIN, END = "<!-- robustness table: begin -->", "<!-- robustness table: end -->"
KAPPAS = {
    "I": [[1.0, 0.0], [0.0, 1.0]],
    "-I": [[-1.0, 0.0], [0.0, -1.0]],
    "[[2,0.3],[0.2,1.5]]": [[2.0, 0.3], [0.2, 1.5]],
    "-[[1.5,0.2],[0.1,0.8]]": [[-1.5, -0.2], [-0.1, -0.8]],
}
PERIODS = (1e-3, 5e-4, 2e-4)
LIMITS = (None, 300.0, 150.0)
TAIL = 10.0  # s: max |e| is taken over the last TAIL seconds
TRACKS = 0.1  # rad: the goal on that max |e|


def cell_scenario(
    base: Scenario, kappa: list[list[float]] | None, period: float, u_max: float | None,
    layer: bool, stop: float,
) -> Scenario:  # fmt: skip
    """Return a layer-on scenario changed to one cell of the table (kappa None: the plant's)."""
    plant = base.plant
    if kappa is not None:
        entries = {
            f"kappa[{i + 1},{j + 1}]": v for i, row in enumerate(kappa) for j, v in enumerate(row)
        }
        plant = replace(plant, parameters={**plant.parameters, **entries})
    if layer:
        limits = (u_max, u_max) if u_max is not None else None
        deployment = replace(base.controller.deployment, u_max=limits)
    elif u_max is not None:
        deployment = Deployment(u_max=(u_max, u_max), anti_windup="none")
    else:
        deployment = None
    simulation = replace(base.simulation, period=period, stop_time=stop)
    return replace(
        base,
        plant=plant,
        simulation=simulation,
        controller=replace(base.controller, deployment=deployment),
    )


def measure(args: tuple) -> dict:
    """Run one cell and return its row of the table."""
    source, kappa_name, period, u_max, layer, stop = args
    base = load_scenario(source)
    scenario = cell_scenario(base, KAPPAS.get(kappa_name), period, u_max, layer, stop)
    started = time.perf_counter()
    result = simulate(scenario)
    wall = time.perf_counter() - started
    return {
        "kappa": kappa_name, "period": period, "u_max": u_max, "layer": layer,
        **row_figures(result, stop), "wall": wall,
    }  # fmt: skip


def row_figures(result, stop: float) -> dict:
    """Return status, end time, tail error, max |u| and time at a bound of a run."""
    data = result.data
    joints = sum(1 for name in data.dtype.names if name.startswith("e["))
    tail = data["time"] >= stop - TAIL
    errors = [float(np.max(np.abs(data[f"e[{i}]"][tail]))) if tail.any() else math.nan
              for i in range(1, joints + 1)]  # fmt: skip
    u_peak = [float(np.max(np.abs(data[f"u[{i}]"]))) for i in range(1, joints + 1)]
    bounds = result.bounds["fraction_of_steps"] if result.bounds else None
    at_bound = None
    if bounds is not None:
        at_bound = max([bounds["guard_active"], *bounds["u_saturated"], *bounds["rate_limited"]])
    complete = result.status == "ok" and result.end_time >= stop - 1e-9
    return {
        "status": result.status, "end": result.end_time, "e_tail": errors, "u_peak": u_peak,
        "at_bound": at_bound, "guard": bounds["guard_active"] if bounds else None,
        "saturated": max(bounds["u_saturated"]) if bounds else None,
        "tracks": complete and all(e <= TRACKS for e in errors),
        "message": result.message,
    }  # fmt: skip


def vendor_scenario(directory: Path, stop: float) -> Path:
    """Build the pythonfmu vendor arm and write a kappa = -I, 0.2 ms, layer-on scenario for it."""
    source = ROOT / "tests" / "data" / "vendor" / "vendor_arm.py"
    env = {**os.environ, "PYTHONDONTWRITEBYTECODE": "1"}
    command = [sys.executable, "-m", "pythonfmu", "build", "-f", str(source), "-d", str(directory)]
    subprocess.run(command, check=True, capture_output=True, env=env)
    document = json.loads((ROOT / "scenarios" / "vendor_arm.json").read_text())
    deployed = json.loads((ROOT / "scenarios" / "deployed.json").read_text())
    document["plant"]["fmu"] = str(directory / "vendor_arm.fmu")
    document["plant"]["parameters"].update({"arm.kappa11": -1.0, "arm.kappa22": -1.0})
    document["controller"]["deployment"] = deployed["controller"]["deployment"]
    document["design"] = {"inertia_range": [0.137386, 5.76261]}  # the built-in arm's (same physics)
    document["simulation"].update({"period": 2e-4, "stop_time": stop})
    path = directory / "vendor_deployed.json"
    path.write_text(json.dumps(document))
    return path


def fmt(value: float | None, spec: str) -> str:
    """Return a table cell: a number, or a dash when there is none."""
    return (
        "–"
        if value is None or (isinstance(value, float) and math.isnan(value))
        else format(value, spec)
    )


def markdown(rows: list[dict]) -> str:
    """Return the rows as a Markdown table."""
    lines = [
        "| kappa | h [ms] | u_max [N·m] | layer | status | end [s] | max\\|e\\| last 10 s [rad] "
        "| max\\|u\\| [N·m] | time at a bound | tracks | wall [s] |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        limit = "none" if r["u_max"] is None else f"{r['u_max']:g}"
        errors = ", ".join(fmt(e, ".3f") for e in r["e_tail"])
        u_peak = ", ".join(fmt(u, ".0f") for u in r["u_peak"])
        lines.append(
            f"| {r['kappa']} | {r['period'] * 1e3:g} | {limit} | {'on' if r['layer'] else 'off'} "
            f"| {r['status']} | {fmt(r['end'], '.2f')} | {errors} | {u_peak} "
            f"| {fmt(r['at_bound'], '.1%')} | {verdict(r)} | {fmt(r['wall'], '.0f')} |"
        )
    return "\n".join(lines)


def verdict(row: dict) -> str:
    """Return the "tracks" cell of a row."""
    if row["status"] == NOT_RUN:
        return "–"
    return "yes" if row["tracks"] else "**no**"


def write_table(text: str) -> None:
    """Replace what is between the markers of docs/deployment.md with `text`."""
    doc = DOC.read_text()
    head, rest = doc.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    DOC.write_text(f"{head}{BEGIN}\n{text}\n{END}{tail}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--stop", type=float, default=60.0, help="stop time of every run, s")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument(
        "--rows", type=Path, help="JSON-lines file: rows already in it are not run again"
    )
    parser.add_argument(
        "--only",
        choices=("on", "off"),
        help="run only the layer-on (with the vendor arm) or layer-off cells; the other"
        " half is taken from --rows or, failing that, from the table now in docs/deployment.md",
    )
    parser.add_argument(
        "--table-only",
        action="store_true",
        help="run nothing: write the table from --rows, cells not in it marked 'not run'",
    )
    args = parser.parse_args()
    source = str(ROOT / "scenarios" / "deployed.json")
    # Shortest period last: a whole period's cells, on and off, come in before the next.
    jobs = [
        (source, kappa, period, u_max, layer, args.stop)
        for period in PERIODS for layer in (True, False)
        for kappa in KAPPAS for u_max in LIMITS
    ]  # fmt: skip
    if args.only is not None:
        jobs_run = [job for job in jobs if job[4] == (args.only == "on")]
    else:
        jobs_run = jobs
    done = read_rows(args.rows)
    if args.only is not None:
        recorded = rows_in_doc()
        kept = {k: r for k, r in recorded.items() if r["layer"] != (args.only == "on")}
        done = {**kept, **done}
        # The cells that did not track in the recorded table first: they are the question.
        jobs_run.sort(key=lambda job: recorded.get(key(job[1:5]), {}).get("tracks", False))
    if not args.table_only:
        run_missing(jobs_run, done, args)
    write_report(jobs, done, args.stop)


def run_missing(jobs: list[tuple], done: dict[str, dict], args: argparse.Namespace) -> None:
    """Run the cells (and the vendor arm) not in `done`, adding their rows to it and to --rows."""
    with tempfile.TemporaryDirectory() as tmp, ProcessPoolExecutor(args.workers) as pool:
        futures = []
        if key(VENDOR_KEY) not in done and args.only != "off":
            vendor = vendor_scenario(Path(tmp), args.stop)
            futures.append(pool.submit(measure, (str(vendor), *VENDOR_KEY, args.stop)))
        futures += [pool.submit(measure, job) for job in jobs if key(job[1:5]) not in done]
        for future in futures:
            row = future.result()
            done[key((row["kappa"], row["period"], row["u_max"], row["layer"]))] = row
            print(json.dumps(row), flush=True)
            if args.rows is not None:
                with args.rows.open("a") as sink:
                    sink.write(json.dumps(row) + "\n")


def write_report(jobs: list[tuple], done: dict[str, dict], stop: float) -> None:
    """Print the table of the rows in `done` and write it into docs/deployment.md (60 s runs)."""
    rows = [done.get(key(job[1:5]), not_run(job)) for job in sorted(jobs, key=table_order)]
    table = markdown(rows)
    table += "\n\nThe tests' pythonfmu vendor arm (co-simulation, angles in degrees, "
    table += "backward-difference velocity):\n\n"
    table += markdown([done[key(VENDOR_KEY)]]) if key(VENDOR_KEY) in done else "(not run)"
    on = [r for r in rows if r["layer"] and r["status"] != NOT_RUN]
    off = [r for r in rows if not r["layer"] and r["status"] != NOT_RUN]
    table += f"\n\nLayer on: {sum(r['tracks'] for r in on)} of {len(on)} cells track; "
    table += f"layer off: {sum(r['tracks'] for r in off)} of {len(off)}"
    missing = sum(r["status"] == NOT_RUN for r in rows)
    table += f"; {missing} runs not run yet." if missing else "."
    print(table)
    if stop == 60.0:
        write_table(table)


NOT_RUN = "not run"


def not_run(job: tuple) -> dict:
    """Return the row of a cell that has not been run."""
    _, kappa, period, u_max, layer, _ = job
    return {
        "kappa": kappa, "period": period, "u_max": u_max, "layer": layer, "status": NOT_RUN,
        "end": math.nan, "e_tail": [math.nan, math.nan], "u_peak": [math.nan, math.nan],
        "at_bound": None, "tracks": False, "wall": math.nan,
    }  # fmt: skip


VENDOR_KEY = ("-I (vendor arm)", 2e-4, None, True)


def key(cell: tuple) -> str:
    """Return a cell's identity (kappa, period, u_max, layer) as a string."""
    return json.dumps(list(cell))


def table_order(job: tuple) -> tuple:
    """Sort the table by kappa, period (long first), limit, layer off before on."""
    _, kappa, period, u_max, layer, _ = job
    return (list(KAPPAS).index(kappa), -period, LIMITS.index(u_max), layer)


def rows_in_doc() -> dict[str, dict]:
    """Return the rows of the table now in docs/deployment.md by cell (the inverse of `markdown`).

    Used by ``--only``: the half of the table that is not rerun (the layer-off
    cells do not depend on the layer's configuration) keeps its recorded figures.
    """
    doc = DOC.read_text()
    if BEGIN not in doc:
        return {}
    table = doc.split(BEGIN, 1)[1].split(END, 1)[0]
    rows = {}
    for line in table.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) != 11 or cells[0] not in KAPPAS or cells[4] == NOT_RUN:
            continue
        row = row_from_cells(cells)
        rows[key((row["kappa"], row["period"], row["u_max"], row["layer"]))] = row
    return rows


def row_from_cells(cells: list[str]) -> dict:
    """Return the row of one Markdown line of the table, split into its 11 cells."""

    def number(text: str, scale: float = 1.0) -> float | None:
        text = text.strip().rstrip("%")
        return None if text == "–" else float(text) / scale

    return {
        "kappa": cells[0], "period": float(cells[1]) / 1e3,
        "u_max": None if cells[2] == "none" else float(cells[2]), "layer": cells[3] == "on",
        "status": cells[4], "end": number(cells[5]),
        "e_tail": [number(v) for v in cells[6].split(",")],
        "u_peak": [number(v) for v in cells[7].split(",")],
        "at_bound": number(cells[8], 100.0), "tracks": cells[9] == "yes",
        "wall": number(cells[10]),
    }  # fmt: skip


def read_rows(path: Path | None) -> dict[str, dict]:
    """Return the rows of a JSON-lines file by cell, empty when there is none."""
    if path is None or not path.is_file():
        return {}
    rows = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    return {key((r["kappa"], r["period"], r["u_max"], r["layer"])): r for r in rows}


if __name__ == "__main__":
    main()
