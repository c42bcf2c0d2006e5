"""The optimised hot path equals the vectorised reference, and runs are bit-deterministic."""

import dataclasses
import pickle

import numpy as np
import pytest
from helpers import SCENARIOS

from fmu_ctrl.controllers.nussbaum import NUSSBAUM_FUNCTIONS, scalar_nussbaum
from fmu_ctrl.controllers.nussbaum_pid import NussbaumPID
from fmu_ctrl.controllers.rbf import RBFNetwork
from fmu_ctrl.fmu.plant import open_plant
from fmu_ctrl.scenario.scenario import load_scenario
from fmu_ctrl.sim.continuous import ClosedLoop
from fmu_ctrl.sim.master import build_controller, simulate

PAPER = load_scenario(SCENARIOS / "paper.json")


def controller(joints: int, nodes: int, nussbaum: str = "zeta2_cos") -> NussbaumPID:
    rbf = RBFNetwork.evenly_spaced(nodes, (-12.5, 12.5), 1.0)
    return NussbaumPID(joints, PAPER.controller.gains, NUSSBAUM_FUNCTIONS[nussbaum], rbf)


def random_points(c: NussbaumPID, count: int, seed: int):
    """States and measurements over several orders of magnitude, as a run visits them."""
    rng = np.random.default_rng(seed)
    for _ in range(count):
        scale = 10.0 ** rng.uniform(-3, 1)
        xi = rng.normal(size=c.state_size) * scale
        xi[-1] = rng.uniform(0.0, 20.0)  # zeta: across several sign changes of N
        yield xi, *(rng.normal(size=(4, c.joints)) * scale)


def assert_close(fast: list[float], reference: np.ndarray, rel: float = 1e-12) -> None:
    """Equal to `rel` of the vector's magnitude (entries near zero are not held relatively)."""
    bound = rel * max(float(np.max(np.abs(reference))), 1e-300)
    np.testing.assert_allclose(np.array(fast), reference, rtol=0, atol=bound)


@pytest.mark.parametrize(
    ("joints", "nodes", "nussbaum"),
    [(2, 20, "zeta2_cos"), (3, 20, "zeta2_cos"), (2, 80, "zeta_cos_sqrt"), (1, 5, "exp_cos")],
)
def test_evaluate_equals_the_vectorised_reference(joints, nodes, nussbaum):
    c = controller(joints, nodes, nussbaum)
    for xi, q, qd, q_ref, qd_ref in random_points(c, 300, seed=joints * nodes):
        u_ref, dxi_ref = c.command_and_derivative(xi, q, qd, q_ref, qd_ref)
        u, dxi = c.evaluate(*(v.tolist() for v in (xi, q, qd, q_ref, qd_ref)))
        assert_close(u, u_ref)
        assert_close(dxi, dxi_ref)
        assert_close(dxi[joints:-1], dxi_ref[joints:-1])  # the weight law on its own scale


def test_evaluate_is_bit_deterministic_and_terms_record_what_is_applied():
    c = controller(2, 20)
    for xi, q, qd, q_ref, qd_ref in random_points(c, 50, seed=7):
        args = [v.tolist() for v in (xi, q, qd, q_ref, qd_ref)]
        u, dxi = c.evaluate(*args)
        assert c.evaluate(*args) == (u, dxi)
        terms = c.terms(xi, q, qd, q_ref, qd_ref)  # arrays in, as recorded
        assert terms.u.tolist() == u and terms.state_derivative.tolist() == dxi


def test_float_activations_equal_the_vectorised_ones():
    net = RBFNetwork.evenly_spaced(20, (-12.5, 12.5), 1.0)
    rng = np.random.default_rng(1)
    for _ in range(200):
        x = rng.normal(size=8) * 10.0 ** rng.uniform(-2, 1)
        reference = net.activations(x)
        fast = np.array(net.activations_floats(x.tolist()))
        np.testing.assert_allclose(fast, reference, rtol=1e-12, atol=1e-300)


def test_float_references_equal_the_vectorised_ones():
    reference = load_scenario(SCENARIOS / "three_link.json").reference
    for t in np.linspace(0.0, 100.0, 1001):
        q_ref, qd_ref, _ = reference.evaluate(t)
        q_fast, qd_fast = reference.evaluate_floats(float(t))
        np.testing.assert_allclose(q_fast, q_ref, rtol=1e-15, atol=1e-15)
        np.testing.assert_allclose(qd_fast, qd_ref, rtol=1e-15, atol=1e-15)


@pytest.mark.parametrize("name", sorted(NUSSBAUM_FUNCTIONS))
def test_scalar_nussbaum_twins_equal_the_array_forms(name):
    function = NUSSBAUM_FUNCTIONS[name]
    zeta = np.linspace(-6.0, 30.0, 3001) if name != "exp_cos" else np.linspace(-5.0, 5.0, 3001)
    fast = np.array([scalar_nussbaum(function)(z) for z in zeta.tolist()])
    np.testing.assert_allclose(fast, function(zeta), rtol=1e-14, atol=1e-300)
    unregistered = scalar_nussbaum(lambda z: function(z))  # no twin: falls back to the array form
    assert unregistered(1.5) == float(function(1.5))


def test_closed_loop_rhs_equals_the_reference_composition(plant_fmu_path):
    """The list-based right-hand side against the FMU calls and the numpy controller."""
    c = build_controller(PAPER)
    with open_plant(PAPER.plant, 2, "continuous") as plant:
        loop = ClosedLoop(plant, c, PAPER.reference)
        y0 = loop.initial_state()
        for xi, q, qd, *_ in random_points(c, 50, seed=3):
            t = abs(float(q[0]))
            y = np.concatenate((q, qd, xi))
            measured = np.array(plant.evaluate_outputs(t, y[:4]))
            q_ref, qd_ref, _ = PAPER.reference.evaluate(t)
            u, dxi = c.command_and_derivative(y[4:], measured[:2], measured[2:4], q_ref, qd_ref)
            dx = np.array(plant.derivatives(u))
            fast = loop.derivative(t, y)
            assert_close(fast[4:], dxi)
            np.testing.assert_allclose(fast[:4], dx, rtol=1e-9, atol=1e-9 * np.abs(dx).max())
        assert y0.shape == (4 + c.state_size,)


@pytest.mark.parametrize("mode", ["continuous", "sampled"])
def test_runs_are_bit_deterministic(mode, plant_fmu_path):
    simulation = dataclasses.replace(PAPER.simulation, mode=mode, stop_time=0.5, period=2e-4)
    scenario = dataclasses.replace(PAPER, simulation=simulation)
    first, second = simulate(scenario), simulate(scenario)
    assert first.status == second.status == "ok"
    assert first.data.tobytes() == second.data.tobytes()


def test_controller_pickles_with_its_hot_path():
    """Isolation sends results, controller included, from a child process."""
    c = build_controller(PAPER)
    twin = pickle.loads(pickle.dumps(c))
    xi, q, qd, q_ref, qd_ref = (v.tolist() for v in next(random_points(c, 1, seed=5)))
    assert twin.evaluate(xi, q, qd, q_ref, qd_ref) == c.evaluate(xi, q, qd, q_ref, qd_ref)
