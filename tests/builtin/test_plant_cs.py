"""Co-Simulation of the built-in plant FMUs: calling sequence, RK4 integrator, accuracy.

fmi2DoStep integrates with classic RK4 in ceil(h / max_internal_step) equal
substeps, inputs held over the step.  Model Exchange runs of the same FMU
(integrated by fmpy's CVode or by scipy) are the references.
"""

from __future__ import annotations

from ctypes import POINTER, c_double, c_int, c_size_t
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy.fmi2 import (
    fmi2CoSimulation,
    fmi2Discard,
    fmi2DoStepStatus,
    fmi2Error,
    fmi2LastSuccessfulTime,
    fmi2ModelExchange,
    fmi2OK,
    fmi2Terminated,
)
from fmpy.util import read_csv, validate_result
from helpers import PLANT_DIR
from helpers.arm_models import state_names
from helpers.fmu_instance import Instance, vr_array
from helpers.fmus import ExtractedFMU
from scipy.integrate import solve_ivp


@pytest.fixture
def fmu(builtin_arm: ExtractedFMU) -> ExtractedFMU:
    """Each built-in FMU, extracted."""
    return builtin_arm


@pytest.fixture
def open_instances(instances):
    """Factory of instances (Co-Simulation unless told), all freed after the test."""

    def make(fmu: ExtractedFMU, kind: int = fmi2CoSimulation) -> Instance:
        return instances(fmu, kind)

    return make


@pytest.fixture
def slave(fmu, open_instances) -> Instance:
    return open_instances(fmu)


def run_cs(slave: Instance, times: np.ndarray, names: list[str]) -> np.ndarray:
    """Step through `times` (the first is the start) and record `names` at each point."""
    rows = [slave.get(names)]
    for t, t_next in zip(times[:-1], times[1:], strict=True):
        assert slave.do_step(t, t_next - t) == fmi2OK
        rows.append(slave.get(names))
    return np.array(rows)


# ------------------------------------------------------ FMI conformance


def test_model_description_offers_both_interfaces(fmu) -> None:
    """validate_fmu passes: tests/builtin/test_plant_fmu.py checks it for every built-in arm."""
    md = fmu.md
    assert md.modelExchange.modelIdentifier == md.coSimulation.modelIdentifier == md.modelName
    cs = md.coSimulation
    assert cs.canHandleVariableCommunicationStepSize and not cs.canInterpolateInputs
    assert cs.maxOutputDerivativeOrder == 0 and not cs.canRunAsynchronuously
    (step,) = [v for v in md.modelVariables if v.name == "max_internal_step"]
    assert (step.causality, step.variability, float(step.start)) == ("parameter", "fixed", 2e-4)


def test_two_link_cs_reproduces_cross_check_reference(plant_fmu_path: Path) -> None:
    reference = read_csv(PLANT_DIR / "TwoLinkArm_ref.csv")
    names = state_names(2)
    result = fmpy.simulate_fmu(
        str(plant_fmu_path),
        fmi_type="CoSimulation",
        stop_time=10.0,
        output_interval=0.02,
        input=read_csv(PLANT_DIR / "TwoLinkArm_in.csv"),
        output=names,
    )
    assert len(result) == len(reference)
    np.testing.assert_allclose(result["time"], reference["time"], atol=1e-12)
    assert validate_result(result, reference) == 0
    # Over 2 s the reference (CVode, RelTol 1e-10) itself carries up to 1e-6
    # rad/s of solver error (see the next test); RK4 at 0.2 ms is far closer.
    early = reference["time"] <= 2.0
    for name in names:
        np.testing.assert_allclose(result[name][early], reference[name][early], atol=1.5e-6)


