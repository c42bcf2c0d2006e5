"""Benchmarks of the co-simulation master on the paper scenario: prints figures, asserts nothing.

Run from the repository root: ``python benchmarks/run.py`` (or ``make bench``);
``--repeat N`` sets how often each timing is repeated (the minimum and the
median are printed), ``--quick`` runs shorter and fewer.

What it measures, all in one run so that the ratios compare like with like:

1. continuous mode (LSODA, the scenario's tolerances): wall time of the whole
   run, of the integration alone, right-hand-side evaluations, and the cost of
   one evaluation split into FMU calls and controller math;
2. sampled mode at 5 kHz on the built-in plant, co-simulation and model
   exchange: microseconds per control step (controller and plant);
3. side by side: a straightforward hand-written fmpy loop (FMU2Slave, getReal,
   setReal, doStep, the same controller) and a pure-numpy closed loop without
   any FMU (the arm of docs/theory.md §3.3 in numpy, same solver and tolerances);
4. scaling: against simulated time, RBF node count and joint count.
"""

import argparse
import dataclasses
import os
import platform
import shutil
import statistics
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import continuous_vs_numpy  # benchmarks/ is on the path of a script run
import fmpy
import numpy as np
import scipy
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from fmu_ctrl.builtin.build import builtin_plant_fmu
from fmu_ctrl.fmu.plant import open_plant
from fmu_ctrl.scenario.scenario import Scenario, load_scenario
from fmu_ctrl.sim.continuous import SOLVERS, STIFF_SOLVERS, ClosedLoop
from fmu_ctrl.sim.master import build_controller, simulate

ROOT = Path(__file__).resolve().parent.parent
PAPER = ROOT / "scenarios" / "paper.json"
THREE_LINK = ROOT / "scenarios" / "three_link.json"
PERIOD = 2e-4  # 5 kHz
SHORT = 0.5  # s, the sampled runs of the node and joint scaling


# -- timing -----------------------------------------------------------------------------


def timed(run: Callable[[], object], repeat: int) -> tuple[float, float, object]:
    """Run `run` `repeat` times; return the minimum and median seconds and the last result."""
    times, result = [], None
    for _ in range(repeat):
        start = time.perf_counter()
        result = run()
        times.append(time.perf_counter() - start)
    return min(times), statistics.median(times), result


def repeated(run: Callable[[], tuple[float, object]], repeat: int) -> tuple[float, float, object]:
    """Like :func:`timed`, for a `run` that times itself and returns (seconds, result)."""
    times, result = [], None
    for _ in range(repeat):
        seconds, result = run()
        times.append(seconds)
    return min(times), statistics.median(times), result


def row(label: str, text: str) -> None:
    """Print one figure, label aligned."""
    print(f"   {label:34s}{text}")


def machine() -> str:
    """One line naming the machine and the software."""
    cpu = "unknown CPU"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return (
        f"{os.cpu_count()} cores, {cpu}; Python {platform.python_version()}, numpy "
        f"{np.__version__}, scipy {scipy.__version__}, fmpy {fmpy.__version__}"
    )


# -- scenarios ----------------------------------------------------------------------------


def with_simulation(scenario: Scenario, **changes: object) -> Scenario:
    """Return the scenario with some simulation settings changed."""
    return dataclasses.replace(
        scenario, simulation=dataclasses.replace(scenario.simulation, **changes)
    )


def sampled(scenario: Scenario, interface: str, stop_time: float) -> Scenario:
    """The scenario in sampled mode at 5 kHz against one FMI interface."""
    scenario = with_simulation(scenario, mode="sampled", period=PERIOD, stop_time=stop_time)
    return dataclasses.replace(
        scenario, plant=dataclasses.replace(scenario.plant, interface=interface)
    )


def with_nodes(scenario: Scenario, nodes: int) -> Scenario:
    """The scenario with another RBF node count (same span and width)."""
    controller = dataclasses.replace(scenario.controller, rbf_nodes=nodes)
    return dataclasses.replace(scenario, controller=controller)


# -- our master ---------------------------------------------------------------------------


