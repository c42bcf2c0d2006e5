"""controller.zeta_dead_zone (issue 21, item 2): the law, its Jacobian, C, the FMU, the scenario.

The dead zone is zeta's drive max(0, |Psi|^2 - delta^2) (docs/theory.md §2.8), the same
definition as the deployment layer's ``zeta_dead_zone``.  Every implementation is held to
the numpy reference below, on both sides of the kink and at it.
"""

import ctypes
import dataclasses
import json
import math
import zipfile
from ctypes import POINTER, c_double, c_void_p
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from helpers import ROOT
from helpers.controller_runs import input_signals, python_run
from helpers.controller_runs import sampled as sampled_file
from helpers.jacobians import central_jacobian, point

from fmu_ctrl.cli.main import main
from fmu_ctrl.compiled.controller import OK, CompiledController, doubles, load_library
from fmu_ctrl.compiled.controller import npid_parameters as c_parameters
from fmu_ctrl.compiled.layout import scratch_size, terms_size
from fmu_ctrl.compiled.mirrors import NpidLaw
from fmu_ctrl.controllers.jacobian import controller_jacobian, zeta_drive_and_slope
from fmu_ctrl.controllers.nussbaum import count_sign_changes, zeta2_cos
from fmu_ctrl.controllers.nussbaum_pid import NussbaumPID
from fmu_ctrl.controllers.rbf import RBFNetwork
from fmu_ctrl.exceptions import ScenarioError
from fmu_ctrl.export.controller_fmu import export_controller
from fmu_ctrl.fmu.plant import open_plant
from fmu_ctrl.scenario.scenario import load_scenario
from fmu_ctrl.sim.continuous import ClosedLoop
from fmu_ctrl.sim.continuous_compiled import CompiledClosedLoop
from fmu_ctrl.sim.loops import closed_loop
from fmu_ctrl.sim.master import build_controller, simulate

TOLERANCE = 1e-12
PAPER = load_scenario(ROOT / "scenarios" / "paper.json")
RBF = RBFNetwork.evenly_spaced(7, (-2.0, 2.0), 1.5)  # nodes near the points: phi not ~0


def controller(delta: float, joints: int = 2) -> NussbaumPID:
    gains = dataclasses.replace(PAPER.controller.gains, zeta_dead_zone=delta)
    return NussbaumPID(joints, gains, zeta2_cos, RBF)


def scenario_file(tmp_path: Path, base: str = "paper.json", controller=None, **simulation) -> Path:
    """Write `base` with controller keys and simulation keys changed."""
    doc = json.loads((ROOT / "scenarios" / base).read_text())
    given = controller or {}
    doc["controller"] = given if "type" in given else doc["controller"] | given
    doc["simulation"].update(simulation)
    path = tmp_path / f"{base}-{len(list(tmp_path.iterdir()))}.json"
    path.write_text(json.dumps(doc))
    return path


def reference_law(c: NussbaumPID, xi, q, qd, q_ref, qd_ref):
    """u and d(xi)/dt written out with numpy: docs/theory.md §2.3, §2.4 and §2.8."""
    g, n = c.gains, c.joints
    e, e_dot = q_ref - q, qd_ref - qd
    integral, psi_hat, zeta = xi[:n], xi[n:-1], xi[-1]
    psi = 2 * g.gamma * e + g.gamma**2 * integral + e_dot
    phi = c.rbf.activations(np.concatenate((e, e_dot, q, psi)))
    gain = g.k_delta - g.alpha * psi_hat @ phi
    u = -gain * zeta**2 * np.cos(zeta) * psi
    d_psi_hat = -g.adaptation_gain * (g.alpha * (psi @ psi) * phi + g.sigma * psi_hat)
    d_zeta = gain * max(0.0, psi @ psi - g.zeta_dead_zone**2)
    return u, np.concatenate((e, d_psi_hat, [d_zeta]))