def test_cs_agrees_with_tight_model_exchange_run(fmu) -> None:
    path, _, md = fmu
    names = state_names(len(md.derivatives) // 2)
    runs = {
        kind: fmpy.simulate_fmu(
            str(path),
            fmi_type=kind,
            solver="CVode",
            relative_tolerance=1e-13,
            stop_time=2.0,
            output_interval=0.02,
            output=names,
        )
        for kind in ("ModelExchange", "CoSimulation")
    }
    for name in names:
        reference = runs["ModelExchange"][name]
        error = np.max(np.abs(runs["CoSimulation"][name] - reference))
        # measured: <= 4.1e-9 (two links), <= 3.5e-8 (three links), i.e. at most
        # 1.4e-9 of the signal's range
        assert error < 1e-7 and error < 1e-8 * np.ptp(reference), name


# --------------------------------------------------------- the integrator


def test_substeps_follow_max_internal_step_exactly(fmu, open_instances) -> None:
    """A step of h is exactly ceil(h / max_internal_step) RK4 substeps of h / n."""
    me = open_instances(fmu, fmi2ModelExchange)
    me.start({"u[1]": 2.0})
    f = me.rhs()

    def rk4(x: np.ndarray, h: float, n: int) -> np.ndarray:
        dt = h / n
        for _ in range(n):
            k1 = f(0, x)
            k2 = f(0, x + 0.5 * dt * k1)
            k3 = f(0, x + 0.5 * dt * k2)
            k4 = f(0, x + dt * k3)
            x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        return x

    x0 = me.states()
    names = state_names(me.n_states // 2)
    for max_step, n in [(0.05, 1), (0.01, 1), (0.004, 3), (0.0025, 4), (0.0024, 5)]:
        slave = open_instances(fmu)
        slave.start({"u[1]": 2.0, "max_internal_step": max_step})
        assert slave.do_step(0.0, 0.01) == fmi2OK
        np.testing.assert_allclose(slave.get(names), rk4(x0, 0.01, n), rtol=1e-13, atol=1e-13)


def test_rk4_error_falls_sixteenfold_per_halved_step(fmu, open_instances) -> None:
    me = open_instances(fmu, fmi2ModelExchange)
    me.start()
    names = state_names(me.n_states // 2)
    fine = solve_ivp(me.rhs(), (0.0, 0.5), me.states(), method="DOP853", rtol=1e-13, atol=1e-14)
    errors = []
    for max_step in (0.005, 0.0025, 0.00125):
        slave = open_instances(fmu)
        slave.start({"max_internal_step": max_step})
        final = run_cs(slave, np.linspace(0.0, 0.5, 11), names)[-1]
        errors.append(np.max(np.abs(final - fine.y[:, -1])))
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    # RK4: error ~ h^4, so 16 per halving.  Measured: two links 17.2, 16.7;
    # three links 18.2, 17.2 (still approaching 16 from above)
    assert np.all((ratios > 14.0) & (ratios < 20.0)), ratios
    assert errors[-1] < 1e-7


def test_energy_is_conserved_over_ten_seconds(fmu, open_instances) -> None:
    slave = open_instances(fmu)
    slave.start()  # u = 0, b = 0; default max_internal_step = 0.2 ms
    times = np.linspace(0.0, 10.0, 10_001)  # 1 ms communication steps: 5 substeps each
    recorded = run_cs(slave, times, ["energy", "q[2]"])
    energy = recorded[:, 0]
    drift = np.max(np.abs(energy - energy[0])) / abs(energy[0])
    # measured: 4.0e-11 (two links), 5.1e-10 (three links)
    assert drift < 5e-9
    assert np.ptp(recorded[:, 1]) > 1.0  # the arm really moved


def test_forced_cs_run_equals_scipy_integration_of_model_exchange(fmu, open_instances) -> None:
    n = len(fmu[2].derivatives) // 2
    u = dict(zip([f"u[{i}]" for i in range(1, n + 1)], [3.0, -2.0, 1.0], strict=False))
    params = u | {"b[1]": 0.2, f"b[{n}]": 0.1, "kappa[1,2]": 0.3, "kappa[2,1]": -0.2}
    me = open_instances(fmu, fmi2ModelExchange)
    me.start(params)
    times = np.linspace(0.0, 2.0, 201)
    sol = solve_ivp(
        me.rhs(), (0.0, 2.0), me.states(), method="DOP853", rtol=1e-12, atol=1e-12, t_eval=times
    )
    slave = open_instances(fmu)
    slave.start(params)
    recorded = run_cs(slave, times, state_names(n))
    # measured: 8e-11 (two links), 4.7e-10 (three links); states span 5..47
    np.testing.assert_allclose(recorded, sol.y.T, rtol=0, atol=1e-8)
    np.testing.assert_allclose(slave.get(list(u)), list(u.values()))


# ------------------------------------------------------- calling sequence


def test_do_step_before_initialization_is_an_error(slave: Instance) -> None:
    assert slave.instantiate() is not None
    assert slave.do_step(0.0, 1e-3) == fmi2Error
    assert any("fmi2DoStep: illegal call in instantiated" in m for m in slave.errors())
    assert slave.status("fmi2Reset") == fmi2OK
    assert slave.status("fmi2EnterInitializationMode") == fmi2OK
    assert slave.do_step(0.0, 1e-3) == fmi2Error
    assert any("illegal call in initialization mode" in m for m in slave.errors())


def test_do_step_checks_time_and_step_size(slave: Instance) -> None:
    slave.start()
    assert slave.do_step(0.0, 0.0) == fmi2Error
    assert any("communicationStepSize must be positive" in m for m in slave.errors())
    slave.close()
    slave.start()
    assert slave.do_step(0.0, 1e-3) == fmi2OK
    assert slave.do_step(1e-3 + 1e-15, 1e-3) == fmi2OK  # rounding in t is tolerated
    assert slave.do_step(0.5, 1e-3) == fmi2Error
    assert any("currentCommunicationPoint 0.5 is not the FMU's time" in m for m in slave.errors())
    assert slave.do_step(2e-3, 1e-3) == fmi2Error  # error state: no more steps
    assert any("illegal call in error state" in m for m in slave.errors())


def test_step_sequence_status_and_termination(slave: Instance) -> None:
    slave.start()
    value = c_double()
    t = 0.0
    for h in (1e-3, 2.5e-3, 0.01):  # variable communication steps
        assert slave.do_step(t, h) == fmi2OK
        t += h
        assert slave.status("fmi2GetRealStatus", fmi2LastSuccessfulTime, value) == fmi2OK
        assert value.value == t
    assert slave.fmu.getBooleanStatus(fmi2Terminated) is False
    status = c_int()
    assert slave.status("fmi2GetStatus", fmi2DoStepStatus, status) == fmi2Discard
    assert any("never returns fmi2Pending" in m for m in slave.discards())
    assert slave.status("fmi2CancelStep") == fmi2Error  # only legal in stepInProgress
    assert any("fmi2CancelStep: illegal call in step complete" in m for m in slave.errors())
    assert slave.status("fmi2Reset") == fmi2OK
    slave.fmu.enterInitializationMode()
    slave.fmu.exitInitializationMode()
    assert slave.do_step(0.0, 1e-3) == fmi2OK
    assert slave.status("fmi2Terminate") == fmi2OK
    assert slave.do_step(1e-3, 1e-3) == fmi2Error
    assert slave.get(["q[1]"])[0] != 0.0  # getters still work when terminated


def test_inputs_but_not_parameters_can_be_set_between_steps(slave: Instance) -> None:
    slave.start()
    assert slave.do_step(0.0, 1e-3) == fmi2OK
    slave.set({"u[1]": 2.0})
    assert slave.get(["tau[1]"])[0] == 2.0
    vr = slave.vr["max_internal_step"]
    assert slave.status("fmi2SetReal", vr_array(vr), 1, (c_double * 1)(1e-3)) == fmi2Error
    assert any('"max_internal_step"' in m and "step complete" in m for m in slave.errors())


@pytest.mark.parametrize("value", [0.0, -1e-3, float("nan")])
def test_nonpositive_max_internal_step_is_rejected(slave: Instance, value: float) -> None:
    assert slave.instantiate() is not None
    slave.set({"max_internal_step": value})
    slave.fmu.enterInitializationMode()
    assert slave.status("fmi2ExitInitializationMode") == fmi2Error
    assert any("max_internal_step must be positive" in m for m in slave.errors())


def test_input_and_output_derivatives_are_rejected_as_declared(slave: Instance) -> None:
    slave.start()
    one, order, values = vr_array(0), (c_int * 1)(1), (c_double * 1)(1.0)
    assert slave.status("fmi2SetRealInputDerivatives", None, 0, None, None) == fmi2OK
    assert slave.status("fmi2GetRealOutputDerivatives", None, 0, None, None) == fmi2OK
    assert slave.status("fmi2SetRealInputDerivatives", one, 1, order, values) == fmi2Error
    assert any('canInterpolateInputs="false"' in m for m in slave.errors())
    assert slave.status("fmi2GetRealOutputDerivatives", one, 1, order, values) == fmi2Error
    assert any('maxOutputDerivativeOrder="0"' in m for m in slave.errors())


def test_functions_of_the_other_interface_are_errors(fmu, open_instances) -> None:
    slave = open_instances(fmu)
    slave.start()
    n = slave.n_states
    get_derivatives = slave.raw("fmi2GetDerivatives", POINTER(c_double), c_size_t)
    assert get_derivatives((c_double * n)(), n) == fmi2Error
    assert any(
        "fmi2GetDerivatives: a Model Exchange function, but this is a Co-Simulation instance" in m
        for m in slave.errors()
    )
    me = open_instances(fmu, fmi2ModelExchange)
    me.start()
    do_step = me.raw("fmi2DoStep", c_double, c_double, c_int)
    assert do_step(0.0, 1e-3, 1) == fmi2Error
    assert any(
        "a Co-Simulation function, but this is a Model Exchange instance" in m for m in me.errors()
    )


def test_failed_evaluation_discards_the_step_and_keeps_the_start_state(slave: Instance) -> None:
    slave.start()
    names = state_names(slave.n_states // 2)
    assert slave.do_step(0.0, 0.01) == fmi2OK
    before = slave.get(names)
    slave.set({"u[1]": float("nan")})
    assert slave.do_step(0.01, 0.01) == fmi2Discard
    assert any("step from t = 0.01 discarded" in m and "not finite" in m for m in slave.discards())
    assert slave.fmu.getBooleanStatus(fmi2Terminated) is True
    assert slave.fmu.getRealStatus(fmi2LastSuccessfulTime) == 0.01
    np.testing.assert_array_equal(slave.get(names), before)
    assert slave.do_step(0.01, 0.01) == fmi2Error  # step failed: only terminate or reset
    assert slave.status("fmi2Reset") == fmi2OK


def test_simulate_fmu_stops_at_last_successful_time_when_mass_matrix_degenerates(
    plant_fmu_path: Path,
) -> None:
    # With I2 this small, M(q) is positive definite only for |cos q2| < 0.57:
    # spinning link 2 from q2 = -pi/2 leaves that region within ~0.05 s.
    result = fmpy.simulate_fmu(
        str(plant_fmu_path),
        fmi_type="CoSimulation",
        stop_time=1.0,
        output_interval=0.01,
        start_values={"I2": 0.05, "qd0[2]": 20.0},
        output=["q[2]"],
    )
    assert 0.0 < result["time"][-1] < 0.1
    assert np.all(np.abs(np.cos(result["q[2]"])) < 0.6)
