"""A plant FMU made by another exporter: the pythonfmu arm of ``tests/data/vendor/vendor_arm.py``.

Issue 4, vendor part.  The FMU is built once per session with
``python -m pythonfmu build``.  Two groups of tests:

- the FMU on its own, through fmpy only: a valid model description, the
  vendor-style interface, and the same physics as the built-in TwoLinkArm
  (unforced and forced, before the unforced arm turns chaotic at ~2 s);
- the FMU driven by ``fmu-ctrl simulate`` through the scenario mapping (names,
  scale factors, velocity estimator, sampled mode).

pythonfmu is in the ``test`` extra: without it the session fixture fails (it
does not skip), so a missing test dependency cannot pass for a green run.

Measured agreement (fmpy 0.3, CPython 3.11): vendor RK4 at a 1 ms step against
the built-in under CVode (rtol 1e-10) differ by at most 6.0e-8 rad over 1.5 s;
that difference is CVode's (at rtol 1e-12 it drops to 1.2e-9 rad, and the
vendor FMU against DOP853 at rtol 1e-13 is 6e-10 rad).  The tolerance
``PHYSICS_TOL`` = 1e-6 rad leaves a factor ~17 on the measurement while any
error in the equations (a sign, a factor 2 in C, lc = l instead of l/2) shows
up as 1e-3 rad or more.
"""

from __future__ import annotations

import csv
import json
import math
import os
import subprocess
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu
from helpers import PAPER, ROOT, SCENARIOS

VENDOR_SOURCE = ROOT / "tests" / "data" / "vendor" / "vendor_arm.py"
VENDOR_SCENARIO = ROOT / "scenarios" / "vendor_arm.json"
PAPER_SCENARIO = PAPER

V_INPUTS = ("arm.joint1.torque_cmd", "arm.joint2.torque_cmd")
V_ANGLES = ("arm.joint1.angle_deg", "arm.joint2.angle_deg")
B_INPUTS = ("u[1]", "u[2]")
B_ANGLES = ("q[1]", "q[2]")

PHYSICS_TOL = 1.0e-6  # rad; see the module docstring
HORIZON = 1.5  # s; the unforced arm is chaotic after ~2 s


# --------------------------------------------------------------- fixtures


