"""Torque limit and joint friction of the built-in arms (plant_fmu/README.md, "Plant realism").

    tau_i   = clip((kappa u)_i, -tau_max_i, tau_max_i)      (tau_max_i = 0: no limit)
    tau_f,i = -(b_i qd_i + fc_i tanh(qd_i / vs_i))

Each law is checked against numpy evaluating the same formula: the FMU's
derivatives with the limit or friction on must equal its derivatives without
them at the input u' that numpy says is equivalent, u' = kappa^-1 (torque).
The rigid-body part of the equations is checked against independent models
in arm_models.py (used by test_arm_physics.py), which include the friction.
"""

from __future__ import annotations

import json
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi2 import fmi2CoSimulation, fmi2Error, fmi2ModelExchange, fmi2OK
from helpers import ROOT
from helpers.fmu_instance import Instance

from fmu_ctrl.cli.main import main

RNG_SEED = 20261216


@pytest.fixture(scope="module")
def fmu(builtin_fmu: Path, tmp_path_factory: pytest.TempPathFactory):
    """(extracted folder, model description) of each built-in arm."""
    unzipped = Path(fmpy.extract(str(builtin_fmu), str(tmp_path_factory.mktemp("realism"))))
    return unzipped, read_model_description(str(builtin_fmu))


@pytest.fixture
def open_instance(fmu):
    """Factory of started instances, freed (library unloaded) after the test."""
    made: list[Instance] = []

    def make(params: dict[str, float], kind: int = fmi2ModelExchange) -> Instance:
        made.append(Instance(*fmu, kind))
        made[-1].start(params)
        return made[-1]

    yield make
    for instance in made:
        instance.close()
        instance.fmu.freeLibrary()


def n_links(md) -> int:
    return len(md.derivatives) // 2


def joint(name: str, n: int) -> list[str]:
    return [f"{name}[{i}]" for i in range(1, n + 1)]


def per_joint(name: str, values) -> dict[str, float]:
    """``{name[1]: values[0], ...}``."""
    return dict(zip(joint(name, len(values)), values, strict=True))


def random_kappa(rng: np.random.Generator, n: int) -> np.ndarray:
    """A well-conditioned control direction with mixed signs."""
    return np.eye(n) * rng.choice([-1.0, 1.0], n) * rng.uniform(0.5, 2.0, n) + rng.uniform(
        -0.2, 0.2, (n, n)
    )


def kappa_parameters(kappa: np.ndarray) -> dict[str, float]:
    n = len(kappa)
    return {f"kappa[{i + 1},{j + 1}]": kappa[i, j] for i in range(n) for j in range(n)}


