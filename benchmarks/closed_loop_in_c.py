"""The master's compiled sampled loop against the same closed loop written as a C program.

Run from the repository root: ``python benchmarks/closed_loop_in_c.py``
(``--repeat N`` rounds, ``--stop-time S`` simulated seconds per run).  Prints
figures, asserts nothing.  The paper's controller on the built-in TwoLinkArm
(co-simulation, 5 kHz, a results row every 10 ms), three variants once per
round, in turns, minimum over the rounds (docs/performance.md, the loop):

1. ours, ``controller_implementation: compiled``: the chunked loop in C
   (``npid_loop.c``), everything the master does per run counted from the
   run's start (the loop's set-up, the rows into the recorder, the checks
   between chunks);
2. ours, the per-step compiled loop (``FMU_CTRL_PER_STEP_LOOP=1``: three raw
   fmi2 calls and the controller from Python each step), the loop before the
   chunks;
3. the C reference, ``benchmarks/c_reference_loop.c``: a C ``main`` that
   loads the FMU's library with dlopen and runs getReal, ``npid_sample``,
   setReal, the row copy and doStep per step; its own clock, set-up excluded.

It also checks that the three end at the same q (all digits).
"""

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from fmpy import extract, read_model_description
from run import PAPER, PERIOD, machine, sampled, with_simulation

from fmu_ctrl.builtin.build import builtin_plant_fmu, c_compiler
from fmu_ctrl.builtin.c_sources import controller_sources
from fmu_ctrl.compiled.controller import EQUATION_SOURCES, SAMPLER_SOURCES, npid_parameters
from fmu_ctrl.scenario.scenario import Scenario, load_scenario
from fmu_ctrl.sim.master import build_controller, simulate
from fmu_ctrl.sim.sampled_compiled import PER_STEP_ENV

HERE = Path(__file__).resolve().parent
#: The controller's C the reference links: the equations and the sampler, as the library has them.
C_SOURCES = tuple(name for name in (*EQUATION_SOURCES, *SAMPLER_SOURCES) if name.endswith(".c"))


def build_reference(folder: Path) -> Path:
    """Compile the C reference loop with the controller's flags; return the program."""
    src = controller_sources().src
    program = folder / "c_reference_loop"
    command = [*c_compiler(), "-std=c99", "-O2", "-ffp-contract=off", "-I", str(src),
               str(HERE / "c_reference_loop.c"), *(str(src / name) for name in C_SOURCES),
               "-o", str(program), "-ldl", "-lm"]  # fmt: skip
    subprocess.run(command, check=True)
    return program


def setup_file(scenario: Scenario, folder: Path) -> Path:
    """Write the reference loop's set-up (the field order of c_reference_loop.c's main)."""
    fmu = builtin_plant_fmu()
    description = read_model_description(str(fmu))
    unzipped = Path(extract(str(fmu), unzipdir=str(folder / "fmu")))
    identifier = description.coSimulation.modelIdentifier
    library = unzipped / "binaries" / "linux64" / f"{identifier}.so"
    refs = {v.name: v for v in description.modelVariables}
    plant, sim = scenario.plant, scenario.simulation
    parameters = [(refs[name].valueReference, value) for name, value in plant.parameters.items()]
    if any(refs[name].type != "Real" for name in plant.parameters):
        raise SystemExit("the reference loop sets Real parameters only")
    outputs = [refs[s.name].valueReference for s in (*plant.positions, *plant.velocities)]
    inputs = [refs[s.name].valueReference for s in plant.inputs]
    controller = build_controller(scenario)
    p, _arrays = npid_parameters(controller, scenario.reference)
    n, nodes = p.joints, p.nodes
    fields = [str(library), description.guid, (unzipped / "resources").as_uri(),
              len(parameters), *(r for r, _ in parameters), *(v for _, v in parameters),
              len(outputs), *outputs, n, *inputs,
              sim.period, sim.substeps, round(sim.stop_time / sim.period),
              round(sim.output_interval / sim.period), sim.limits.max_abs_q,
              nodes, p.nussbaum, p.gamma, p.k_delta, p.alpha, p.adaptation_gain, p.sigma,
              *p.centres[:nodes], p.width, *p.amplitude[:n], *p.omega[:n], *p.phase[:n],
              *p.offset[:n], p.zeta_dead_zone, sim.limits.max_abs_u, sim.limits.max_zeta,
              int(sim.one_sample_delay), *controller.initial_state().tolist()]  # fmt: skip
    path = folder / "setup.txt"
    path.write_text(" ".join(repr(f) if isinstance(f, float) else str(f) for f in fields) + "\n")
    return path


def reference_run(program: Path, setup: Path) -> tuple[float, int, list[float]]:
    """Run the C reference; return its loop seconds, steps and last q."""
    out = subprocess.run([str(program), str(setup)], capture_output=True, text=True, check=True)
    values = dict(line.split(" ", 1) for line in out.stdout.splitlines())
    last_q = [float(v) for v in values["last_q"].split()]
    return float(values["seconds"]), int(values["steps"]), last_q


def our_run(scenario: Scenario, per_step: bool) -> tuple[float, int, list[float]]:
    """Run the master's compiled loop; return the run's own seconds, steps and last q."""
    if per_step:
        os.environ[PER_STEP_ENV] = "1"
    try:
        result = simulate(scenario)
    finally:
        os.environ.pop(PER_STEP_ENV, None)
    if result.status != "ok":
        raise SystemExit(f"our run ended {result.status}: {result.message}")
    last = result.data[-1]
    q = [float(last[f"q[{i}]"]) for i in range(1, scenario.joints + 1)]
    return result.wall_time, result.solver_stats["control_steps"] + 1, q


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5, help="rounds (default 5)")
    parser.add_argument("--stop-time", type=float, default=4.0, help="simulated s (default 4)")
    args = parser.parse_args(argv)
    scenario = sampled(load_scenario(PAPER), "co_simulation", args.stop_time)
    scenario = with_simulation(scenario, controller_implementation="compiled")
    print(machine())
    print(f"sampled co-simulation, 5 kHz (h = {PERIOD:g} s), {args.stop_time:g} s, paper "
          f"controller, built-in TwoLinkArm; {args.repeat} rounds in turns, minimum per "
          f"variant; load average before: {os.getloadavg()[0]:.2f}")  # fmt: skip
    started = time.perf_counter()
    variants = {"ours, compiled, chunks in C": lambda: our_run(scenario, False),
                "ours, compiled, per step (before)": lambda: our_run(scenario, True)}  # fmt: skip
    with tempfile.TemporaryDirectory(prefix="fmu-ctrl-cloop-") as tmp:
        folder = Path(tmp)
        program, setup = build_reference(folder), setup_file(scenario, folder)
        variants["C reference loop (C main)"] = lambda: reference_run(program, setup)
        best: dict[str, float] = {}
        last_q: dict[str, list[float]] = {}
        for _ in range(args.repeat):
            for label, run in variants.items():
                seconds, steps, q = run()
                best[label] = min(best.get(label, seconds / steps), seconds / steps)
                last_q[label] = q
    reference = best["C reference loop (C main)"]
    for label, per_step in best.items():
        print(f"   {label:36s}{per_step * 1e6:7.3f} us per step  {per_step / reference:5.2f} x C")
    same = len({tuple(q) for q in last_q.values()}) == 1
    print(f"   last q equal in all three: {same}  ({last_q['C reference loop (C main)']})")
    print(f"   load average after: {os.getloadavg()[0]:.2f}; benchmark wall time "
          f"{time.perf_counter() - started:.1f} s")  # fmt: skip


if __name__ == "__main__":
    main()
