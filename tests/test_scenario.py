import copy
import json
from pathlib import Path

import pytest

from fmu_ctrl.exceptions import ScenarioError
from fmu_ctrl.scenario import load_scenario, scenario_schema

ROOT = Path(__file__).resolve().parent.parent
PAPER = ROOT / "scenarios" / "paper.json"


def paper_document() -> dict:
    return json.loads(PAPER.read_text())


def write(tmp_path: Path, document: dict | str, name: str = "s.json") -> Path:
    path = tmp_path / name
    path.write_text(document if isinstance(document, str) else json.dumps(document))
    return path


def test_paper_scenario_loads_with_the_papers_values():
    s = load_scenario(PAPER)
    g = s.controller.gains
    assert (g.gamma, g.k_delta, g.alpha, g.adaptation_gain, g.sigma) == (0.5, 0.1, 100, 100, 0.1)
    assert s.joints == 2 and s.simulation.stop_time == 20.0
    assert s.plant.parameters["kappa[1,1]"] == 1.0 and s.plant.parameters["kappa[2,1]"] == 0.0
    assert s.plant.inputs == ("u[1]", "u[2]") and s.plant.velocities == ("qd[1]", "qd[2]")
    assert s.reference.amplitude.tolist() == [1.0, -1.0]
    assert (s.controller.rbf_nodes, s.controller.rbf_span) == (20, (-12.5, 12.5))


def test_content_hash_ignores_formatting_but_not_values(tmp_path):
    doc = paper_document()
    a = load_scenario(write(tmp_path, json.dumps(doc, indent=8), "a.json"))
    b = load_scenario(PAPER)
    doc["controller"]["gamma"] = 0.6
    c = load_scenario(write(tmp_path, doc, "c.json"))
    assert a.content_hash == b.content_hash != c.content_hash


def mutate(path: str, value):
    def apply(doc):
        *parents, last = path.split(".")
        node = doc
        for key in parents:
            node = node[int(key)] if key.isdigit() else node[key]
        if value is DELETE:
            del node[last]
        else:
            node[int(last) if last.isdigit() else last] = value
        return doc

    return apply


DELETE = object()

BAD = [
    ("unknown top key", mutate("colour", "red"), "colour: unknown key"),
    ("unknown nested key", mutate("controller.gama", 0.5), "controller.gama: unknown key"),
    (
        "missing key",
        mutate("controller.gamma", DELETE),
        "controller.gamma: required key is missing",
    ),
    ("gamma zero", mutate("controller.gamma", 0.0), "controller.gamma: 0.0 is less than or equal"),
    (
        "gamma negative",
        mutate("controller.gamma", -1),
        "controller.gamma: -1 is less than or equal",
    ),
    (
        "wrong type",
        mutate("controller.alpha", "100"),
        'controller.alpha: expected number, got "100"',
    ),
    (
        "bool is no number",
        mutate("simulation.rtol", True),
        "simulation.rtol: expected number, got true",
    ),
    (
        "stop time zero",
        mutate("simulation.stop_time", 0),
        "simulation.stop_time: 0 is less than or equal",
    ),
    (
        "bad solver",
        mutate("simulation.solver", "Euler"),
        "simulation.solver: 'Euler' is not one of",
    ),
    ("kappa shape", mutate("plant.kappa", [[1, 0]]), "plant.kappa: must be 2x2"),
    (
        "inputs count",
        mutate("plant.inputs", ["u[1]"]),
        "plant.inputs: has 1 names, the reference has 2",
    ),
    (
        "unknown nussbaum",
        mutate("controller.nussbaum", "sin"),
        "controller.nussbaum: unknown Nussbaum",
    ),
    (
        "interval too long",
        mutate("simulation.output_interval", 50.0),
        "simulation.output_interval: is longer",
    ),
    ("missing fmu", mutate("plant.fmu", "nowhere.fmu"), "plant.fmu: no such FMU file: nowhere.fmu"),
    (
        "joint field",
        mutate("reference.joints.1.amplitude", None),
        "reference.joints[1].amplitude: expected number",
    ),
]


@pytest.mark.parametrize(("label", "change", "expected"), BAD, ids=[b[0] for b in BAD])
def test_bad_scenarios_name_file_and_field(tmp_path, label, change, expected):
    path = write(tmp_path, change(copy.deepcopy(paper_document())))
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    message = str(info.value)
    assert message.startswith(f"{path}: ")
    assert expected in message
    assert "\n" not in message


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("{not json", "not valid JSON"),
        ("[]", "the top level must be a JSON object"),
        ('{"a": 1, "a": 2}', "duplicate key 'a'"),
        ('{"x": NaN}', "NaN is not a JSON number"),
        ('{"x": -Infinity}', "-Infinity is not a JSON number"),
    ],
)
def test_malformed_files(tmp_path, text, expected):
    with pytest.raises(ScenarioError, match=expected):
        load_scenario(write(tmp_path, text))


def test_missing_and_non_utf8_files(tmp_path):
    with pytest.raises(ScenarioError, match="no such file"):
        load_scenario(tmp_path / "absent.json")
    path = tmp_path / "latin1.json"
    path.write_bytes('{"name": "caf\xe9"}'.encode("latin-1"))
    with pytest.raises(ScenarioError, match="not UTF-8"):
        load_scenario(path)


def test_fmu_path_is_relative_to_the_scenario(tmp_path):
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "plant.fmu").write_bytes(b"x")
    doc = paper_document()
    doc["plant"]["fmu"] = "plant.fmu"
    s = load_scenario(write(tmp_path / "sub", doc))
    assert s.plant.fmu == str((tmp_path / "sub" / "plant.fmu").resolve())
    assert s.plant.torques == ()  # only the built-in plant has known torque outputs


def test_schema_is_valid_draft_2020_12():
    import jsonschema

    jsonschema.Draft202012Validator.check_schema(scenario_schema())
