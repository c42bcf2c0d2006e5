"""The loop other FMI importers run: the paper's arm with a scaled mapping, sampled with the
one-sample delay, and the controller FMU whose defaults differ from the scenario's.

The scales (q and qd read at twice the plant's value, u sent at half) and gamma 0.7 differ
from what an FMU exported from the paper scenario starts with (scales 1, gamma 0.5): an
importer that ignored the exported parameters would run another loop.
"""

import json
import zipfile
from pathlib import Path

import numpy as np

from fmu_ctrl.cli.main import main
from fmu_ctrl.export.controller_fmu import export_controller
from fmu_ctrl.scenario.scenario import load_scenario
from helpers import ROOT

PERIOD = 1e-4
STOP = 1.0
EVERY = 100  # output_interval = 100 periods
SCALES = {"positions": 2.0, "velocities": 2.0, "inputs": 0.5}
GAMMA = 0.7


def loop_scenario(folder: Path, name: str, *, scaled: bool = True, delay: bool = True,
                  q0: tuple[float, float] | None = None) -> Path:  # fmt: skip
    """Write the paper scenario sampled at PERIOD for STOP s; `scaled`: SCALES and GAMMA."""
    doc = json.loads((ROOT / "scenarios" / "paper.json").read_text())
    plant = doc["plant"]
    plant["interface"] = "co_simulation"
    if scaled:
        for key, base in (("positions", "q"), ("velocities", "qd"), ("inputs", "u")):
            plant[key] = [{"name": f"{base}[{i}]", "scale": SCALES[key]} for i in (1, 2)]
        doc["controller"]["gamma"] = GAMMA
    if q0 is not None:
        plant["parameters"] |= {"q0[1]": q0[0], "q0[2]": q0[1]}
    doc["simulation"] = {"mode": "sampled", "period": PERIOD, "stop_time": STOP,
                         "output_interval": EVERY * PERIOD, "one_sample_delay": delay}  # fmt: skip
    doc["output"] = {"figures": False}
    path = folder / f"{name}.json"
    path.write_text(json.dumps(doc))
    return path


def simulated_plant_q(folder: Path, scenario: Path) -> np.ndarray:
    """q of ``fmu-ctrl simulate`` at every output row, in the plant's units (q / its scale)."""
    out = folder / f"out-{scenario.stem}"
    assert main(["simulate", str(scenario), "--out", str(out), "--quiet"]) == 0
    lines = (out / "results.csv").read_text().splitlines()
    names = [n.strip('"') for n in lines[0].split(",")]
    table = np.array([line.split(",") for line in lines[1:]], dtype=float)
    scale = {p.name: p.scale for p in load_scenario(scenario).plant.positions}
    return np.column_stack([table[:, names.index(f"q[{i}]")] / scale[f"q[{i}]"] for i in (1, 2)])


def with_default_controller(ssp: Path, folder: Path) -> Path:
    """Return a copy of `ssp` whose controller FMU is exported from the unscaled paper loop."""
    default = load_scenario(loop_scenario(folder, "default-loop", scaled=False))
    fmu = export_controller(default, folder / "NussbaumPID-default.fmu")
    out = folder / f"{ssp.stem}-default-fmu.ssp"
    with zipfile.ZipFile(ssp) as original, zipfile.ZipFile(out, "w") as copy:
        for info in original.infolist():
            data = fmu.read_bytes() if info.filename == "resources/NussbaumPID.fmu" else None
            copy.writestr(info, data if data is not None else original.read(info))
    return out