def psi_squared(c: NussbaumPID, xi, q, qd, q_ref, qd_ref) -> float:
    return float(np.sum(c.terms(xi, q, qd, q_ref, qd_ref).psi ** 2))


def kink_sides(seed: int, joints: int = 2):
    """A generic point and, for it, a delta below |Psi| (zeta driven) and one above (at rest)."""
    args = point(controller(0.0, joints), seed)
    s = psi_squared(controller(0.0, joints), *args)
    return args, {"driven": math.sqrt(0.8 * s), "resting": math.sqrt(1.2 * s)}


@pytest.mark.parametrize("joints", [2, 3])
def test_every_python_form_of_the_law_is_the_numpy_reference_on_both_sides(joints):
    for seed in range(3):
        args, deltas = kink_sides(seed, joints)
        for side, delta in deltas.items():
            c = controller(delta, joints)
            u_ref, dxi_ref = reference_law(c, *args)
            u, dxi = c.evaluate(*(a.tolist() for a in args))
            u_np, dxi_np = c.command_and_derivative(*args)
            terms = c.terms(*args)
            for got in (np.array(dxi), dxi_np, terms.state_derivative):
                np.testing.assert_allclose(got, dxi_ref, rtol=1e-12, atol=1e-12)
            for got in (np.array(u), u_np, terms.u):
                np.testing.assert_allclose(got, u_ref, rtol=1e-12, atol=1e-12)
            plain = controller(0.0, joints).command_and_derivative(*args)[1]
            assert bool(dxi_np[-1] == 0.0) is (side == "resting")
            np.testing.assert_array_equal(dxi_np[:-1], plain[:-1])  # only zeta's rate changes
            if side == "driven":
                assert 0.0 < abs(dxi_np[-1]) < abs(plain[-1])


def test_without_the_key_zeta_integrates_the_papers_drive():
    """No key: delta 0 and d(zeta)/dt = G |Psi|^2 exactly, at rest nowhere."""
    c = build_controller(PAPER)
    assert c.gains.zeta_dead_zone == 0.0
    for seed in range(3):
        xi, q, qd, q_ref, qd_ref = point(c, seed)
        terms = c.terms(xi, q, qd, q_ref, qd_ref)
        gain = c.gains.k_delta + terms.kappa_delta
        psi = terms.psi.tolist()
        assert terms.state_derivative[-1] == gain * sum(p * p for p in psi) != 0.0


@pytest.mark.parametrize("joints", [2, 3])
def test_jacobian_matches_differences_on_both_sides_of_the_kink(joints):
    for seed in range(3):
        args, deltas = kink_sides(seed, joints)
        xi, q, qd, q_ref, qd_ref = args
        for side, delta in deltas.items():
            c = controller(delta, joints)

            def stacked(q=q, qd=qd, xi=xi, c=c, q_ref=q_ref, qd_ref=qd_ref):
                return np.concatenate(c.command_and_derivative(xi, q, qd, q_ref, qd_ref))

            jac = controller_jacobian(c, xi, q, qd, q_ref, qd_ref)
            for analytic, wrt, x in (
                (np.vstack((jac.du_dq, jac.dxi_dq)), lambda v: stacked(q=v), q),
                (np.vstack((jac.du_dqd, jac.dxi_dqd)), lambda v: stacked(qd=v), qd),
                (np.vstack((jac.du_dxi, jac.dxi_dxi)), lambda v: stacked(xi=v), xi),
            ):
                numeric = central_jacobian(wrt, x)
                np.testing.assert_allclose(analytic, numeric, rtol=1e-5,
                                           atol=1e-6 * np.abs(numeric).max())  # fmt: skip
            zeta_row = np.concatenate((jac.dxi_dq[-1], jac.dxi_dqd[-1], jac.dxi_dxi[-1]))
            assert bool(not zeta_row.any()) is (side == "resting")