def friction(b: np.ndarray, fc: np.ndarray, vs: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """The friction torque the joints lose, b qd + fc tanh(qd / vs) (numpy, independent)."""
    return b * qd + fc * np.tanh(qd / vs)


def derivatives_at(arm: Instance, x: np.ndarray, u: np.ndarray) -> np.ndarray:
    arm.set(dict(zip(joint("u", len(u)), u, strict=True)))
    arm.set_states(x)
    return arm.derivatives()


def test_defaults_are_the_paper_arm(fmu) -> None:
    _, md = fmu
    n = n_links(md)
    start = {v.name: float(v.start) for v in md.modelVariables if v.causality == "parameter"}
    assert [start[name] for name in joint("tau_max", n) + joint("fc", n)] == [0.0] * (2 * n)
    assert [start[name] for name in joint("vs", n)] == [0.01] * n
    units = {v.name: v.declaredType.name for v in md.modelVariables if v.declaredType}
    assert {units[name] for name in joint("tau_max", n) + joint("fc", n)} == {"Torque"}
    assert {units[name] for name in joint("vs", n)} == {"AngularVelocity"}


def test_with_the_defaults_limit_and_smoothing_change_nothing(open_instance, fmu) -> None:
    """fc = 0 makes vs irrelevant and tau_max = 0 is no limit: derivatives bit-identical."""
    n = n_links(fmu[1])
    rng = np.random.default_rng(RNG_SEED)
    plain = open_instance({})
    other = open_instance(
        {**dict.fromkeys(joint("vs", n), 3.0), **dict.fromkeys(joint("tau_max", n), 1e300)}
    )
    for _ in range(20):
        x = np.concatenate([rng.uniform(-np.pi, np.pi, n), rng.uniform(-3.0, 3.0, n)])
        u = rng.uniform(-50.0, 50.0, n)
        np.testing.assert_array_equal(derivatives_at(plain, x, u), derivatives_at(other, x, u))


def test_torque_limit_clips_tau_like_numpy(open_instance, fmu) -> None:
    n = n_links(fmu[1])
    rng = np.random.default_rng(RNG_SEED + 1)
    kappa = random_kappa(rng, n)
    tau_max = rng.uniform(2.0, 10.0, n)
    limited = open_instance(kappa_parameters(kappa) | per_joint("tau_max", tau_max))
    free = open_instance(kappa_parameters(kappa))
    clipped_somewhere = 0
    for _ in range(20):
        x = np.concatenate([rng.uniform(-np.pi, np.pi, n), rng.uniform(-3.0, 3.0, n)])
        u = rng.uniform(-15.0, 15.0, n)
        expected = np.clip(kappa @ u, -tau_max, tau_max)
        dx = derivatives_at(limited, x, u)
        np.testing.assert_allclose(limited.get(joint("tau", n)), expected, rtol=1e-15)
        equivalent = np.linalg.solve(kappa, expected)
        np.testing.assert_allclose(dx, derivatives_at(free, x, equivalent), rtol=1e-12, atol=1e-11)
        clipped_somewhere += int(np.any(np.abs(kappa @ u) > tau_max))
    assert clipped_somewhere >= 10  # the random points really exercise the limit


def test_friction_matches_numpy_and_opposes_motion(open_instance, fmu) -> None:
    n = n_links(fmu[1])
    rng = np.random.default_rng(RNG_SEED + 2)
    b, fc, vs = rng.uniform(0.0, 1.0, n), rng.uniform(0.5, 5.0, n), rng.uniform(0.01, 0.5, n)
    params = per_joint("b", b) | per_joint("fc", fc)
    rough = open_instance(params | per_joint("vs", vs))
    smooth = open_instance({})
    for _ in range(20):
        x = np.concatenate([rng.uniform(-np.pi, np.pi, n), rng.uniform(-1.0, 1.0, n)])
        u = rng.uniform(-20.0, 20.0, n)
        loss = friction(b, fc, vs, x[n:])
        assert np.all(loss * x[n:] >= 0.0)  # opposes each joint's motion
        np.testing.assert_allclose(
            derivatives_at(rough, x, u), derivatives_at(smooth, x, u - loss), rtol=1e-12, atol=1e-11
        )
        # tau is the actuator's torque only: friction is not part of it
        np.testing.assert_array_equal(rough.get(joint("tau", n)), u)


def test_friction_power_is_the_energy_lost(open_instance, fmu) -> None:
    """dE/dt = qd . tau - qd . (b qd + fc tanh(qd / vs)), with E the FMU's energy output."""
    n = n_links(fmu[1])
    rng = np.random.default_rng(RNG_SEED + 3)
    b, fc, vs = rng.uniform(0.0, 1.0, n), rng.uniform(0.5, 5.0, n), rng.uniform(0.05, 0.5, n)
    arm = open_instance(per_joint("b", b) | per_joint("fc", fc) | per_joint("vs", vs))
    for _ in range(5):
        x = np.concatenate([rng.uniform(-np.pi, np.pi, n), rng.uniform(-2.0, 2.0, n)])
        f = derivatives_at(arm, x, rng.uniform(-10.0, 10.0, n))
        tau = arm.get(joint("tau", n))
        step = 1e-6
        arm.set_states(x + step * f)
        e_plus = arm.get(["energy"])[0]
        arm.set_states(x - step * f)
        e_minus = arm.get(["energy"])[0]
        lost = x[n:] @ friction(b, fc, vs, x[n:])
        assert lost > 0.0
        rate = (e_plus - e_minus) / (2 * step)
        assert rate == pytest.approx(x[n:] @ tau - lost, rel=1e-6, abs=1e-6)


def test_coulomb_friction_dissipates_energy_in_co_simulation(open_instance, fmu) -> None:
    """Unforced arm, Coulomb friction only: E falls every step, by the friction work."""
    n = n_links(fmu[1])
    fc = np.full(n, 2.0)
    arm = open_instance(per_joint("fc", fc) | {"qd0[1]": 2.0}, fmi2CoSimulation)
    names = [*joint("qd", n), "energy"]
    h, rows = 1e-3, [arm.get(names)]
    for k in range(2000):
        assert arm.do_step(k * h, h) == fmi2OK
        rows.append(arm.get(names))
    table = np.array(rows)
    qd, energy = table[:, :n], table[:, -1]
    assert np.all(np.diff(energy) < 0.0)
    power = np.sum(qd * fc * np.tanh(qd / 0.01), axis=1)
    work = np.sum(0.5 * (power[1:] + power[:-1])) * h  # trapezoid on the step grid
    assert energy[0] - energy[-1] == pytest.approx(work, rel=1e-4)
    assert energy[0] - energy[-1] > 1.0


def test_torque_limit_holds_in_co_simulation(open_instance, fmu) -> None:
    n = n_links(fmu[1])
    arm = open_instance(dict.fromkeys(joint("tau_max", n), 3.0), fmi2CoSimulation)
    arm.set(dict(zip(joint("u", n), [100.0 * (-1) ** i for i in range(n)], strict=True)))
    assert arm.do_step(0.0, 1e-2) == fmi2OK
    np.testing.assert_array_equal(arm.get(joint("tau", n)), [3.0 * (-1) ** i for i in range(n)])


@pytest.mark.parametrize(
    ("name", "value", "message"),
    [
        ("vs[1]", 0.0, "vs (friction smoothing velocity) must be > 0"),
        ("fc[1]", -1.0, "fc (Coulomb friction torque) must be >= 0"),
        ("tau_max[1]", -1.0, "tau_max must be >= 0"),
        ("tau_max[1]", float("nan"), "tau_max must be >= 0"),
    ],
)
def test_bad_limit_or_friction_is_refused_at_initialization(fmu, name, value, message) -> None:
    arm = Instance(*fmu, fmi2CoSimulation)
    try:
        assert arm.instantiate() is not None
        arm.set({name: value})
        arm.fmu.setupExperiment(startTime=0.0)
        arm.fmu.enterInitializationMode()
        assert arm.status("fmi2ExitInitializationMode") == fmi2Error
        assert any(message in m for m in arm.errors())
    finally:
        arm.close()
        arm.fmu.freeLibrary()


def test_scenario_plant_parameters_set_the_torque_limit(tmp_path: Path, plant_fmu_path) -> None:
    """The scenario's plant.parameters reach the FMU: the recorded tau stays within 0.5 N m."""
    document = json.loads((ROOT / "scenarios" / "paper.json").read_text())
    document["plant"]["parameters"] |= {"tau_max[1]": 0.5, "tau_max[2]": 0.5, "fc[1]": 0.1}
    document["simulation"] = {"mode": "sampled", "period": 1e-3, "stop_time": 0.5,
                              "output_interval": 0.01}  # fmt: skip
    path = tmp_path / "limited.json"
    path.write_text(json.dumps(document))
    main(["simulate", str(path), "--out", str(tmp_path / "out"), "--quiet"])
    lines = (tmp_path / "out" / "results.csv").read_text().splitlines()
    names = [n.strip('"') for n in lines[0].split(",")]
    table = np.array([line.split(",") for line in lines[1:]], dtype=float)
    tau = table[:, [names.index(c) for c in names if c.startswith("tau")]]
    u = table[:, [names.index(c) for c in names if c.startswith("u")]]
    assert tau.shape[1] == 2 and np.max(np.abs(tau)) <= 0.5
    assert np.max(np.abs(u)) > 0.5  # the command asked for more than the actuator gives
