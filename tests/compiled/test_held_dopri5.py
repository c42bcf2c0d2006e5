"""held_dopri5.c, the integrator of the sampled loop in C, against scipy's ode("dopri5") that it
stands in for: the same states to the last bit, the same number of evaluations, the same codes
when it fails."""

import ctypes
import math
import warnings
from collections.abc import Callable
from ctypes import POINTER, c_double, c_int, c_void_p

import pytest
from scipy.integrate import ode

from fmu_ctrl.compiled.controller import doubles, load_library
from fmu_ctrl.compiled.layout import Doubles
from fmu_ctrl.compiled.mirrors import HeldDopri5

RHS = ctypes.CFUNCTYPE(c_int, c_void_p, c_double, Doubles, Doubles)
Field = Callable[[float, list[float]], list[float]]


def van_der_pol(mu: float) -> Field:
    return lambda t, x: [x[1], mu * (1.0 - x[0] * x[0]) * x[1] - x[0] + math.sin(3.0 * t)]


def stiff_decay(t: float, x: list[float]) -> list[float]:
    return [-2.0e4 * (x[0] - math.cos(t)), -x[1]]


def nan_after(t_nan: float) -> Field:
    field = van_der_pol(1.0)
    return lambda t, x: [math.nan, 0.0] if t >= t_nan else field(t, x)


def in_c(field: Field, x0: list[float], span: tuple[float, float], settings: dict) -> tuple:
    """Integrate with held_dopri5_advance; return (code, states, evaluations)."""
    n = len(x0)

    def rhs(_context, t, x, dx):
        for i, value in enumerate(field(t, x[:n])):
            dx[i] = value
        return 0

    callback, work, states = RHS(rhs), doubles(10 * n), doubles(x0)
    integrator = HeldDopri5(n=n, work=ctypes.cast(work, Doubles), **settings)
    advance = load_library().held_dopri5_advance
    advance.argtypes = [POINTER(HeldDopri5), RHS, c_void_p, c_double, c_double, Doubles]
    advance.restype = c_int
    code = advance(ctypes.byref(integrator), callback, None, *span, states)
    return code, states[:], integrator.evaluations


def in_scipy(field: Field, x0: list[float], span: tuple[float, float], settings: dict) -> tuple:
    """Integrate with scipy's ode("dopri5"), as HeldInputIntegration does; the same tuple."""
    count = [0]

    def counted(t, x):
        count[0] += 1
        return field(t, list(x))

    solver = ode(counted).set_integrator("dopri5", rtol=settings["rtol"], atol=settings["atol"],
                                         nsteps=settings["max_steps"],
                                         first_step=settings["first_step"])  # fmt: skip
    solver.set_initial_value(x0, span[0])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # dopri5 warns of the failures compared here
        states = solver.integrate(span[1])
    return solver.get_return_code(), [float(v) for v in states], count[0]


def periods(field: Field, h: float, count: int, rtol: float, atol: float) -> None:
    """Restart at every period, as a sampled run does; assert each period's result equal."""
    settings = {"rtol": rtol, "atol": atol, "first_step": h, "max_steps": 10_000}
    x = [2.0, 0.0]
    for k in range(count):
        span = (k * h, k * h + h)
        ours, scipys = in_c(field, x, span, settings), in_scipy(field, x, span, settings)
        assert ours == scipys, f"period {k}"
        x = ours[1]


@pytest.mark.parametrize("mu", [1.0, 20.0])
@pytest.mark.parametrize("h", [0.001, 0.05, 0.5])
@pytest.mark.parametrize("rtol", [1e-3, 1e-6, 1e-10])
def test_restarted_periods_give_scipys_states_bit_for_bit(mu, h, rtol):
    periods(van_der_pol(mu), h, 20, rtol, 1e-3 * rtol)


def test_one_long_integration_with_many_rejected_steps_is_scipys():
    settings = {"rtol": 1e-8, "atol": 1e-10, "first_step": 3.0, "max_steps": 10_000}
    ours = in_c(van_der_pol(50.0), [2.0, 0.0], (0.0, 3.0), settings)
    assert ours == in_scipy(van_der_pol(50.0), [2.0, 0.0], (0.0, 3.0), settings)
    assert ours[0] == 1 and ours[2] > 1000


@pytest.mark.parametrize(
    ("field", "span", "max_steps", "code"),
    [
        (van_der_pol(50.0), (0.0, 3.0), 20, -2),  # too many steps
        (nan_after(0.3), (0.0, 1.0), 10_000, None),  # NaN derivatives: as scipy, whichever
        (stiff_decay, (0.0, 20.0), 100_000, -4),  # stiffness detected
    ],
    ids=["too-many-steps", "nan", "stiff"],
)
def test_failures_end_with_scipys_code_states_and_evaluations(field, span, max_steps, code):
    settings = {"rtol": 1e-6, "atol": 1e-8, "first_step": span[1] - span[0],
                "max_steps": max_steps}  # fmt: skip
    ours = in_c(field, [1.0, 1.0], span, settings)
    assert ours[0] < 0 and (code is None or ours[0] == code)
    scipys = in_scipy(field, [1.0, 1.0], span, settings)
    assert ours[0] == scipys[0] and ours[2] == scipys[2]
    assert str(ours[1]) == str(scipys[1])  # NaN too
