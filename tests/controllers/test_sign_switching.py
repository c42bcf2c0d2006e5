"""The sign-switching PID: each sign found, no relapse, switching in both loops (theory §11)."""

import copy
import json
from pathlib import Path

import numpy as np
import pytest
from helpers import SCENARIOS, run_cli

import fmu_ctrl
from fmu_ctrl.controllers.nussbaum import count_sign_changes
from fmu_ctrl.controllers.sign_switching import (
    SignSwitchingPID,
    SwitchingLogic,
    first_switch_time,
)

DEPLOYED = json.loads((SCENARIOS / "unknown_direction_deployed.json").read_text())
CONTINUOUS = json.loads((SCENARIOS / "unknown_direction.json").read_text())
PAPER = json.loads((SCENARIOS / "paper.json").read_text())
PATTERNS = [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)]


def run(document: dict, folder: Path, name: str) -> fmu_ctrl.SimulationResult:
    """Run a scenario document through the library, as a notebook user would."""
    path = folder / f"{name}.json"
    document = copy.deepcopy(document)
    document["output"] = {"directory": str(folder / name), "figures": False}
    path.write_text(json.dumps(document))
    return fmu_ctrl.simulate(fmu_ctrl.load_scenario(path))


def column(result: fmu_ctrl.SimulationResult, name: str) -> np.ndarray:
    return np.asarray(result.data[name])


def with_kappa(document: dict, diagonal: tuple[float, ...], stop_time: float) -> dict:
    document = copy.deepcopy(document)
    document["plant"]["kappa"] = np.diag(diagonal).tolist()
    document["simulation"]["stop_time"] = stop_time
    return document


# ------------------------------------------------------------ the pure law


def controller() -> SignSwitchingPID:
    return SignSwitchingPID(2, 0.5, 200.0, SwitchingLogic())


def test_started_sets_the_average_to_the_first_measurement() -> None:
    c = controller()
    xi = c.started(c.initial_state().tolist(), [0.0, 0.0], [0.0, 0.0], [0.3, -0.2], [0.0, 0.0])
    assert xi[2:4] == pytest.approx([0.3**2, 0.2**2])  # Psi = 2 gamma e = e with gamma = 1/2
    assert c.switch_margins(xi, [0.0, 0.0], [0.0, 0.0], [0.3, -0.2], [0.0, 0.0])[0] < 0.0


def test_a_joint_switches_when_its_psi_outgrows_its_average() -> None:
    c = controller()
    xi = c.started(c.initial_state().tolist(), [0.0, 0.0], [0.0, 0.0], [0.3, 0.3], [0.0, 0.0])
    # Joint 1's Psi grows by 1.3 (V by 1.69 >= 1.5): it switches; joint 2's does not.
    after = c.step_switches(xi, [0.0, 0.0], [-0.09, 0.0], [0.3, 0.3], [0.0, 0.0])
    assert after[4:6] == [-1.0, 1.0]  # d
    assert after[6:8] == [1.0, 0.0]  # k
    assert after[2] == pytest.approx(0.39**2)  # the average restarts at V
    # The floor doubles with each switch: a Psi below 0.1 no longer counts for joint 1.
    small = c.started(after, [0.0, 0.0], [0.0, 0.0], [0.04, 0.3], [0.0, 0.0])
    assert c.switch_margins(small, [0.0, 0.0], [-0.05, 0.0], [0.04, 0.3], [0.0, 0.0])[0] < 0.0


def test_the_switch_time_is_bracketed_from_the_switching_side() -> None:
    t = first_switch_time(0.0, 1.0, lambda s: s - 0.3, 1e-12)
    assert 0.3 <= t < 0.3 + 1e-11


def test_with_its_signs_right_it_is_the_known_sign_pid(tmp_path: Path) -> None:
    """Sampled, no switch: the same floats as the known-sign PID with the same K (u bit for bit)."""
    document = with_kappa(DEPLOYED, (1.0, 1.0), 2.0)
    del document["controller"]["deployment"]
    switching = run(document, tmp_path, "switching")
    document["controller"] = {"type": "known_sign_pid", "gamma": 0.5, "gain": 200.0}
    known = run(document, tmp_path, "known")
    assert column(switching, "switches[1]")[-1] == column(switching, "switches[2]")[-1] == 0
    for name in ("u[1]", "u[2]", "q[1]", "q[2]"):
        assert np.array_equal(column(switching, name), column(known, name))