def kink_point(c: NussbaumPID):
    """A point with |Psi|^2 = delta^2 exactly: Psi = e = (0.75, 1.0) for gamma = 0.5, delta 1.25."""
    assert c.gains.gamma == 0.5 and c.gains.zeta_dead_zone == 1.25
    xi = np.zeros(c.state_size)
    xi[2:-1], xi[-1] = -0.01, 2.0  # weights and zeta non-zero: kappa_Delta and N active
    q, qd = np.zeros(2), np.array([0.3, -0.2])
    return xi, q, qd, np.array([0.75, 1.0]), qd.copy()


def test_at_the_kink_the_jacobian_takes_the_dead_zones_side():
    dsq = np.arange(1.0, 5.0)
    drive, slope = zeta_drive_and_slope(1.5625, 1.25, dsq)
    assert drive == 0.0 and not slope.any()
    assert zeta_drive_and_slope(math.nextafter(1.5625, 2.0), 1.25, dsq)[1] is dsq
    assert zeta_drive_and_slope(0.0, 0.0, dsq) == (0.0, dsq)  # no dead zone: dS itself
    c = controller(1.25)
    args = kink_point(c)
    assert psi_squared(c, *args) == 1.5625
    jac = controller_jacobian(c, *args)
    assert not np.concatenate((jac.dxi_dq[-1], jac.dxi_dqd[-1], jac.dxi_dxi[-1])).any()
    assert jac.du_dq.any() and jac.dxi_dq[2:-1].any()  # the rest of the Jacobian is there


def c_law(c: NussbaumPID, args) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """u, d(xi)/dt and the Jacobian of npid_law.c at one point, called directly."""
    xi, q, qd, q_ref, qd_ref = args
    n = c.joints
    # The reference at t = 0 gives amplitude + offset = q_ref and -amplitude omega sin 0 = 0:
    # carry qd_ref in through qd (only e_dot = qd_ref - qd enters the law).
    reference = dataclasses.replace(PAPER.reference, amplitude=q_ref, offset=np.zeros(n))
    parameters, arrays = c_parameters(c, reference)
    q_in, qd_in = doubles(q.tolist()), doubles((qd - qd_ref).tolist())
    u, terms, scratch = doubles(n), doubles(terms_size(n)), doubles(scratch_size(n, c.rbf.nodes))
    law = NpidLaw(parameters, ctypes.cast(q_in, POINTER(c_double)),
                  ctypes.cast(qd_in, POINTER(c_double)), ctypes.cast(q_in, POINTER(c_double)), n,
                  ctypes.cast(u, POINTER(c_double)), terms, scratch)  # fmt: skip
    library = load_library()
    library.npid_law.argtypes = [POINTER(NpidLaw), c_double, c_void_p, c_void_p]
    library.npid_law_jacobian.argtypes = library.npid_law.argtypes
    library.npid_law_jacobian.restype = None
    xi_c, dxi = np.array(xi, dtype=float), np.zeros(len(xi))
    jac = np.zeros((n + len(xi), 2 * n + len(xi)))
    assert library.npid_law(ctypes.byref(law), 0.0, xi_c.ctypes.data, dxi.ctypes.data) == 0
    library.npid_law_jacobian(ctypes.byref(law), 0.0, xi_c.ctypes.data, jac.ctypes.data)
    del arrays
    return np.array(u[:]), dxi, jac


