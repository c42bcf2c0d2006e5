"""Overrides (``overrides=``, ``--set``), stdin, ``$schema``, ``-o`` and ``-v`` (issue 23)."""

import io
import json
import sys
from pathlib import Path

import pytest

import fmu_ctrl
from fmu_ctrl.cli.main import main
from fmu_ctrl.outputs.write import results_csv
from fmu_ctrl.scenario.overrides import apply_overrides, parse_assignment

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "scenarios" / "paper.json"
#: Shortened and without figures, so each run is a fraction of a second.
SHORT = {"simulation.stop_time": 0.3, "output.figures": False, "output.summary": False}
CHANGES = {"controller.gamma": 1.0, "plant.parameters.q0[1]": 0.5}


def paper_document() -> dict:
    return json.loads(PAPER.read_text("utf-8"))


def edited_paper(tmp_path: Path) -> Path:
    """The paper's scenario with SHORT and CHANGES written into the file by hand."""
    document = paper_document()
    document["simulation"]["stop_time"] = 0.3
    document["output"] = {**document.get("output", {}), "figures": False, "summary": False}
    document["controller"]["gamma"] = 1.0
    document["plant"]["parameters"]["q0[1]"] = 0.5
    path = tmp_path / "paper.json"
    path.write_text(json.dumps(document), "utf-8")
    return path


def set_flags(overrides: dict) -> list[str]:
    return [f"--set={path}={json.dumps(value)}" for path, value in overrides.items()]


@pytest.fixture(scope="module")
def edited_csv(tmp_path_factory) -> bytes:
    tmp_path = tmp_path_factory.mktemp("edited")
    assert main(["simulate", str(edited_paper(tmp_path)), "-o", str(tmp_path / "out"),
                 "--quiet"]) == 0  # fmt: skip
    return (tmp_path / "out" / "results.csv").read_bytes()


def test_set_gives_the_bytes_of_the_edited_file(tmp_path, edited_csv):
    flags = set_flags(SHORT | CHANGES)
    assert main(["simulate", str(PAPER), *flags, "-o", str(tmp_path), "--quiet"]) == 0
    assert (tmp_path / "results.csv").read_bytes() == edited_csv
    unchanged = tmp_path / "unchanged"
    assert main(["simulate", str(PAPER), *set_flags(SHORT), "-o", str(unchanged), "--quiet"]) == 0
    assert (unchanged / "results.csv").read_bytes() != edited_csv  # the changes do change it


def test_api_overrides_give_the_bytes_of_the_edited_file(tmp_path, edited_csv):
    result = fmu_ctrl.simulate(PAPER, overrides=SHORT | CHANGES)
    assert results_csv(result.data) == edited_csv
    scenario = fmu_ctrl.load_scenario(str(PAPER), overrides=SHORT | CHANGES)
    assert scenario.content_hash == fmu_ctrl.load_scenario(edited_paper(tmp_path)).content_hash
    from_dict = fmu_ctrl.simulate(paper_document(), overrides=SHORT | CHANGES)
    assert results_csv(from_dict.data) == edited_csv


def test_an_override_is_checked_like_the_file(capsys):
    with pytest.raises(fmu_ctrl.ScenarioError) as info:
        fmu_ctrl.load_scenario(PAPER, overrides={"controller.gamma": 0})
    assert str(info.value) == (
        f"{PAPER}: controller.gamma: 0 is less than or equal to the minimum of 0"
    )
    assert main(["validate", str(PAPER), "--set", "controller.gamma=0"]) == 2
    assert capsys.readouterr().err == f"fmu-ctrl: error: {info.value}\n"
    assert main(["validate", str(PAPER), "--set", "controller.gammma=1"]) == 2
    assert "controller.gammma: unknown key (allowed: " in capsys.readouterr().err


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        ({"reference.joints[5].amplitude": 1.0},
         "overrides.reference.joints[5].amplitude: reference.joints[5].amplitude: no element [5]"),
        ({"controller.gamma.x": 1.0},
         "overrides.controller.gamma.x: controller.gamma.x: 'x' is not in an object"),
        ({"controller.initial_zeta": float("nan")},
         "overrides.controller.initial_zeta: not a JSON"),
        ({"plant.kappa": object()}, "overrides.plant.kappa: not a JSON value"),
    ],
)  # fmt: skip
def test_a_bad_override_names_the_file_and_the_override(overrides, message):
    with pytest.raises(fmu_ctrl.ScenarioError) as info:
        fmu_ctrl.load_scenario(PAPER, overrides=overrides)
    assert str(info.value).startswith(f"{PAPER}: {message}")


def test_overrides_create_missing_objects_and_copy_values():
    document = paper_document()
    kappa = ((1.0, 0.0), (0.0, -1.0))  # a tuple is the JSON list it stands for
    changed = apply_overrides(document, {"design.inertia_range": [0.1, 6.0], "plant.kappa": kappa},
                              "x.json", "overrides")  # fmt: skip
    assert changed["design"] == {"inertia_range": [0.1, 6.0]}
    assert changed["plant"]["kappa"] == [[1.0, 0.0], [0.0, -1.0]]
    assert "design" not in document and document == paper_document()  # the input is untouched