# ------------------------------------------------------------ the loops


@pytest.mark.parametrize("diagonal", PATTERNS, ids=lambda p: f"kappa=diag{p}")
def test_each_joints_sign_is_found_sampled_with_the_layer(
    diagonal: tuple[float, float], tmp_path: Path
) -> None:
    """1 kHz, 150 N m, the deployment layer: one switch per wrong joint, at the start, then none."""
    result = run(with_kappa(DEPLOYED, diagonal, 3.0), tmp_path, "pattern")
    assert result.status == "ok"
    t = column(result, "time")
    for i, sign in enumerate(diagonal, start=1):
        assert column(result, f"direction[{i}]")[-1] == sign
        switches = column(result, f"switches[{i}]")
        assert switches[-1] == (0 if sign > 0 else 1)
        assert np.all(switches[t > 0.2] == switches[-1])  # found within 0.2 s
    assert np.max(np.abs(column(result, "u[1]"))) <= 150.0


def test_continuous_mode_locates_the_switch_as_an_event(tmp_path: Path) -> None:
    """kappa = diag(1, -1) in continuous mode: joint 2 switches once, within milliseconds."""
    document = copy.deepcopy(CONTINUOUS)
    document["simulation"]["stop_time"] = 2.0
    result = run(document, tmp_path, "continuous")
    assert result.status == "ok"
    t = column(result, "time")
    assert column(result, "switches[1]")[-1] == 0
    switches = column(result, "switches[2]")
    assert switches[-1] == 1 and switches[0] == 0
    assert t[np.argmax(switches > 0)] <= 0.02
    assert column(result, "direction[2]")[-1] == -1
    # The wrong-sign start costs little: the peak command stays within 2x the first one.
    u = np.abs(np.column_stack([column(result, "u[1]"), column(result, "u[2]")]))
    assert u.max() <= 2.0 * u[0].max()


def test_no_relapse_where_the_papers_law_relapses(tmp_path: Path) -> None:
    """Paper scenario over 60 s: N(zeta) changes sign after 15 s; the per-joint switch does not."""
    document = copy.deepcopy(PAPER)
    document["simulation"]["stop_time"] = 60.0
    paper = run(document, tmp_path, "paper60")
    late = column(paper, "time") > 15.0
    assert count_sign_changes(column(paper, "N")[late]) >= 1
    document["controller"] = CONTINUOUS["controller"]
    switching = run(document, tmp_path, "switching60")
    assert switching.status == "ok"
    t = column(switching, "time")
    for i in (1, 2):
        switches = column(switching, f"switches[{i}]")
        assert switches[-1] == switches[t <= 15.0][-1]
        assert np.max(np.abs(column(switching, f"e[{i}]")[t >= 20.0])) < 0.1


# ------------------------------------------------------------ the scenario


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"initial_direction": [1, -1, 1]}, "controller.initial_direction"),
        ({"deployment": {"zeta_dead_zone": 0.1}}, "controller.deployment.zeta_dead_zone"),
        ({"deployment": {"discretization": "exact"}}, "controller.deployment.discretization"),
        ({"k_delta": 0.1}, "controller.k_delta"),
    ],
)
def test_keys_that_do_not_fit_are_refused_in_one_line(
    change: dict, field: str, tmp_path: Path
) -> None:
    document = copy.deepcopy(DEPLOYED)
    document["controller"].update(change)
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(document))
    proc = run_cli("validate", path)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and field in lines[0] and "Traceback" not in proc.stderr


# ------------------------------------------------------------ the review


def test_the_review_says_when_a_wrong_sign_cannot_be_seen(tmp_path: Path) -> None:
    """At 1 kHz the guard leaves K = 192 (seen); at 5 ms it leaves 38 (the check fails)."""
    assert run_cli("check-gains", SCENARIOS / "unknown_direction_deployed.json").returncode == 0
    document = copy.deepcopy(DEPLOYED)
    document["simulation"]["period"] = 0.005
    path = tmp_path / "coarse.json"
    path.write_text(json.dumps(document))
    proc = run_cli("check-gains", path)
    assert proc.returncode == 1
    assert "NOT detectable" in proc.stdout
    assert "FAIL  the sign monitor sees a wrong sign of the heaviest joint" in proc.stdout