def integrate(scenario: Scenario) -> tuple[float, tuple[int, list[tuple[float, np.ndarray]]]]:
    """Integrate the closed loop alone, as ContinuousRun.run does but without sampling rows.

    Returns the seconds it took (FMU loading excluded), the right-hand-side
    evaluations and the (t, y) after every step.
    """
    sim = scenario.simulation
    with open_plant(scenario.plant, scenario.joints, "continuous") as plant:
        loop = ClosedLoop(plant, build_controller(scenario), scenario.reference)
        jac = {"jac": loop.jacobian} if sim.solver in STIFF_SOLVERS else {}  # as the run does
        start = time.perf_counter()
        solver = SOLVERS[sim.solver](
            loop.derivative, 0.0, loop.initial_state(), sim.stop_time,
            rtol=sim.rtol, atol=sim.atol, max_step=sim.max_step, **jac,
        )  # fmt: skip
        states = []
        while solver.status == "running":
            solver.step()
            plant.completed_integrator_step(solver.t, solver.y[: loop.nx])
            states.append((float(solver.t), solver.y.copy()))
        return time.perf_counter() - start, (int(solver.nfev), states)


def rhs_split(scenario: Scenario, states: list[tuple[float, np.ndarray]], repeat: int) -> dict:
    """Time one right-hand side at the states of a run, whole and in its two parts.

    FMU calls: set time and states, read outputs, set inputs, read derivatives.
    Controller math: the references and the Nussbaum PID.
    """
    with open_plant(scenario.plant, scenario.joints, "continuous") as plant:
        loop = ClosedLoop(plant, build_controller(scenario), scenario.reference)
        nx, n = loop.nx, loop.n
        inputs = []
        for t, y in states:
            measured = plant.evaluate_outputs(t, y[:nx])
            q_ref, qd_ref = scenario.reference.evaluate_floats(t)
            xi = y[nx:].tolist()
            u, _ = loop.controller.evaluate(xi, measured[:n], measured[n : 2 * n], q_ref, qd_ref)
            inputs.append((t, y, xi, measured[:n], measured[n : 2 * n], u))

        def whole() -> None:
            for t, y, *_ in inputs:
                loop.derivative(t, y)

        def fmu_calls() -> None:
            for t, y, _, _, _, u in inputs:
                plant.evaluate_outputs(t, y[:nx])
                plant.derivatives(u)

        def controller_math() -> None:
            for t, _, xi, q, qd, _ in inputs:
                q_ref, qd_ref = scenario.reference.evaluate_floats(t)
                loop.controller.evaluate(xi, q, qd, q_ref, qd_ref)

        parts = {"rhs": whole, "fmu": fmu_calls, "controller": controller_math}
        runs = in_rounds({k: lambda p=p: (timed(p, 1)[0], None) for k, p in parts.items()}, repeat)
        return {name: seconds / len(inputs) for name, (seconds, _) in runs.items()}


def run_time(scenario: Scenario) -> tuple[float, object]:
    """Simulate; return the run's own wall time (FMU loading excluded) and the result."""
    result = simulate(scenario)
    return result.wall_time, result


def per_step(scenario: Scenario, repeat: int) -> tuple[float, float, str]:
    """Microseconds per control step of a sampled run (min, median) and its status.

    Everything the run does per step counts: controller, plant, the results
    row every 10 ms, the divergence checks.
    """
    best, median, result = repeated(lambda: run_time(scenario), repeat)
    steps = result.solver_stats["control_steps"]
    return best / steps * 1e6, median / steps * 1e6, result.status


# -- the alternatives ------------------------------------------------------------------------


