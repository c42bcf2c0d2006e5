"""What a run writes besides the rows: summary.json's identification and figures (issue 15)."""

import json
from pathlib import Path

import pytest
from helpers import ROOT

from fmu_ctrl.cli.main import main
from fmu_ctrl.outputs.summary import FORMAT_VERSION

PAPER = ROOT / "scenarios" / "paper.json"
FIGURES = ("positions", "velocities", "tracking_error", "psi", "nn_weights", "control", "nussbaum")
MAGIC = {"png": b"\x89PNG\r\n\x1a\n", "svg": b"<?xml", "pdf": b"%PDF-"}


def run(tmp_path: Path, simulation: dict, plant: dict | None = None, output: dict | None = None):
    doc = json.loads(PAPER.read_text())
    doc["simulation"] = {"stop_time": 0.05, "output_interval": 0.01, **simulation}
    doc["plant"].update(plant or {})
    doc["output"] = {"figures": False, **(output or {})}
    path = tmp_path / "s.json"
    path.write_text(json.dumps(doc))
    out = tmp_path / "out"
    assert main(["simulate", str(path), "--out", str(out), "--quiet"]) == 0
    return json.loads((out / "summary.json").read_text()), out


def all_keys(node) -> set[str]:
    if isinstance(node, dict):
        return set(node) | {k for v in node.values() for k in all_keys(v)}
    return set()


def test_sampled_co_simulation_summary_names_what_ran_and_nothing_else(tmp_path, plant_fmu_path):
    simulation = {"mode": "sampled", "period": 0.001, "substeps": 3}
    plant = {"interface": "co_simulation"}
    summary, _ = run(tmp_path, simulation, plant)
    assert summary["format_version"] == FORMAT_VERSION
    block = summary["simulation"]
    assert block["mode"] == "sampled" and block["period"] == 0.001
    assert block["interface"] == "co_simulation"
    assert block["plant_step"] == {"method": "fmi2DoStep", "substeps": 3}
    assert block["velocity_estimator"] == {"type": "measured", "outputs": ["qd[1]", "qd[2]"]}
    assert not all_keys(block) & {"solver", "rtol", "atol", "max_step"}
    assert summary["solver_stats"]["do_step_calls"] == 3 * summary["solver_stats"]["control_steps"]


def test_sampled_model_exchange_summary_gives_its_integrator_tolerances(tmp_path, plant_fmu_path):
    simulation = {"mode": "sampled", "period": 0.001, "rtol": 1e-7, "atol": 1e-9}
    plant = {"velocity_estimator": {"type": "backward_difference"}}
    summary, _ = run(tmp_path, simulation, plant)
    block = summary["simulation"]
    assert block["interface"] == "model_exchange"  # chosen: the built-in arm offers it
    assert block["plant_step"]["rtol"] == 1e-7 and block["plant_step"]["atol"] == 1e-9
    assert "dopri5" in block["plant_step"]["method"]
    assert block["velocity_estimator"] == {"type": "backward_difference"}
    assert "solver" not in block and "substeps" not in all_keys(block)


def test_continuous_summary_gives_the_ode_solver(tmp_path, plant_fmu_path):
    summary, _ = run(tmp_path, {"solver": "BDF"})
    block = summary["simulation"]
    assert block["solver"] == {"method": "BDF", "rtol": 1e-6, "atol": 1e-8, "max_step": None}
    assert block["controller_implementation"] == "compiled"  # auto, with a C compiler here
    assert block["interface"] == "model_exchange"
    assert not {"period", "plant_step"} & set(block)
    assert set(summary["versions"]) >= {"fmu_ctrl", "python", "numpy", "scipy", "fmpy"}
    assert summary["warnings"] == []  # the paper's arm starts at a plausible pose


def test_changelog_records_the_current_format():
    assert f"## Format {FORMAT_VERSION}\n" in (ROOT / "CHANGELOG.md").read_text("utf-8")


@pytest.mark.parametrize("formats", [["png", "svg", "pdf"], "svg"])
def test_figures_are_written_in_each_requested_format(tmp_path, plant_fmu_path, formats):
    output = {"figures": True, "figure_format": formats, "dpi": 40}
    _, out = run(tmp_path, {}, output=output)
    wanted = [formats] if isinstance(formats, str) else formats
    for stem in FIGURES:
        for fmt in ("png", "svg", "pdf"):
            path = out / f"{stem}.{fmt}"
            assert path.is_file() == (fmt in wanted), path
            if fmt in wanted:
                assert path.read_bytes().startswith(MAGIC[fmt])
    if "png" in wanted:  # output.dpi: a 7 x 4 in figure at 40 dpi is 280 x 160 px
        header = (out / "control.png").read_bytes()
        assert int.from_bytes(header[16:20], "big") == 280
        assert int.from_bytes(header[20:24], "big") == 160


def scenario_with_output(tmp_path: Path, output: dict) -> Path:
    doc = json.loads(PAPER.read_text())
    doc["output"] = output
    path = tmp_path / "o.json"
    path.write_text(json.dumps(doc))
    return path


@pytest.mark.parametrize(
    ("output", "formats", "dpi"),
    [({}, ("png",), 110.0), ({"figure_format": "pdf", "dpi": 300}, ("pdf",), 300.0),
     ({"figure_format": ["svg", "png"]}, ("svg", "png"), 110.0)],
)  # fmt: skip
def test_figure_options_are_read(tmp_path, output, formats, dpi):
    from fmu_ctrl.scenario.scenario import load_scenario

    config = load_scenario(scenario_with_output(tmp_path, output)).output
    assert config.figure_formats == formats and config.dpi == dpi


@pytest.mark.parametrize(
    ("output", "expected"),
    [({"figure_format": "jpg"}, "output.figure_format: 'jpg' is not one of"),
     ({"figure_format": ["png", "png"]}, "output.figure_format: ['png', 'png'] has non-unique"),
     ({"figure_format": ["png", "gif"]}, "output.figure_format[1]: 'gif' is not one of"),
     ({"figure_format": []}, "output.figure_format: [] should be non-empty"),
     ({"dpi": 5}, "output.dpi: 5 is less than the minimum of 20")],
)  # fmt: skip
def test_bad_figure_options_name_the_field(tmp_path, output, expected):
    from fmu_ctrl.exceptions import ScenarioError
    from fmu_ctrl.scenario.scenario import load_scenario

    with pytest.raises(ScenarioError) as info:
        load_scenario(scenario_with_output(tmp_path, output))
    assert expected in str(info.value)


def test_continuous_summary_names_the_python_controller_when_asked(tmp_path, plant_fmu_path):
    summary, _ = run(tmp_path, {"controller_implementation": "python"})
    assert summary["simulation"]["controller_implementation"] == "python"
