"""The Python controller on the built-in arm, sample by sample: the reference the exported
controller FMUs and the compiled controllers (c_terms_differences) are compared with."""

import json
from collections.abc import Callable
from pathlib import Path

import numpy as np

from fmu_ctrl.fmu.plant import open_plant
from fmu_ctrl.sim.master import build_controller
from helpers import ROOT

H = 2e-4
STEPS = 500


def sampled(tmp_path: Path, base: str = "paper.json") -> Path:
    doc = json.loads((ROOT / "scenarios" / base).read_text())
    doc["plant"]["interface"] = "co_simulation"
    doc["simulation"] = {"mode": "sampled", "period": H, "stop_time": STEPS * H,
                         "output_interval": H}  # fmt: skip
    path = tmp_path / f"sampled-{base}"
    path.write_text(json.dumps(doc))
    return path


def sampled_loop(scenario, steps: int, h: float, sample: Callable) -> None:
    """Run the scenario's plant `steps` samples of period `h`; ``sample(t, q, qd)`` returns u."""
    n = scenario.joints
    with open_plant(scenario.plant, n, "sampled") as plant:
        for k in range(steps):
            t = k * h
            measured = plant.read_outputs()
            plant.set_inputs(sample(t, measured[:n], measured[n : 2 * n]))
            plant.do_step(t, h)


def python_run(scenario) -> dict[str, np.ndarray]:
    """q, qd, q_d, qd_d and u of the Python controller at samples 0 .. STEPS - 1."""
    controller = build_controller(scenario)
    xi = controller.initial_state().tolist()
    rows: dict[str, list] = {"q": [], "qd": [], "q_d": [], "qd_d": [], "u": []}

    def sample(t: float, q: list, qd: list) -> list:
        nonlocal xi
        q_ref, qd_ref = scenario.reference.evaluate_floats(t)
        u, dxi = controller.evaluate(xi, q, qd, q_ref, qd_ref)
        for key, value in zip(rows, (q, qd, q_ref, qd_ref, u), strict=True):
            rows[key].append(value)
        xi = [a + H * b for a, b in zip(xi, dxi, strict=True)]
        return u

    sampled_loop(scenario, STEPS, H, sample)
    return {key: np.array(value) for key, value in rows.items()}


def c_terms_differences(scenario, python, compiled, steps: int) -> tuple[float, float, list]:
    """Run the Python controller and its C twin side by side on the same measurements.

    The plant takes the Python command; each controller keeps its own state.

    Returns
    -------
    tuple
        The largest difference of any C term from Python's (``NPID_T_*`` order) and of the
        C state from Python's over the run, and Python's last state.
    """
    h = scenario.simulation.period
    xi = python.initial_state().tolist()
    worst = [0.0, 0.0]

    def sample(t: float, q: list, qd: list) -> list:
        nonlocal xi
        q_ref, qd_ref = scenario.reference.evaluate_floats(t)
        terms = python.terms(xi, q, qd, q_ref, qd_ref)
        compiled.q[:], compiled.qd[:] = q, qd
        assert compiled.sample(t) == 0  # OK
        expected = [*q_ref, *qd_ref, *terms.e, *terms.e_dot, *terms.psi, *terms.u, *terms.u_p,
                    *terms.u_i, *terms.u_d, terms.zeta, terms.nussbaum, terms.kappa_delta,
                    terms.effective_gain, terms.psi_hat_norm]  # fmt: skip
        c = compiled.terms[: len(expected)]
        worst[0] = max(worst[0], max(abs(a - b) for a, b in zip(c, expected, strict=True)))
        assert compiled.u[:] == c[5 * scenario.joints : 6 * scenario.joints]  # no delay
        xi = [a + h * b for a, b in zip(xi, terms.state_derivative.tolist(), strict=True)]
        worst[1] = max(worst[1], max(abs(a - b) for a, b in zip(compiled.xi[:], xi, strict=True)))
        return terms.u.tolist()

    sampled_loop(scenario, steps, h, sample)
    return worst[0], worst[1], xi


def input_signals(run: dict[str, np.ndarray], names: tuple[str, ...]) -> np.ndarray:
    n = run["q"].shape[1]
    columns = [("time", np.float64)] + [(f"{s}[{i}]", np.float64) for s in names
                                         for i in range(1, n + 1)]  # fmt: skip
    signals = np.zeros(STEPS, dtype=columns)
    signals["time"] = np.arange(STEPS) * H
    for s in names:
        key = {"q_d_external": "q_d", "qd_d_external": "qd_d"}.get(s, s)
        for i in range(n):
            signals[f"{s}[{i + 1}]"] = run[key][:, i]
    return signals


def loop_in_c_and_per_step_csv(path: Path, monkeypatch) -> tuple[str, str]:
    """Return the results.csv text of a compiled run with the loop in C, then per step."""
    from fmu_ctrl.outputs.write import results_csv
    from fmu_ctrl.scenario.scenario import load_scenario
    from fmu_ctrl.sim.master import simulate
    from fmu_ctrl.sim.sampled_compiled import PER_STEP_ENV

    chunks = simulate(load_scenario(path))
    monkeypatch.setenv(PER_STEP_ENV, "1")
    steps = simulate(load_scenario(path))
    monkeypatch.delenv(PER_STEP_ENV)
    return results_csv(chunks.data), results_csv(steps.data)


def run_ends(paths: dict[str, Path]) -> dict[str, tuple[str, str, int]]:
    """Return each scenario's (status, message, number of rows), by the key it is given."""
    from fmu_ctrl.scenario.scenario import load_scenario
    from fmu_ctrl.sim.master import simulate

    ends = {}
    for key, path in paths.items():
        result = simulate(load_scenario(path))
        ends[key] = (result.status, result.message, len(result.data))
    return ends


def python_and_auto_rows(paths: dict[str, Path], tolerance: float) -> np.ndarray:
    """Run the ``python`` and the ``auto`` scenario; check ``auto`` ran compiled, both ran to
    the end and every results column agrees to `tolerance`; return the Python run's rows."""
    from fmu_ctrl.scenario.scenario import load_scenario
    from fmu_ctrl.sim.master import simulate

    runs = {key: simulate(load_scenario(paths[key])) for key in ("python", "auto")}
    assert [runs[key].controller_implementation for key in runs] == ["python", "compiled"]
    assert runs["python"].status == runs["auto"].status == "ok"
    python, auto = runs["python"].data, runs["auto"].data
    assert python.dtype.names == auto.dtype.names and len(python) == len(auto)
    for name in python.dtype.names:
        np.testing.assert_allclose(auto[name], python[name], rtol=0, atol=tolerance, err_msg=name)
    return python