def hand_written_fmpy_loop(
    scenario: Scenario, fast_controller: bool, loop: Callable | None = None
) -> tuple[float, int]:
    """The loop a user writes with fmpy's FMU2Slave: getReal, setReal, doStep, same controller.

    With `fast_controller` False it calls the controller as arrays (its numpy
    form, as one would from such a loop); with True, the master's list-based
    hot path, so the difference to our loop is the plant calls and the glue.
    `loop`, if given, replaces both (``loop(fmu, scenario, measured, inputs)``
    returning the step count). Returns the seconds the loop took (set-up
    excluded) and its control steps.
    """
    path = builtin_plant_fmu()
    description = read_model_description(str(path))
    refs = {v.name: v.valueReference for v in description.modelVariables}
    unzipdir = tempfile.mkdtemp(prefix="bench-")
    try:
        extract(str(path), unzipdir=unzipdir)
        fmu = FMU2Slave(
            guid=description.guid,
            unzipDirectory=unzipdir,
            modelIdentifier=description.coSimulation.modelIdentifier,
            instanceName="hand",
        )
        fmu.instantiate()
        params = scenario.plant.parameters
        fmu.setReal([refs[name] for name in params], [float(v) for v in params.values()])
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        plant = scenario.plant
        measured = [refs[s.name] for s in (*plant.positions, *plant.velocities)]
        inputs = [refs[s.name] for s in plant.inputs]
        run = loop or (fast_loop if fast_controller else numpy_loop)
        start = time.perf_counter()
        steps = run(fmu, scenario, measured, inputs)
        seconds = time.perf_counter() - start
        fmu.terminate()
        fmu.freeInstance()
    finally:
        shutil.rmtree(unzipdir, ignore_errors=True)
    return seconds, steps


def numpy_loop(fmu: FMU2Slave, scenario: Scenario, measured: list, inputs: list) -> int:
    """Sampled loop over fmpy's list API with the controller's numpy form."""
    controller, reference, n = build_controller(scenario), scenario.reference, scenario.joints
    xi, h = controller.initial_state(), PERIOD
    steps = round(scenario.simulation.stop_time / h)
    for k in range(steps):
        t = k * h
        y = np.array(fmu.getReal(measured))
        q_ref, qd_ref, _ = reference.evaluate(t)
        u, dxi = controller.command_and_derivative(xi, y[:n], y[n:], q_ref, qd_ref)
        fmu.setReal(inputs, list(u))
        xi = xi + h * dxi
        fmu.doStep(t, h)
    return steps


def fast_loop(fmu: FMU2Slave, scenario: Scenario, measured: list, inputs: list) -> int:
    """Sampled loop over fmpy's list API with the controller's list-based hot path."""
    controller, reference, n = build_controller(scenario), scenario.reference, scenario.joints
    xi, h = controller.initial_state().tolist(), PERIOD
    steps = round(scenario.simulation.stop_time / h)
    for k in range(steps):
        t = k * h
        y = fmu.getReal(measured)
        q_ref, qd_ref = reference.evaluate_floats(t)
        u, dxi = controller.evaluate(xi, y[:n], y[n:], q_ref, qd_ref)
        fmu.setReal(inputs, u)
        xi = [a + h * b for a, b in zip(xi, dxi, strict=True)]
        fmu.doStep(t, h)
    return steps


def numpy_closed_loop(scenario: Scenario) -> tuple[float, int]:
    """The paper's loop with no FMU, in numpy (``continuous_vs_numpy.numpy_loop``).

    Returns the seconds of the integration and its right-hand-side evaluations.
    """
    seconds, nfev, _ = continuous_vs_numpy.numpy_loop(scenario)
    return seconds, nfev


# -- sections ---------------------------------------------------------------------------------


def continuous_section(paper: Scenario, repeat: int) -> None:
    """Section 1: the paper run in continuous mode."""
    loaded, _, _ = timed(lambda: simulate(paper), repeat)
    full, full_median, result = repeated(lambda: run_time(paper), repeat)
    integration, integration_median, (nfev, states) = repeated(lambda: integrate(paper), repeat)
    split = rhs_split(paper, states, repeat)
    glue = split["rhs"] - split["fmu"] - split["controller"]
    print("1. continuous mode, scenarios/paper.json (LSODA, rtol 1e-6, atol 1e-8, 20 s)")
    row("simulate(), FMU loading included", f"{loaded:8.3f} s")
    row("the run (2001 rows sampled)", f"{full:8.3f} s   (median {full_median:.3f} s)")
    row("integration alone", f"{integration:8.3f} s   (median {integration_median:.3f} s)")
    row("RHS evaluations", f"{nfev:8d}     ({result.solver_stats['steps']} steps)")
    row("integration per RHS evaluation", f"{integration / nfev * 1e6:8.1f} us (solver included)")
    row("one RHS evaluation", f"{split['rhs'] * 1e6:8.1f} us")
    for label, seconds in (
        ("  FMU calls (5, through fmpy)", split["fmu"]),
        ("  controller math", split["controller"]),
        ("  glue (lists, result array)", glue),
    ):
        row(label, f"{seconds * 1e6:8.1f} us  {seconds / split['rhs']:5.0%}")
    print()


