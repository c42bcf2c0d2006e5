"""Commands load only what they use: python-control and matplotlib on first use."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from fmu_ctrl.outputs.plots import FIGURE_STEMS

ROOT = Path(__file__).resolve().parents[2]

CHECK = """
import sys
from fmu_ctrl.cli.main import main
import fmu_ctrl.outputs.write, fmu_ctrl.analysis.scenario_design, fmu_ctrl.analysis.deployment_setup
code = main(["validate", "scenarios/paper.json"])
heavy = [m for m in ("control", "matplotlib", "scipy.signal", "scipy.stats") if m in sys.modules]
assert code == 0 and not heavy, (code, heavy)
from fmu_ctrl.analysis.gains import linked_gains
from fmu_ctrl.review.stability import gain_window  # the design review: python-control
window = gain_window((0.5, 2.0), linked_gains(0.5, 0.1))
assert "scipy.signal" in sys.modules and window.k_min > 0, window
"""

#: python-control and what it pulls in, and matplotlib, which only the figure worker loads.
NOT_IN_SIMULATE = ("control", "control.statesp", "control.xferfcn", "scipy.signal",
                   "scipy.stats", "matplotlib")  # fmt: skip

SIMULATE = """
import json, os, sys
from fmu_ctrl.cli.main import main
code = main(["simulate", sys.argv[1], "--stop-time", "0.05", "--out", sys.argv[2], "--quiet"])
summary = json.load(open(sys.argv[2] + "/summary.json"))
loaded = [m for m in {modules!r} if m in sys.modules]
assert code == 0 and not loaded, (code, loaded)
figures = [n for n in os.listdir(sys.argv[2]) if n.endswith(".png")]
assert len(figures) == {figures}, figures
assert summary["gain_window"]["K_min"] > 0, summary["gain_window"]
"""


def test_validate_and_imports_leave_control_and_matplotlib_unloaded():
    proc = subprocess.run(
        [sys.executable, "-c", CHECK], cwd=ROOT, capture_output=True, text=True, timeout=600
    )
    assert proc.returncode == 0, proc.stderr


@pytest.mark.parametrize("mode", ["continuous", "sampled", "deployed"])
def test_simulate_never_imports_python_control_nor_matplotlib(tmp_path, mode):
    # deployed.json's gain guard needs K_max(h) before the run (fmu_ctrl.analysis.deployment_setup).
    source = "deployed.json" if mode == "deployed" else "paper.json"
    doc = json.loads((ROOT / "scenarios" / source).read_text())
    if mode == "sampled":  # the summary's window then has K_max(h) too
        doc["simulation"] = {"mode": "sampled", "period": 1e-3, "stop_time": 0.05,
                             "output_interval": 0.01}  # fmt: skip
    doc["output"] = {"figures": True, "dpi": 20}  # drawn by the worker, not here
    scenario = tmp_path / "scenario.json"
    scenario.write_text(json.dumps(doc))
    script = SIMULATE.format(modules=NOT_IN_SIMULATE, figures=len(FIGURE_STEMS))
    proc = subprocess.run([sys.executable, "-c", script, str(scenario), str(tmp_path / "out")],
                          cwd=ROOT, capture_output=True, text=True, timeout=600)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
