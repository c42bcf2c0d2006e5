import numpy as np
import pytest

from fmu_ctrl.exceptions import SimulationError
from fmu_ctrl.fmu.non_finite import first_non_finite, refuse_non_finite

NAMES = ("a", "b", "c")


@pytest.mark.parametrize(
    ("values", "index"),
    [
        ([1.0, 2.0, 3.0], -1),
        ([1e308, 1e308, -1.0], -1),  # a sum would overflow; the entries are finite
        ([1.0, np.nan, np.inf], 1),
        ([1.0, 2.0, -np.inf], 2),
    ],
)
def test_first_non_finite(values, index):
    assert first_non_finite(np.array(values)) == index
    assert first_non_finite([float(v) for v in values]) == index  # the hot path's lists


def test_refuse_names_the_variable_and_time():
    with pytest.raises(SimulationError) as info:
        refuse_non_finite(np.array([0.0, 0.0, np.nan]), NAMES, "output", "x.fmu", 1.25, [])
    assert str(info.value) == "x.fmu: non-finite output c = nan (status OK) at t = 1.25 s"


def test_non_finite_arguments_are_not_the_fmus_fault():
    given = [np.array([np.inf, 0.0])]
    refuse_non_finite(np.array([np.nan, 0.0, 0.0]), NAMES, "derivative", "x.fmu", 0.0, given)
