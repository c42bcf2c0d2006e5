"""The Python controller on the built-in arm, sample by sample: the reference the exported
controller FMUs are compared with."""

import json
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


def python_run(scenario) -> dict[str, np.ndarray]:
    """q, qd, q_d, qd_d and u of the Python controller at samples 0 .. STEPS - 1."""
    controller = build_controller(scenario)
    n = scenario.joints
    xi = controller.initial_state().tolist()
    rows: dict[str, list] = {"q": [], "qd": [], "q_d": [], "qd_d": [], "u": []}
    with open_plant(scenario.plant, n, "sampled") as plant:
        for k in range(STEPS):
            t = k * H
            measured = plant.read_outputs()
            q, qd = measured[:n], measured[n : 2 * n]
            q_ref, qd_ref = scenario.reference.evaluate_floats(t)
            u, dxi = controller.evaluate(xi, q, qd, q_ref, qd_ref)
            for key, value in zip(rows, (q, qd, q_ref, qd_ref, u), strict=True):
                rows[key].append(value)
            xi = [a + H * b for a, b in zip(xi, dxi, strict=True)]
            plant.set_inputs(u)
            plant.do_step(t, H)
    return {key: np.array(value) for key, value in rows.items()}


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