def test_c_law_and_jacobian_equal_python_on_both_sides_and_at_the_kink():
    cases = [(controller(1.25), kink_point(controller(1.25)))]
    for seed in range(3):
        args, deltas = kink_sides(seed)
        cases += [(controller(delta), args) for delta in deltas.values()]
    resting = []
    for c, args in cases:
        xi, q, qd, q_ref, qd_ref = args
        shifted = (xi, q, qd - qd_ref, q_ref, np.zeros_like(qd_ref))  # what c_law hands C
        u, dxi = c.command_and_derivative(*shifted)
        j = controller_jacobian(c, *shifted)
        expected_jac = np.block([[j.du_dq, j.du_dqd, j.du_dxi], [j.dxi_dq, j.dxi_dqd, j.dxi_dxi]])
        u_c, dxi_c, jac_c = c_law(c, args)
        np.testing.assert_allclose(u_c, u, rtol=0, atol=TOLERANCE * max(1.0, np.abs(u).max()))
        np.testing.assert_allclose(dxi_c, dxi, rtol=0, atol=TOLERANCE * max(1.0, np.abs(dxi).max()))
        scale = max(1.0, np.abs(expected_jac).max())
        np.testing.assert_allclose(jac_c, expected_jac, rtol=0, atol=TOLERANCE * scale)
        resting.append(bool(dxi_c[-1] == 0.0 and not jac_c[-1].any()))
    assert resting[0] and set(resting[1:]) == {True, False}  # the kink, then both sides


@pytest.mark.parametrize(
    ("delta", "initial_zeta", "stop_time", "crossings"),
    [(4.5, 0.0, 0.5, 1),  # at rest while |Psi| < 4.5 (0.8 at t = 0), driven from 0.18 s
     (0.3, 15.7, 1.5, 4)],  # N < 0 from the start: driven, at rest from 0.015 s, then chatter
)  # fmt: skip
def test_compiled_sampled_controller_equals_python_at_every_sample(
    tmp_path, delta, initial_zeta, stop_time, crossings
):
    path = sampled_file(tmp_path)
    doc = json.loads(path.read_text())
    doc["controller"] |= {"zeta_dead_zone": delta, "initial_zeta": initial_zeta}
    doc["simulation"] |= {"stop_time": stop_time, "output_interval": 0.01}
    path.write_text(json.dumps(doc))
    scenario = load_scenario(path)
    python = build_controller(scenario)
    assert python.gains.zeta_dead_zone == delta
    h, n = scenario.simulation.period, scenario.joints
    compiled = CompiledController(python, scenario.reference, h, np.inf, np.inf)
    xi = python.initial_state().tolist()
    resting = []
    with open_plant(scenario.plant, n, "sampled") as plant:
        for k in range(round(scenario.simulation.stop_time / h)):
            t = k * h
            measured = plant.read_outputs()
            q, qd = measured[:n], measured[n : 2 * n]
            terms = python.terms(xi, q, qd, *scenario.reference.evaluate_floats(t))
            compiled.q[:], compiled.qd[:] = q, qd
            assert compiled.sample(t) == OK
            np.testing.assert_allclose(compiled.terms[5 * n : 6 * n], terms.u, rtol=0,
                                       atol=TOLERANCE)  # fmt: skip
            np.testing.assert_allclose(
                compiled.dxi[:],
                terms.state_derivative,
                rtol=0,
                atol=TOLERANCE * max(1.0, abs(terms.state_derivative[-1])),
            )
            xi = [a + h * b for a, b in zip(xi, terms.state_derivative.tolist(), strict=True)]
            np.testing.assert_allclose(compiled.xi[:], xi, rtol=0, atol=TOLERANCE)
            resting.append(terms.state_derivative[-1] == 0.0)
            plant.set_inputs(terms.u.tolist())
            plant.do_step(t, h)
    assert np.count_nonzero(np.diff(resting)) >= crossings and xi[-1] != initial_zeta


def test_sampled_fast_path_run_equals_the_python_run(tmp_path):
    runs = {}
    for choice in ("python", "compiled"):
        path = sampled_file(tmp_path)
        doc = json.loads(path.read_text())
        doc["controller"]["zeta_dead_zone"] = 4.5
        doc["simulation"] |= {"stop_time": 1.0, "output_interval": 0.01,
                              "controller_implementation": choice}  # fmt: skip
        path.write_text(json.dumps(doc))
        runs[choice] = simulate(load_scenario(path))
        assert runs[choice].controller_implementation == choice
    python, compiled = runs["python"].data, runs["compiled"].data
    assert python.dtype.names == compiled.dtype.names and len(python) == len(compiled)
    for name in python.dtype.names:
        np.testing.assert_allclose(compiled[name], python[name], rtol=0, atol=TOLERANCE)
    assert python["zeta"][0] == python["zeta"][1] == 0.0 and python["zeta"][-1] > 1.0