def test_overrides_on_a_validated_scenario_are_refused():
    scenario = fmu_ctrl.load_scenario(PAPER)
    with pytest.raises(TypeError, match="pass the path or dict"):
        fmu_ctrl.simulate(scenario, overrides={"controller.gamma": 1.0})


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("controller.gamma=1.5", ("controller.gamma", 1.5)),
        ("plant.kappa=[[-1,0],[0,-1]]", ("plant.kappa", [[-1, 0], [0, -1]])),
        ("controller.nussbaum=exp_cos", ("controller.nussbaum", "exp_cos")),
        ('name="12"', ("name", "12")),
        ("simulation.one_sample_delay=true", ("simulation.one_sample_delay", True)),
        ("plant.parameters.q0[1]=-0.5", ("plant.parameters.q0[1]", -0.5)),
        ("description=a=b", ("description", "a=b")),
    ],
)
def test_set_values_are_json_and_a_bare_word_a_string(text, expected):
    assert parse_assignment(text) == expected


@pytest.mark.parametrize(
    ("flag", "message"),
    [
        ("controller.gamma", '--set: "controller.gamma": expected path=value'),
        ("controller.gamma=[1,", "--set controller.gamma: not valid JSON: "),
        ("controller.gamma=NaN", "--set controller.gamma: NaN is not a JSON number"),
        ("controller.gamma=1e999", "--set controller.gamma: number is out of the range"),
        ('plant.parameters={"m1": 1, "m1": 2}', "--set plant.parameters: m1: duplicate key"),
    ],
)
def test_a_malformed_set_is_one_line_exit_2(capsys, flag, message):
    assert main(["validate", str(PAPER), str(PAPER), "--set", flag]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"fmu-ctrl: error: {message}") and err.count("\n") == 1, err


def with_stdin(monkeypatch, text: str) -> None:
    monkeypatch.setattr(sys, "stdin", io.TextIOWrapper(io.BytesIO(text.encode("utf-8"))))


def test_stdin_resolves_paths_against_the_working_directory(tmp_path, monkeypatch, capsys):
    assert main(["build-plant", "-o", str(tmp_path / "arm.fmu")]) == 0
    document = paper_document() | {"plant": paper_document()["plant"] | {"fmu": "arm.fmu"}}
    del document["name"]
    monkeypatch.chdir(tmp_path)
    with_stdin(monkeypatch, json.dumps(document))
    capsys.readouterr()
    assert main(["validate", "-v", "-"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("<stdin>: ok\n") and "  name        stdin\n" in out
    assert f"  plant       {tmp_path / 'arm.fmu'}, 2 joints" in out
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    with_stdin(monkeypatch, json.dumps(document))
    assert main(["validate", "-"]) == 2
    assert capsys.readouterr().err == "fmu-ctrl: error: <stdin>: plant.fmu: no such FMU file: "\
        "arm.fmu\n"  # fmt: skip


def test_simulate_reads_stdin_with_set(tmp_path, monkeypatch, edited_csv):
    with_stdin(monkeypatch, PAPER.read_text("utf-8"))
    flags = set_flags(SHORT | CHANGES)
    assert main(["simulate", "-", *flags, "-o", str(tmp_path), "--quiet"]) == 0
    assert (tmp_path / "results.csv").read_bytes() == edited_csv


def test_a_schema_key_is_accepted_and_not_content(tmp_path):
    document = paper_document()
    plain = fmu_ctrl.scenario_from_dict(document, base_dir=ROOT)
    pointed = fmu_ctrl.scenario_from_dict({"$schema": "../scenario.schema.json", **document})
    assert pointed.content_hash == plain.content_hash
    with pytest.raises(fmu_ctrl.ScenarioError, match=r"\$schema: expected string"):
        fmu_ctrl.scenario_from_dict({"$schema": 1, **document})


def test_scenario_from_dict_resolves_against_base_dir(tmp_path):
    assert main(["build-plant", "-o", str(tmp_path / "arm.fmu")]) == 0
    document = paper_document()
    document["plant"]["fmu"] = "arm.fmu"
    scenario = fmu_ctrl.scenario_from_dict(document, base_dir=tmp_path)
    assert scenario.plant.fmu == str(tmp_path / "arm.fmu")
    assert scenario.source == "<dict>"
    with pytest.raises(fmu_ctrl.ScenarioError, match="^<dict>: plant.fmu: no such FMU file"):
        fmu_ctrl.scenario_from_dict(document)
    del document["name"]
    assert fmu_ctrl.scenario_from_dict(document, base_dir=tmp_path).name == "scenario"


def test_verbose_simulate_says_what_ran_and_every_file(tmp_path, capsys):
    assert main(["simulate", str(PAPER), *set_flags(SHORT), "-o", str(tmp_path), "-v"]) == 0
    out = capsys.readouterr().out
    assert "set         simulation.stop_time=0.3, output.figures=false" in out
    assert 'ran         mode="continuous", interface="model_exchange", stop_time=0.3' in out
    assert f"wrote       {tmp_path / 'results.csv'}\n" in out
    with pytest.raises(SystemExit):
        main(["simulate", str(PAPER), "-v", "--quiet"])
    assert "not allowed with argument" in capsys.readouterr().err


def test_to_pandas_equals_results_csv():
    pandas = pytest.importorskip("pandas")
    result = fmu_ctrl.simulate(PAPER, overrides=SHORT)
    frame = result.to_pandas()
    read = pandas.read_csv(io.BytesIO(results_csv(result.data)))
    pandas.testing.assert_frame_equal(frame, read, check_exact=True)
    assert frame.attrs["status"] == "ok" and list(frame.columns)[:2] == ["time", "q_d[1]"]


def test_to_pandas_without_pandas_says_how_to_get_it(monkeypatch):
    result = fmu_ctrl.simulate(PAPER, overrides={**SHORT, "simulation.stop_time": 0.02})
    monkeypatch.setitem(sys.modules, "pandas", None)
    with pytest.raises(ImportError, match="needs pandas.*pip install pandas"):
        result.to_pandas()
