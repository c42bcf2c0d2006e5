"""The equations of every built-in arm FMU against models written independently of the C code.

The oracles are in ``arm_models.py``: the two-link closed form and a
Lagrangian model of the planar n-link arm (docs/theory.md §3).  Every test
over ``builtin_arm`` runs for each built-in arm; model exchange
throughout (fmpy's ``simulate_fmu`` would pick co-simulation, so the runs
here pass ``fmi_type``).
"""

from __future__ import annotations

import dataclasses

import fmpy
import numpy as np
import pytest
from fmpy.fmi2 import fmi2Error
from helpers.arm_models import (
    Lagrangian,
    closed_form_two_link,
    default_parameters,
    friction_torque,
    links,
    random_parameters,
    random_point,
    set_point,
    state_names,
    torques,
)
from helpers.fmu_instance import Instance
from helpers.fmus import ExtractedFMU, extract_fmu

from fmu_ctrl.builtin import build
from fmu_ctrl.builtin.arm_catalogue import JOINT_SOURCES, arm_model

RNG_SEED = 20240612


@pytest.fixture
def arm(builtin_arm: ExtractedFMU, instances) -> Instance:
    return instances(builtin_arm)


@pytest.fixture(scope="module")
def generic_two_link(tmp_path_factory: pytest.TempPathFactory) -> ExtractedFMU:
    """nlink_arm.c built with N_LINKS = 2 and the TwoLinkArm defaults (test-only model)."""
    arm = dataclasses.replace(
        arm_model("TwoLinkArm"),
        identifier="GenericTwoLinkArm",
        guid="{0b5f3c2e-6a1d-4c8e-9f7b-2d4e6a8c0f13}",
        equations=("nlink_arm.c", *JOINT_SOURCES),
    )
    folder = tmp_path_factory.mktemp("generic")
    return extract_fmu(build._build(arm, folder / "GenericTwoLinkArm.fmu"), folder / "x")


def joints_of(arm: Instance) -> int:
    return arm.n_states // 2


# ---------------------------------------------------------- the equations


def test_two_link_derivatives_torque_energy_match_the_closed_form(two_link_arm, instances) -> None:
    arm = instances(two_link_arm)
    rng = np.random.default_rng(RNG_SEED)
    p = random_parameters(rng, 2)
    arm.start(p)
    for _ in range(20):
        x, u = random_point(rng, 2)
        set_point(arm, x, u)
        dx, tau, energy = closed_form_two_link(p, x, u)
        np.testing.assert_allclose(arm.derivatives(), dx, rtol=1e-12, atol=1e-12 * np.abs(dx).max())
        np.testing.assert_allclose(arm.get(torques(2)), tau, rtol=1e-12, atol=1e-13)
        np.testing.assert_allclose(arm.get(["energy"])[0], energy, rtol=1e-12)
        np.testing.assert_array_equal(arm.get(state_names(2)), x)


def test_derivatives_torque_energy_match_lagrangian(arm: Instance) -> None:
    """For the TwoLinkArm this is also the oracle's own check against the closed form."""
    n = joints_of(arm)
    rng = np.random.default_rng(RNG_SEED + 1)
    for _ in range(4):
        p = random_parameters(rng, n)
        model = Lagrangian(p, n)
        arm.close()
        arm.start(p)
        for _ in range(5):
            x, u = random_point(rng, n)
            set_point(arm, x, u)
            dx, tau, energy = model(x, u)
            np.testing.assert_allclose(
                arm.derivatives(), dx, rtol=1e-7, atol=1e-7 * np.abs(dx).max()
            )
            np.testing.assert_allclose(arm.get(torques(n)), tau, rtol=1e-12, atol=1e-12)
            np.testing.assert_allclose(arm.get(["energy"])[0], energy, rtol=1e-10)


def test_generic_equations_at_two_links_reproduce_the_closed_form(
    two_link_arm, generic_two_link, instances
) -> None:
    closed, generic = instances(two_link_arm), instances(generic_two_link)
    rng = np.random.default_rng(RNG_SEED + 2)
    names = [*torques(2), "energy"]
    for p in [default_parameters(two_link_arm.md)] + [random_parameters(rng, 2) for _ in range(3)]:
        for arm in (closed, generic):
            arm.close()
            arm.start(p)
        for _ in range(10):
            x, u = random_point(rng, 2)
            set_point(closed, x, u)
            set_point(generic, x, u)
            expected = closed.derivatives()
            np.testing.assert_allclose(
                generic.derivatives(), expected, rtol=1e-12, atol=1e-12 * np.abs(expected).max()
            )
            np.testing.assert_allclose(
                generic.get(names), closed.get(names), rtol=1e-13, atol=1e-13
            )