def sampled_section(paper: Scenario, repeat: int, stop_time: float) -> None:
    """Section 2: sampled mode at 5 kHz, co-simulation and model exchange."""
    print(
        f"2. sampled mode at 5 kHz (h = 0.2 ms, {stop_time:g} s, rows every 10 ms), built-in plant"
    )
    for interface in ("co_simulation", "model_exchange"):
        best, median, status = per_step(sampled(paper, interface, stop_time), repeat)
        print(
            f"   {interface:16s} {best:8.1f} us per control step  (median {median:.1f}; {status})"
        )
    scenario = sampled(paper, "co_simulation", stop_time)
    plant_us = repeated(lambda: plant_calls_alone(scenario), repeat)[0] * 1e6
    controller_us = controller_cost(paper) * 1e6
    print("   co-simulation step, its parts measured alone:")
    row("  plant calls (read, set, doStep)", f"{plant_us:8.1f} us")
    row("  controller (references included)", f"{controller_us:8.1f} us")
    print()


def plant_calls_alone(scenario: Scenario) -> tuple[float, None]:
    """Seconds per step of a loop of only the co-simulation plant's calls, u held at zero."""
    steps, h = round(scenario.simulation.stop_time / PERIOD), PERIOD
    with open_plant(scenario.plant, scenario.joints, "sampled") as plant:
        u = [0.0] * scenario.joints
        start = time.perf_counter()
        for k in range(steps):
            plant.read_outputs()
            plant.set_inputs(u)
            plant.do_step(k * h, h)
        return (time.perf_counter() - start) / steps, None


def comparison_section(paper: Scenario, repeat: int, stop_time: float) -> None:
    """Section 3: ratios against a hand-written fmpy loop and a pure-numpy loop.

    Ours and the alternative run in turns, repeat after repeat, and each ratio
    is of the two minima: a machine that slows down for a while slows both.
    """
    steps = round(stop_time / PERIOD)
    scenario = with_simulation(paper, stop_time=stop_time)
    ours_sampled = sampled(paper, "co_simulation", stop_time)
    print("3. side by side, in turns (ratio = alternative / ours, minima of the turns)")
    for label, fast in (("numpy controller", False), ("list controller", True)):
        runs = in_rounds(
            {"theirs": lambda f=fast: hand_written_fmpy_loop(scenario, f),
             "ours": lambda: run_time(ours_sampled)},
            repeat,
        )  # fmt: skip
        theirs, ours = runs["theirs"][0] / steps, runs["ours"][0] / steps
        print(f"   hand-written fmpy loop, {label:17s} {theirs * 1e6:7.1f} us/step vs ours "
              f"{ours * 1e6:5.1f}: {theirs / ours:4.2f} x")  # fmt: skip
    runs = in_rounds({"theirs": lambda: numpy_closed_loop(paper), "ours": lambda: integrate(paper)},
                     repeat)  # fmt: skip
    theirs, ours = runs["theirs"][0], runs["ours"][0]
    print(f"   pure-numpy closed loop, no FMU    {theirs:7.3f} s vs our integration "
          f"{ours:5.3f} s: {theirs / ours:4.2f} x")  # fmt: skip
    print()