def test_compiled_continuous_loop_equals_python_on_both_sides(tmp_path):
    """Right-hand side and Jacobian of CompiledClosedLoop against ClosedLoop, delta 0.5 .. 8."""
    scenario = load_scenario(scenario_file(tmp_path, stop_time=0.05))
    sides = set()
    with open_plant(scenario.plant, scenario.joints, "continuous") as plant:
        for delta in (0.5, 2.0, 8.0):
            gains = dataclasses.replace(scenario.controller.gains, zeta_dead_zone=delta)
            c = NussbaumPID(2, gains, zeta2_cos, RBFNetwork.evenly_spaced(20, (-12.5, 12.5), 1.0))
            python = ClosedLoop(plant, c, scenario.reference)
            compiled = closed_loop(scenario, plant, c)
            assert isinstance(compiled, CompiledClosedLoop)
            rng = np.random.default_rng(0)
            y0 = python.initial_state()
            for t in np.linspace(0.1, 3.0, 4):
                y = y0 + rng.normal(size=y0.size) * 0.3
                for name in ("derivative", "jacobian"):
                    expected, got = getattr(python, name)(t, y), getattr(compiled, name)(t, y)
                    scale = max(1.0, float(np.abs(expected).max()))
                    np.testing.assert_allclose(got, expected, rtol=0, atol=TOLERANCE * scale)
                sides.add(bool(python.derivative(t, y)[-1] == 0.0))
    assert sides == {True, False}


def test_compiled_continuous_run_matches_the_python_run(tmp_path):
    """delta = 1.5: zeta rests from t = 0 until |Psi| (0.8 at t = 0) passes 1.5."""
    runs = {
        choice: simulate(load_scenario(scenario_file(
            tmp_path, controller={"zeta_dead_zone": 1.5}, stop_time=0.3,
            controller_implementation=choice)))
        for choice in ("python", "auto")
    }  # fmt: skip
    assert runs["auto"].controller_implementation == "compiled"
    python, compiled = runs["python"].data, runs["auto"].data
    for name in python.dtype.names:
        np.testing.assert_allclose(compiled[name], python[name], rtol=1e-9, atol=1e-9)
    zeta = python["zeta"]
    assert zeta[1] == 0.0 and zeta[-1] > 0.1


def test_paper_scenario_has_no_late_sign_change_with_the_dead_zone(tmp_path):
    """paper.json at 60 s: N(zeta) changes sign at 35.97 s without it, never after 15 s with."""
    late = {}
    for delta in (None, 0.1):
        keys = {"zeta_dead_zone": delta} if delta is not None else {}
        data = simulate(load_scenario(scenario_file(tmp_path, controller=keys,
                                                    stop_time=60.0))).data  # fmt: skip
        late[delta] = count_sign_changes(data["N"][data["time"] > 15.0])
        tail = data["time"] >= 50.0
        e = np.abs(np.column_stack((data["e[1]"], data["e[2]"]))[tail])
        assert e.max() < 0.01  # both track at the end; without, after the late burst
    assert late[None] >= 1 and late[0.1] == 0


