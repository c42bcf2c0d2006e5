"""The table reference's spline and the disturbance table's interpolation (pure math)."""

import math

import numpy as np
import pytest
from helpers.table_inputs import TABLE_SCENARIO
from scipy.interpolate import CubicSpline

from fmu_ctrl.controllers.disturbance import TableDisturbance
from fmu_ctrl.controllers.reference import TableReference
from fmu_ctrl.scenario.scenario import load_scenario


def test_the_hot_path_evaluates_scipys_spline():
    """evaluate_floats equals scipy's CubicSpline (not-a-knot) and its derivative to 1e-12."""
    rng = np.random.default_rng(23)
    times = np.cumsum(rng.uniform(0.01, 0.2, 40))
    samples = rng.normal(size=(40, 3))
    reference = TableReference(times=times, samples=samples)
    spline = CubicSpline(times, samples, axis=0, bc_type="not-a-knot")
    probes = np.concatenate([times, rng.uniform(times[0] - 0.1, times[-1] + 0.1, 500)])
    for t in probes.tolist():
        q_ref, qd_ref = reference.evaluate_floats(t)
        np.testing.assert_allclose(q_ref, spline(t), rtol=0, atol=1e-12)
        np.testing.assert_allclose(qd_ref, spline(t, 1), rtol=0, atol=1e-12)
        q, qd, qdd = reference.evaluate(t)
        np.testing.assert_allclose(qdd, spline(t, 2), rtol=0, atol=1e-12)
    assert reference.joints == 3
    np.testing.assert_array_equal(reference.samples[5], reference.evaluate_floats(times[5])[0])
    knots, c = reference.coefficients()
    assert c.shape == (4, 39, 3) and knots.shape == (40,)


def test_a_table_of_the_cosines_is_close_to_the_cosines():
    """Sampled every 10 ms, q_d within 3e-10 rad and qd_d within 2e-7 rad/s of the cosine."""
    reference = load_scenario(TABLE_SCENARIO).reference
    for t in np.linspace(0.0, 4.0, 4001).tolist():
        q_ref, qd_ref = reference.evaluate_floats(t)
        assert abs(q_ref[0] - math.cos(t)) < 3e-10 and abs(q_ref[1] + math.cos(t)) < 3e-10
        assert abs(qd_ref[0] + math.sin(t)) < 2e-7 and abs(qd_ref[1] - math.sin(t)) < 2e-7


def test_disturbance_is_linear_with_steps():
    """Straight lines between rows; a repeated time is a step, its second row from then on."""
    d = TableDisturbance(
        times=np.array([0.0, 1.0, 1.0, 3.0]), values=np.array([[0.0], [2.0], [5.0], [1.0]])
    )
    assert d.at(0.5) == [1.0]
    assert d.at(1.0 - 1e-12) == pytest.approx([2.0])
    assert d.at(1.0) == [5.0]
    assert d.at(2.0) == [3.0]
    assert d.at(-1.0) == [0.0] and d.at(10.0) == [1.0]