@pytest.fixture(scope="session")
def vendor_fmu(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Build ``vendor_arm.fmu`` from ``tests/data/vendor/vendor_arm.py`` into a temporary folder."""
    try:
        import pythonfmu  # noqa: F401  (only its build command is used, in a subprocess)
    except ImportError as exc:
        pytest.fail(f"pythonfmu is missing (it is in the 'test' extra): {exc}")
    dest = tmp_path_factory.mktemp("vendor")
    # A subprocess, as a user would run it; no bytecode left in tests/data/vendor/.
    env = {**os.environ, "PYTHONDONTWRITEBYTECODE": "1"}
    command = [sys.executable, "-m", "pythonfmu", "build", "-f", str(VENDOR_SOURCE)]
    proc = subprocess.run(
        [*command, "-d", str(dest)], capture_output=True, text=True, env=env, timeout=300
    )
    assert proc.returncode == 0, f"pythonfmu build failed:\n{proc.stdout}\n{proc.stderr}"
    fmu = dest / "vendor_arm.fmu"
    assert fmu.is_file(), f"pythonfmu build wrote {sorted(p.name for p in dest.iterdir())}"
    return fmu


@pytest.fixture(autouse=True)
def restore_sys_path() -> object:
    """Undo the pythonfmu wrapper's sys.path edits after each test.

    Every instantiation of a pythonfmu FMU in this process inserts the FMU's
    ``resources`` folder at ``sys.path[0]`` and never removes it; fmpy deletes
    that folder after ``simulate_fmu``, so without this the test session would
    collect dead entries that shadow everything else on the path.
    """
    saved = list(sys.path)
    yield
    sys.path[:] = saved


# ---------------------------------------------------------------- helpers


def constant_input(names: Sequence[str], values: Sequence[float], stop: float) -> np.ndarray:
    """Return an fmpy input table holding `values` on `names` from 0 to `stop`."""
    table = np.zeros(2, dtype=[("time", np.float64)] + [(n, np.float64) for n in names])
    table["time"] = [0.0, stop]
    for name, value in zip(names, values, strict=True):
        table[name] = value
    return table


def vendor_angles(
    fmu: Path,
    stop: float,
    step: float,
    start_values: Mapping[str, float] | None = None,
    torques: Sequence[float] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Simulate the vendor FMU as CS with communication step `step`; return t and q in rad."""
    result = fmpy.simulate_fmu(
        str(fmu),
        stop_time=stop,
        output_interval=step,  # for CS, fmpy's output interval is the communication step
        start_values=dict(start_values or {}),
        input=None if torques is None else constant_input(V_INPUTS, torques, stop),
        output=list(V_ANGLES),
    )
    degrees = np.column_stack([result[name] for name in V_ANGLES])
    return result["time"], np.radians(degrees)


def builtin_angles(
    fmu: Path,
    stop: float,
    interval: float,
    start_values: Mapping[str, float] | None = None,
    torques: Sequence[float] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Simulate the built-in TwoLinkArm as ME under CVode at rtol 1e-10; return t and q."""
    result = fmpy.simulate_fmu(
        str(fmu),
        fmi_type="ModelExchange",
        solver="CVode",
        relative_tolerance=1e-10,
        stop_time=stop,
        output_interval=interval,
        start_values=dict(start_values or {}),
        input=None if torques is None else constant_input(B_INPUTS, torques, stop),
        output=list(B_ANGLES),
    )
    return result["time"], np.column_stack([result[name] for name in B_ANGLES])


def on_common_grid(
    vendor: tuple[np.ndarray, np.ndarray], builtin: tuple[np.ndarray, np.ndarray]
) -> tuple[np.ndarray, np.ndarray]:
    """Pick the vendor samples at the built-in's output times (no interpolation)."""
    (tv, qv), (tb, qb) = vendor, builtin
    index = np.searchsorted(tv, tb - 1e-9)
    assert np.allclose(tv[index], tb, rtol=0.0, atol=1e-9), "output grids do not line up"
    return qv[index], qb


def kappa_values(prefix: str, kappa: Sequence[Sequence[float]], vendor: bool) -> dict[str, float]:
    """Kappa as start values: ``arm.kappa12`` (vendor) or ``kappa[1,2]`` (built-in)."""
    return {
        (f"{prefix}{i + 1}{j + 1}" if vendor else f"{prefix}[{i + 1},{j + 1}]"): float(value)
        for i, row in enumerate(kappa)
        for j, value in enumerate(row)
    }


# --------------------------------------------- the FMU on its own, fmpy only


def test_model_description_is_valid(vendor_fmu: Path) -> None:
    assert validate_fmu(str(vendor_fmu)) == []


def test_interface_is_vendor_style(vendor_fmu: Path) -> None:
    """CS only, renamed torque inputs, angles in degrees, no velocities, vendor parameters."""
    md = read_model_description(str(vendor_fmu))
    assert md.coSimulation is not None and md.modelExchange is None
    assert md.coSimulation.modelIdentifier == "vendor_arm"
    by_causality: dict[str, list[str]] = {}
    for v in md.modelVariables:
        by_causality.setdefault(v.causality, []).append(v.name)
    assert by_causality["input"] == list(V_INPUTS)
    assert by_causality["output"] == list(V_ANGLES)
    variables = {v.name: v for v in md.modelVariables}
    assert all(variables[name].unit == "deg" for name in V_ANGLES)
    assert all(variables[name].unit == "N.m" for name in V_INPUTS)
    deg = {u.name: u for u in md.unitDefinitions}["deg"]
    assert deg.baseUnit.rad == 1 and deg.baseUnit.factor == pytest.approx(math.pi / 180, rel=1e-15)
    parameters = {v.name: float(v.start) for v in md.modelVariables if v.causality == "parameter"}
    assert parameters == {
        "arm.link1.mass": 5.0,
        "arm.link2.mass": 2.0,
        "arm.link1.length": 1.0,
        "arm.link2.length": 0.75,
        "arm.link1.inertia": 1.66,
        "arm.link2.inertia": 0.37,
        "arm.gravity": 9.81,
        "arm.kappa11": 1.0,
        "arm.kappa12": 0.0,
        "arm.kappa21": 0.0,
        "arm.kappa22": 1.0,
        "arm.joint1.angle0_deg": 90.0,
        "arm.joint2.angle0_deg": -90.0,
        "solver.substeps": 1.0,
        "solver.max_step": 1.0e-3,
    }
    assert variables["solver.substeps"].type == "Integer"


def test_unforced_arm_matches_builtin(vendor_fmu: Path, plant_fmu_path: Path) -> None:
    """Zero input, q(0) = [90°, -90°] = [π/2, -π/2]: same trajectory for 1.5 s."""
    qv, qb = on_common_grid(
        vendor_angles(vendor_fmu, HORIZON, 1e-3), builtin_angles(plant_fmu_path, HORIZON, 1e-2)
    )
    assert len(qb) == 151
    # The arm really moves (a wrong test setup holding it still would agree too).
    assert np.ptp(qb[:, 0]) > 1.0
    np.testing.assert_allclose(qv, qb, rtol=0.0, atol=PHYSICS_TOL)


@pytest.mark.parametrize(
    ("torques", "kappa", "angle0_deg"),
    [
        ([20.0, 5.0], [[1.0, 0.0], [0.0, 1.0]], [90.0, -90.0]),
        ([-10.0, 3.0], [[2.0, 0.3], [0.2, 1.5]], [30.0, -45.0]),
    ],
    ids=["kappa=I", "kappa=coupled,q0=30,-45"],
)
def test_forced_arm_matches_builtin(
    vendor_fmu: Path,
    plant_fmu_path: Path,
    torques: list[float],
    kappa: list[list[float]],
    angle0_deg: list[float],
) -> None:
    """Constant torques through renamed inputs, kappa and initial angles in degrees."""
    vendor_start = kappa_values("arm.kappa", kappa, vendor=True)
    vendor_start.update({"arm.joint1.angle0_deg": angle0_deg[0]})
    vendor_start.update({"arm.joint2.angle0_deg": angle0_deg[1]})
    builtin_start = kappa_values("kappa", kappa, vendor=False)
    builtin_start.update({"q0[1]": math.radians(angle0_deg[0])})
    builtin_start.update({"q0[2]": math.radians(angle0_deg[1])})

    vendor = vendor_angles(vendor_fmu, HORIZON, 1e-3, vendor_start, torques)
    qv, qb = on_common_grid(
        vendor, builtin_angles(plant_fmu_path, HORIZON, 1e-2, builtin_start, torques)
    )
    np.testing.assert_allclose(qv, qb, rtol=0.0, atol=PHYSICS_TOL)
    # The torques matter: without them the built-in goes elsewhere by radians.
    _, unforced = builtin_angles(plant_fmu_path, HORIZON, 1e-2, builtin_start)
    assert np.max(np.abs(unforced - qb)) > 1.0
    # Outputs are right at t = 0, before any step (initial unknowns).
    np.testing.assert_allclose(np.degrees(vendor[1][0]), angle0_deg, rtol=0.0, atol=1e-12)


def test_solver_settings_refine_the_internal_step(vendor_fmu: Path, plant_fmu_path: Path) -> None:
    """A 10 ms communication step: one RK4 step is coarse, four are not; max_step = substeps."""
    reference = builtin_angles(plant_fmu_path, HORIZON, 1e-2)

    def error(start: dict[str, float]) -> tuple[float, np.ndarray]:
        t, q = vendor_angles(vendor_fmu, HORIZON, 1e-2, start)
        qv, qb = on_common_grid((t, q), reference)
        return float(np.max(np.abs(qv - qb))), q

    coarse, _ = error({"solver.substeps": 1, "solver.max_step": 1.0})
    fine, q_substeps = error({"solver.substeps": 4, "solver.max_step": 1.0})
    # RK4 is 4th order: a factor 4 in h is ~256 in error; CVode's 6e-8 floor caps it.
    assert coarse > 1e-6 and fine < coarse / 10
    # ceil(10 ms / 2.5 ms) = 4 RK4 steps: bit-identical to substeps = 4.
    _, q_max_step = error({"solver.substeps": 1, "solver.max_step": 2.5e-3})
    assert np.array_equal(q_max_step, q_substeps)


def open_slave(fmu: Path, messages: list[str] | None = None) -> tuple[object, dict[str, int]]:
    """Instantiate the vendor FMU with fmpy's low-level CS class; return it and its refs."""
    from fmpy import calloc, free
    from fmpy.fmi2 import (
        FMU2Slave,
        fmi2CallbackAllocateMemoryTYPE,
        fmi2CallbackFreeMemoryTYPE,
        fmi2CallbackFunctions,
        fmi2CallbackLoggerTYPE,
    )

    md = read_model_description(str(fmu))
    slave = FMU2Slave(
        guid=md.guid,
        unzipDirectory=fmpy.extract(str(fmu)),
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName="vendor",
    )
    if messages is None:
        slave.instantiate()
    else:

        def logger(_env: object, _name: bytes, _status: int, _cat: bytes, message: bytes) -> None:
            messages.append(message.decode())

        callbacks = fmi2CallbackFunctions()
        callbacks.logger = fmi2CallbackLoggerTYPE(logger)
        callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        slave.callbacks_keepalive = callbacks  # ctypes must not collect it while the FMU lives
        slave.instantiate(callbacks=callbacks, loggingOn=True)
    return slave, {v.name: v.valueReference for v in md.modelVariables}


def test_bad_solver_setting_fails_the_step(vendor_fmu: Path) -> None:
    """doStep refuses (pythonfmu maps False to fmi2Discard) and logs why; no garbage state."""
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import fmi2Discard

    messages: list[str] = []
    slave, refs = open_slave(vendor_fmu, messages)
    try:
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.setInteger([refs["solver.substeps"]], [0])
        slave.exitInitializationMode()
        with pytest.raises(FMICallException) as failure:
            slave.doStep(currentCommunicationPoint=0.0, communicationStepSize=1e-3)
        assert failure.value.status == fmi2Discard
        assert any("solver.substeps >= 1" in m for m in messages), messages
        # The state did not move: the angles are still the initial ones.
        angles = slave.getReal([refs[name] for name in V_ANGLES])
        np.testing.assert_allclose(angles, [90.0, -90.0], rtol=0.0, atol=1e-12)
    finally:
        slave.freeInstance()


# ------------------------------------------------ through fmu-ctrl's mapping


def vendor_document(fmu_name: str = "vendor_arm.fmu") -> dict:
    """The shipped ``scenarios/vendor_arm.json`` with its FMU next to the scenario file."""
    document = json.loads(VENDOR_SCENARIO.read_text())
    document["plant"]["fmu"] = fmu_name
    document["output"] = {"figures": False}
    return document


def builtin_document() -> dict:
    """The built-in plant as CS in the same sampled loop with the same velocity estimator."""
    document = vendor_document()
    paper = json.loads(PAPER_SCENARIO.read_text())
    document["name"] = "builtin_sampled"
    document["plant"] = {
        "fmu": "builtin",
        "interface": "co_simulation",
        "kappa": paper["plant"]["kappa"],
        "parameters": paper["plant"]["parameters"],
        "velocity_estimator": document["plant"]["velocity_estimator"],
    }
    return document


def write_scenario(directory: Path, name: str, document: dict) -> Path:
    """Write `document` as ``directory/name.json``."""
    path = directory / f"{name}.json"
    path.write_text(json.dumps(document, indent=2))
    return path


def read_results(directory: Path) -> dict[str, np.ndarray]:
    """Read ``results.csv`` into columns by name."""
    with (directory / "results.csv").open() as handle:
        rows = list(csv.reader(handle))
    table = np.array(rows[1:], dtype=float)
    return {name: table[:, k] for k, name in enumerate(rows[0])}


def simulate_in_process(scenario: Path, out: Path, *extra: str) -> int:
    """Run ``fmu-ctrl simulate`` in-process."""
    from fmu_ctrl.cli.main import main

    return main(["simulate", str(scenario), "--out", str(out), "--quiet", *extra])


@pytest.fixture(scope="module")
def sampled_runs(vendor_fmu: Path, plant_fmu_path: Path) -> dict[str, tuple[int, Path]]:
    """The paper's controller, sampled at 0.2 ms, on the vendor FMU and on the built-in."""
    folder = vendor_fmu.parent
    runs = {}
    for name, document in (("vendor", vendor_document()), ("builtin", builtin_document())):
        scenario = write_scenario(folder, f"sampled_{name}", document)
        out = folder / f"out_{name}"
        runs[name] = (simulate_in_process(scenario, out), out)
    return runs


def test_vendor_fmu_tracks_in_sampled_mode(sampled_runs: dict[str, tuple[int, Path]]) -> None:
    """Paper criteria on the vendor FMU: max |e_i| over the last 5 s < 0.1 rad, |e_i(20)| small.

    The final-error bound is 0.02 rad, not the continuous run's 0.01: e(20 s)
    is one sample of a residual oscillation of amplitude ~0.04-0.06 rad, and
    an independent sampled loop (ZOH, forward Euler, backward difference at
    0.2 ms) ends at |e_1(20)| = 0.0109 rad, so 0.01 would test the phase of
    that oscillation rather than tracking.
    """
    status, out = sampled_runs["vendor"]
    assert status == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "ok" and summary["end_time"] == pytest.approx(20.0)
    r = read_results(out)
    assert r["time"][-1] == pytest.approx(20.0)
    assert all(np.all(np.isfinite(column)) for column in r.values())
    last5 = r["time"] >= 15.0
    for joint in (1, 2):
        e = r[f"e[{joint}]"]
        assert np.max(np.abs(e[last5])) < 0.1
        assert abs(e[-1]) < 0.02
        # q is in rad: the degree outputs went through the scale factor.
        assert np.max(np.abs(r[f"q[{joint}]"])) < 2 * math.pi


def test_vendor_run_matches_builtin_run(sampled_runs: dict[str, tuple[int, Path]]) -> None:
    """Same loop, same measurement path (backward difference), two exporters: same q(t).

    Tolerance 1e-3 rad over the whole 20 s.  Why: the loop amplifies a plant
    difference ~100-fold during the adaptation transient (a 1e-6 rad change of
    q1(0) moves q by up to 9e-5 rad near t = 1.1 s and by 6e-7 rad in the last
    5 s), RK4 at 0.2 ms is exact to ~1e-12 rad, so 1e-3 rad allows a built-in
    CS integrator good to ~1e-6 rad per step with a factor 10 to spare, while
    a mapping error (degrees read as rad, a swapped joint) is O(1).
    """
    (vendor_status, vendor_out), (builtin_status, builtin_out) = (
        sampled_runs["vendor"],
        sampled_runs["builtin"],
    )
    assert vendor_status == 0 and builtin_status == 0
    v, b = read_results(vendor_out), read_results(builtin_out)
    np.testing.assert_array_equal(v["time"], b["time"])
    for joint in (1, 2):
        np.testing.assert_allclose(v[f"q[{joint}]"], b[f"q[{joint}]"], rtol=0.0, atol=1e-3)
    np.testing.assert_allclose(v["zeta"], b["zeta"], rtol=1e-3, atol=1e-3)


def test_parameters_and_scales_reach_the_fmu(vendor_fmu: Path, tmp_path: Path) -> None:
    """Parameters by vendor name and scale factors both ways, in two short runs.

    q(0) comes from ``arm.joint1.angle0_deg`` through the position scale; an
    input scale of 2 with kappa = I must give exactly the run with scale 1 and
    kappa = 2 I (FMU input = scale * u).
    """
    scaled = vendor_document(str(vendor_fmu))
    scaled["plant"]["parameters"]["arm.joint1.angle0_deg"] = 60.0
    for entry in scaled["plant"]["inputs"]:
        entry["scale"] = 2.0
    doubled = vendor_document(str(vendor_fmu))
    doubled["plant"]["parameters"].update(
        {"arm.joint1.angle0_deg": 60.0, "arm.kappa11": 2.0, "arm.kappa22": 2.0}
    )
    results = []
    for name, document in (("scaled", scaled), ("doubled", doubled)):
        scenario = write_scenario(tmp_path, name, document)
        assert simulate_in_process(scenario, tmp_path / name, "--stop-time", "0.5") == 0
        results.append(read_results(tmp_path / name))
    a, b = results
    assert a["q[1]"][0] == pytest.approx(math.pi / 3, abs=1e-12)
    assert a["q[2]"][0] == pytest.approx(-math.pi / 2, abs=1e-12)
    np.testing.assert_allclose(a["q[1]"], b["q[1]"], rtol=0.0, atol=1e-12)
    np.testing.assert_allclose(a["q[2]"], b["q[2]"], rtol=0.0, atol=1e-12)
    # The controller's u is the same too; only the FMU's input differs by the scale.
    np.testing.assert_allclose(a["u[1]"], b["u[1]"], rtol=0.0, atol=1e-9)


def test_misnamed_input_is_one_line_with_candidates(
    vendor_fmu: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A typo in a mapped name stops before the run: one line, the name, a close candidate."""
    document = vendor_document(str(vendor_fmu))
    document["plant"]["inputs"][0] = "arm.joint1.torque"
    scenario = write_scenario(tmp_path, "typo", document)
    assert simulate_in_process(scenario, tmp_path / "out") == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert "arm.joint1.torque" in err[0] and "arm.joint1.torque_cmd" in err[0]
    assert not (tmp_path / "out" / "summary.json").exists()


def test_inspect_prints_the_interface_and_a_plant_block(
    vendor_fmu: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """``fmu-ctrl inspect FMU`` names the interface and every input and output."""
    from fmu_ctrl.cli.main import main

    status = main(["inspect", str(vendor_fmu)])
    out = capsys.readouterr().out
    assert status == 0
    assert "co_simulation" in out
    for name in (*V_INPUTS, *V_ANGLES):
        assert name in out


def test_compiled_controller_equals_python_on_the_vendor_fmu(vendor_fmu: Path) -> None:
    """Scaled mapping (degrees) and a backward-difference estimator: the general compiled loop."""
    from fmu_ctrl.scenario.scenario import load_scenario
    from fmu_ctrl.sim.master import simulate

    results = {}
    for implementation in ("python", "compiled"):
        document = vendor_document()
        period = document["simulation"]["period"]
        document["simulation"].update(
            stop_time=0.1, output_interval=period, controller_implementation=implementation
        )
        path = write_scenario(vendor_fmu.parent, f"vendor_{implementation}", document)
        result = simulate(load_scenario(path))
        assert result.status == "ok" and result.controller_implementation == implementation
        results[implementation] = np.column_stack(
            [result.data[n] for n in result.data.dtype.names if n.startswith(("q[", "u["))]
        )
    np.testing.assert_allclose(results["compiled"], results["python"], rtol=0, atol=1e-12)


# --------------------------------------------- unknown directions on the vendor arm


def switching_vendor_document(kappa22: float, kappa11: float = 1.0) -> dict:
    """The vendor arm at 1 kHz under the recommended deployed sign-switching block.

    No sign is given: the signs sit in the FMU's parameters, the controller sees
    only positions in degrees (scaled), velocities by backward difference, and the
    inertia range by hand (a black box has none the review could compute).
    """
    document = vendor_document()
    recommended = json.loads((SCENARIOS / "unknown_direction_deployed.json").read_text())
    document["plant"]["parameters"] = {"arm.kappa11": kappa11, "arm.kappa12": 0.0,
                                       "arm.kappa21": 0.0, "arm.kappa22": kappa22}  # fmt: skip
    document["controller"] = recommended["controller"]
    document["design"] = {"inertia_range": [0.137, 5.763]}  # the paper arm's M(q) eigenvalues
    document["simulation"] = {**recommended["simulation"], "stop_time": 12.0}
    return document


@pytest.mark.parametrize(("kappa11", "kappa22"), [(1.0, -1.0), (-1.0, -1.0)],
                         ids=["joint 2 reversed", "kappa=-I"])  # fmt: skip
def test_vendor_arm_with_unknown_signs_tracks(
    vendor_fmu: Path, kappa11: float, kappa22: float
) -> None:
    """The second motor wired reversed (and the kappa = -I control case): the signs are found."""
    folder = vendor_fmu.parent
    name = f"switching_{kappa11:+g}_{kappa22:+g}"
    scenario = write_scenario(folder, name, switching_vendor_document(kappa22, kappa11))
    out = folder / f"out_{name}"
    assert simulate_in_process(scenario, out) == 0
    r = read_results(out)
    assert r["direction[1]"][-1] == kappa11 and r["direction[2]"][-1] == kappa22
    late = r["time"] >= 10.0  # tracks from 8.7 s on (60 s runs: the same to the end)
    for joint in (1, 2):
        assert np.max(np.abs(r[f"e[{joint}]"][late])) < 0.1
        assert np.max(np.abs(r[f"u[{joint}]"])) <= 150.0
