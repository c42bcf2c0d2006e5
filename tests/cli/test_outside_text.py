"""Outside text is escaped in every message line, and inspect proposes only finite scales.

Issue 24, cause 8: a path with a newline (``output.directory``, ``--out``,
``build-plant -o``) or an FMU's own strings printed raw could forge a line;
``inspect`` could propose ``"scale": Infinity`` from a BaseUnit factor.
"""

import json
import math

from helpers.sweep_cases import PAPER, write

from fmu_ctrl.cli.main import main
from fmu_ctrl.fmu.interface import FmuInterface, FmuUnit, FmuVariable, interface_report
from fmu_ctrl.fmu.units import ANGLE, TORQUE

FORGED = "\nfmu-ctrl: scenarios/paper.json: ok\x1b[2K"


def no_forged_line(text: str) -> None:
    assert "\x1b" not in text
    assert not any(line.startswith("fmu-ctrl: scenarios/paper.json: ok") for line in
                   text.splitlines())  # fmt: skip


def test_the_results_line_of_a_failed_run_escapes_the_directory(tmp_path, capsys):
    document = json.loads(PAPER.read_text())
    document["simulation"]["stop_time"] = 0.2
    document["simulation"]["limits"] = {"max_abs_u": 1e-9}  # diverges at once
    out = tmp_path / f"out{FORGED}"
    document["output"] = {"directory": str(out), "figures": False}
    assert main(["simulate", str(write(tmp_path / "s.json", document))]) == 1
    captured = capsys.readouterr()
    no_forged_line(captured.err + captured.out)
    assert f"are in {tmp_path}/out\\nfmu-ctrl: scenarios/paper.json: ok\\x1b[2K" in captured.err
    assert "results     " in captured.out and "out\\nfmu-ctrl" in captured.out
    assert (out / "summary.json").is_file()  # the folder itself is as the user named it


def test_the_sweeps_results_line_escapes_the_folder(tmp_path, capsys):
    axis = {"path": "controller.gamma", "values": [0.5]}
    short = {"simulation.stop_time": 0.1, "simulation.output_interval": 0.05}
    path = write(tmp_path / "s.json", {"base": str(PAPER), "set": short, "axes": [axis]})
    assert main(["sweep", str(path), "--out", str(tmp_path / f"o{FORGED}"), "--workers", "1"]) == 0
    captured = capsys.readouterr()
    no_forged_line(captured.out + captured.err)
    assert "o\\nfmu-ctrl: scenarios/paper.json: ok\\x1b[2K/ (" in captured.out


def test_wrote_lines_escape_the_path(tmp_path, capsys, monkeypatch):
    target = tmp_path / f"plant{FORGED}.fmu"
    monkeypatch.setattr("fmu_ctrl.builtin.build.build_plant", lambda path, model, *version: path)
    assert main(["build-plant", "-o", str(target)]) == 0
    out = capsys.readouterr().out
    no_forged_line(out)
    assert out.count("\n") == 1 and out.startswith("wrote ")


def test_inspect_escapes_the_fmus_strings_and_proposes_only_finite_scales():
    def real(name: str, causality: str, unit: str, start: str = "") -> FmuVariable:
        return FmuVariable(name, causality, "continuous", "Real", unit, start, f"d{FORGED}")

    variables = (
        real("tau1", "input", "zero"),  # factor 0: 1 / factor
        real("tau2", "input", "tiny"),  # 1 / 5e-324 overflows
        real("q1", "output", "nan"),
        real(f"q2{FORGED}", "output", "huge"),
        real("m1", "parameter", "", "1e999"),
    )
    units = (
        FmuUnit("zero", TORQUE, 0.0),
        FmuUnit("tiny", TORQUE, 5e-324),
        FmuUnit("nan", ANGLE, math.nan),
        FmuUnit("huge", ANGLE, math.inf),
    )
    interface = FmuInterface(f"arm{FORGED}.fmu", "2.0", f"Arm{FORGED}", f"{{g}}{FORGED}",
                             f"tool{FORGED}", True, False, variables, (f"x{FORGED}",), 0,
                             units)  # fmt: skip
    text = interface_report(interface)
    no_forged_line(text)
    assert "Infinity" not in text and "NaN" not in text
    for name in ("tau1", "tau2", "q1"):
        assert f"{name}: its unit's factor gives a scale of" in text
    block = json.loads(text[text.index("{\n") :])["plant"]
    assert block["inputs"] == ["tau1", "tau2"] and block["positions"][0] == "q1"
    assert block["parameters"] == {}