def test_controller_fmu_carries_the_dead_zone_and_gives_the_python_command(tmp_path):
    path = sampled_file(tmp_path)
    doc = json.loads(path.read_text())
    doc["controller"]["zeta_dead_zone"] = 1.5
    path.write_text(json.dumps(doc))
    scenario = load_scenario(path)
    fmu = export_controller(scenario, tmp_path / "NussbaumPID.fmu")
    starts = {v.name: v.start for v in read_model_description(str(fmu)).modelVariables}
    assert float(starts["zeta_dead_zone"]) == 1.5 and starts["deployment"] == "false"
    run = python_run(scenario)
    n, steps = scenario.joints, len(run["u"])
    result = simulate_fmu(str(fmu), start_time=0.0, stop_time=steps * 2e-4, output_interval=2e-4,
                          input=input_signals(run, ("q", "qd")),
                          output=[f"u[{i}]" for i in range(1, n + 1)] + ["zeta"])  # fmt: skip
    u = np.column_stack([result[f"u[{i}]"] for i in range(1, n + 1)])
    np.testing.assert_allclose(u[1:], run["u"], rtol=0, atol=TOLERANCE)
    plain = simulate_fmu(str(fmu), start_time=0.0, stop_time=steps * 2e-4, output_interval=2e-4,
                         input=input_signals(run, ("q", "qd")),
                         start_values={"zeta_dead_zone": 0.0}, output=["zeta"])  # fmt: skip
    assert result["zeta"][20] == 0.0 < plain["zeta"][20]  # at rest with it, driven without
    assert result["zeta"][-1] > 0.0


def test_export_ssp_carries_the_dead_zone(tmp_path):
    doc = json.loads(sampled_file(tmp_path).read_text())
    doc["controller"]["zeta_dead_zone"] = 0.25
    path = tmp_path / "dz.json"
    path.write_text(json.dumps(doc))
    assert main(["export-ssp", str(path), "-o", str(tmp_path / "dz.ssp")]) == 0
    with zipfile.ZipFile(tmp_path / "dz.ssp") as archive:
        ssv = archive.read("resources/controller.ssv").decode()
    entry = ssv[ssv.index('name="zeta_dead_zone"') :]
    assert 'value="0.25"' in entry[: entry.index("</ssv:Parameter>")]


def test_with_the_layer_the_key_is_the_layers_dead_zone(tmp_path):
    layer_key = load_scenario(ROOT / "scenarios" / "deployed.json").controller
    doc = json.loads((ROOT / "scenarios" / "deployed.json").read_text())
    del doc["controller"]["deployment"]["zeta_dead_zone"]
    doc["controller"]["zeta_dead_zone"] = 0.1
    path = tmp_path / "law-key.json"
    path.write_text(json.dumps(doc))
    law_key = load_scenario(path).controller
    assert law_key == layer_key  # one dead zone, applied by the layer after its scaling
    assert law_key.gains.zeta_dead_zone == 0.0 and law_key.deployment.zeta_dead_zone == 0.1


def test_both_keys_are_refused_in_one_line_naming_both(tmp_path):
    doc = json.loads((ROOT / "scenarios" / "deployed.json").read_text())
    doc["controller"]["zeta_dead_zone"] = 0.1
    path = tmp_path / "both.json"
    path.write_text(json.dumps(doc))
    with pytest.raises(ScenarioError) as error:
        load_scenario(path)
    message = str(error.value)
    assert "\n" not in message and str(path) in message
    assert "controller.zeta_dead_zone" in message
    assert "controller.deployment.zeta_dead_zone" in message


@pytest.mark.parametrize(
    ("controller", "field"),
    [({"zeta_dead_zone": -0.1}, "controller.zeta_dead_zone"),
     ({"type": "known_sign_pid", "gamma": 0.5, "gain": 100.0, "zeta_dead_zone": 0.1},
      "controller.zeta_dead_zone")],
)  # fmt: skip
def test_bad_dead_zone_keys_name_the_file_and_the_field(tmp_path, controller, field):
    path = scenario_file(tmp_path, controller=controller)
    with pytest.raises(ScenarioError) as error:
        load_scenario(path)
    assert error.value.field == field and str(path) in str(error.value)