def test_mass_matrix_is_symmetric_positive_definite_and_matches_lagrangian(arm: Instance) -> None:
    n = joints_of(arm)
    rng = np.random.default_rng(RNG_SEED + 3)
    p = {k: v for k, v in random_parameters(rng, n).items() if not k.startswith("kappa")}
    arm.start(p)  # kappa = I, so d(qdd)/du = M(q)^-1 exactly (qdd is affine in u)
    identity = {f"kappa[{i},{j}]": float(i == j) for i in links(n) for j in links(n)}
    model = Lagrangian(p | identity, n)
    for _ in range(10):
        x, _ = random_point(rng, n)
        columns = []
        for k in range(n):
            qdd = []
            for sign in (1.0, -1.0):
                set_point(arm, x, sign * np.eye(n)[k])
                qdd.append(arm.derivatives()[n:])
            columns.append((qdd[0] - qdd[1]) / 2.0)
        m_inv = np.column_stack(columns)
        np.testing.assert_allclose(m_inv, m_inv.T, rtol=1e-9, atol=1e-12)
        assert np.all(np.linalg.eigvalsh(0.5 * (m_inv + m_inv.T)) > 0.0)
        np.testing.assert_allclose(
            np.linalg.inv(m_inv), model.mass_matrix(x[:n]), rtol=1e-9, atol=1e-9
        )


def test_energy_rate_equals_input_power_minus_friction_loss(arm: Instance) -> None:
    n = joints_of(arm)
    rng = np.random.default_rng(RNG_SEED + 4)
    p = random_parameters(rng, n)
    arm.start(p)
    for _ in range(5):
        x, u = random_point(rng, n)
        set_point(arm, x, u)
        f, step = arm.derivatives(), 1e-6
        arm.set_states(x + step * f)
        e_plus = arm.get(["energy"])[0]
        arm.set_states(x - step * f)
        e_minus = arm.get(["energy"])[0]
        arm.set_states(x)
        power = x[n:] @ (arm.get(torques(n)) - friction_torque(p, x[n:]))
        assert (e_plus - e_minus) / (2 * step) == pytest.approx(power, rel=1e-6, abs=1e-6)


def test_states_and_derivatives_follow_model_structure_order(arm: Instance) -> None:
    n = joints_of(arm)
    initial = [0.1 * k for k in range(1, 2 * n + 1)]
    names = [f"q0[{i}]" for i in links(n)] + [f"qd0[{i}]" for i in links(n)]
    arm.start(dict(zip(names, initial, strict=True)))
    np.testing.assert_array_equal(arm.states(), initial)
    derivative_names = [d.variable.name for d in arm.md.derivatives]
    np.testing.assert_array_equal(arm.derivatives(), arm.get(derivative_names))


def test_singular_mass_matrix_is_reported(arm: Instance) -> None:
    n = joints_of(arm)
    assert arm.instantiate() is not None
    arm.set({f"I{n}": 0.0})  # the last link without inertia about its joint: M_nn = 0
    arm.fmu.enterInitializationMode()
    assert arm.status("fmi2ExitInitializationMode") == fmi2Error
    assert any("not positive definite" in m for m in arm.errors())


# ------------------------------------------------------------ simulation


def test_energy_is_conserved_without_input_and_friction(builtin_arm: ExtractedFMU) -> None:
    last = f"q[{builtin_arm.joints}]"
    result = fmpy.simulate_fmu(
        str(builtin_arm.path),
        fmi_type="ModelExchange",
        stop_time=10.0,
        solver="CVode",
        relative_tolerance=1e-10,
        output_interval=0.01,
        output=["energy", last],
    )
    energy = result["energy"]
    drift = np.max(np.abs(energy - energy[0])) / abs(energy[0])
    assert drift < 1e-6  # measured: 6.8e-8 (three links)
    assert np.ptp(result[last]) > 1.0  # the arm really moved: not a trivial conservation


def test_friction_dissipates_energy(builtin_arm: ExtractedFMU) -> None:
    friction = {f"b[{i}]": 0.5 - 0.2 * (i - 1) for i in links(builtin_arm.joints)}
    result = fmpy.simulate_fmu(
        str(builtin_arm.path),
        fmi_type="ModelExchange",
        stop_time=5.0,
        relative_tolerance=1e-10,
        output_interval=0.01,
        start_values=friction,
        output=["energy"],
    )
    energy = result["energy"]
    assert np.all(np.diff(energy) <= 1e-8 * abs(energy[0]))
    assert energy[-1] < energy[0] - 1.0
