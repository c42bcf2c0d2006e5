import math

import numpy as np
import pytest

from fmu_ctrl.controllers.nussbaum import (
    NUSSBAUM_FUNCTIONS,
    count_sign_changes,
    nussbaum_function,
    zeta2_cos,
)
from fmu_ctrl.controllers.rbf import RBFNetwork
from fmu_ctrl.controllers.reference import SinusoidReference


@pytest.mark.parametrize(
    ("zeta", "expected"),
    [(0.0, 0.0), (math.pi, -(math.pi**2)), (2 * math.pi, 4 * math.pi**2), (1.0, math.cos(1.0))],
)
def test_zeta2_cos_values(zeta, expected):
    assert zeta2_cos(zeta) == pytest.approx(expected, abs=1e-12)


@pytest.mark.parametrize("name", sorted(NUSSBAUM_FUNCTIONS))
def test_registry_functions_are_vectorised_and_swing_both_ways(name):
    f = nussbaum_function(name)
    z = np.linspace(0.0, 30.0, 20001)
    values = f(z)
    assert values.shape == z.shape
    assert values.max() > 5 and values.min() < -5


def test_unknown_name_raises_key_error():
    with pytest.raises(KeyError):
        nussbaum_function("no_such_function")


def test_count_sign_changes_skips_zeros():
    assert count_sign_changes([0.0, 1.0, 0.0, 2.0, -1.0, -3.0, 0.0, 4.0]) == 2
    assert count_sign_changes([]) == 0


def test_rbf_matches_direct_formula():
    net = RBFNetwork.evenly_spaced(20, (-12.5, 12.5), 1.0)
    assert net.centres[0] == -12.5 and net.centres[-1] == 12.5 and net.nodes == 20
    x = np.random.default_rng(1).normal(size=8)
    direct = [math.exp(-0.5 * np.sum((x - c) ** 2) / 1.0) for c in net.centres]
    assert net.activations(x) == pytest.approx(direct, rel=1e-12, abs=1e-300)


def test_rbf_peak_at_centre_and_width_scales():
    net = RBFNetwork(np.array([0.0, 2.0]), 2.0)
    phi = net.activations(np.full(3, 2.0))
    assert phi[1] == pytest.approx(1.0)
    assert phi[0] == pytest.approx(math.exp(-0.5 * 12.0 / 4.0))


def test_paper_reference_and_its_derivatives():
    ref = SinusoidReference(np.array([1.0, -1.0]), np.ones(2), np.zeros(2), np.zeros(2))
    t = 0.7
    q, qd, qdd = ref.evaluate(t)
    assert q == pytest.approx([math.cos(t), -math.cos(t)])
    h = 1e-6
    fd = (ref.evaluate(t + h)[0] - ref.evaluate(t - h)[0]) / (2 * h)
    assert qd == pytest.approx(fd, rel=1e-8)
    fdd = (ref.evaluate(t + h)[1] - ref.evaluate(t - h)[1]) / (2 * h)
    assert qdd == pytest.approx(fdd, rel=1e-7)
    assert ref.positions([0.0, t])[1] == pytest.approx(q)


def test_reference_offset_and_phase():
    ref = SinusoidReference(np.array([2.0]), np.array([3.0]), np.array([0.5]), np.array([0.1]))
    assert ref.evaluate(1.0)[0][0] == pytest.approx(0.1 + 2.0 * math.cos(3.0 + 0.5))