def scaling_section(paper: Scenario, repeat: int, quick: bool) -> None:
    """Section 4: cost against simulated time, RBF nodes and joints (variants in rounds)."""
    print("4. scaling (every variant once per round, minimum over the rounds)")
    print("   against simulated time")
    stops = (5.0, 10.0, 20.0)
    runs = in_rounds({s: lambda s=s: integrate(with_simulation(paper, stop_time=s)) for s in stops},
                     repeat)  # fmt: skip
    for stop, (best, (nfev, _)) in runs.items():
        print(f"     continuous {stop:4.0f} s: {best:6.3f} s, {best / stop * 1e3:5.1f} ms per "
              f"simulated s, {nfev} RHS, {best / nfev * 1e6:5.1f} us per RHS")  # fmt: skip
    stops = (0.5, 1.0, 2.0) if not quick else (0.25, 0.5)
    runs = in_rounds({s: lambda s=s: run_time(sampled(paper, "co_simulation", s)) for s in stops},
                     repeat)  # fmt: skip
    for stop, (best, result) in runs.items():
        print(f"     sampled CS {stop:4.2f} s: {best / round(stop / PERIOD) * 1e6:6.1f} us per "
              f"control step ({result.status})")  # fmt: skip
    print("   against RBF nodes (sampled CS 5 kHz, 0.5 s; controller evaluation alone)")
    variants = {nodes: with_nodes(paper, nodes) for nodes in (10, 20, 40, 80)}
    runs = in_rounds({k: lambda v=v: run_time(sampled(v, "co_simulation", SHORT))
                      for k, v in variants.items()}, repeat)  # fmt: skip
    costs = in_rounds({k: lambda v=v: (controller_cost(v), None) for k, v in variants.items()},
                      repeat)  # fmt: skip
    for nodes, (best, result) in runs.items():
        step_us = best / round(SHORT / PERIOD) * 1e6
        print(f"     {nodes:3d} nodes: {step_us:6.1f} us per control step, "
              f"controller {costs[nodes][0] * 1e6:5.1f} us ({result.status})")  # fmt: skip
    print("   against joints (20 nodes)")
    variants = {"TwoLinkArm  ": load_scenario(PAPER), "ThreeLinkArm": load_scenario(THREE_LINK)}
    runs = in_rounds({k: lambda v=v: integrate(v) for k, v in variants.items()}, repeat)
    steps = in_rounds({k: lambda v=v: run_time(sampled(v, "co_simulation", SHORT))
                       for k, v in variants.items()}, repeat)  # fmt: skip
    for label, (best, (nfev, _)) in runs.items():
        step_us = steps[label][0] / round(SHORT / PERIOD) * 1e6
        print(f"     {label}: continuous {best:6.3f} s, {nfev} RHS, {best / nfev * 1e6:5.1f} "
              f"us per RHS; sampled CS {step_us:5.1f} us per step")  # fmt: skip
    print()


def in_rounds(
    variants: dict[object, Callable[[], tuple[float, object]]], repeat: int
) -> dict[object, tuple[float, object]]:
    """Run self-timing variants in rounds, each once per round; return (min seconds, result).

    Turns rather than one variant's repeats in a row: a machine that slows down
    for a while then slows every variant alike, and the comparison holds.
    """
    times: dict[object, list[float]] = {key: [] for key in variants}
    results: dict[object, object] = {}
    for _ in range(repeat):
        for key, run in variants.items():
            seconds, results[key] = run()
            times[key].append(seconds)
    return {key: (min(times[key]), results[key]) for key in variants}


def controller_cost(scenario: Scenario, evaluations: int = 2000) -> float:
    """Seconds per controller evaluation (references included) at a fixed, typical point."""
    controller, reference, n = build_controller(scenario), scenario.reference, scenario.joints
    xi = (np.random.default_rng(0).normal(size=controller.state_size) * 0.1).tolist()
    q, qd = [0.1] * n, [0.0] * n

    def run() -> None:
        for k in range(evaluations):
            q_ref, qd_ref = reference.evaluate_floats(k * 1e-3)
            controller.evaluate(xi, q, qd, q_ref, qd_ref)

    return timed(run, 5)[0] / evaluations


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5, help="repetitions per timing (default 5)")
    parser.add_argument("--quick", action="store_true", help="fewer repetitions, shorter runs")
    args = parser.parse_args(argv)
    repeat = 2 if args.quick else args.repeat
    sampled_time = 1.0 if args.quick else 2.0
    print(f"fmu-ctrl benchmarks: {machine()}")
    print(f"command: {' '.join([Path(sys.executable).name, *sys.argv])}; min of {repeat} runs")
    print()
    builtin_plant_fmu()  # build or check the cached FMUs before anything is timed
    builtin_plant_fmu("ThreeLinkArm")
    paper = load_scenario(PAPER)
    simulate(with_simulation(paper, stop_time=0.1))  # warm-up: imports, first loads
    continuous_section(paper, repeat)
    sampled_section(paper, repeat, sampled_time)
    comparison_section(paper, repeat, sampled_time)
    scaling_section(paper, repeat, args.quick)


if __name__ == "__main__":
    main()
