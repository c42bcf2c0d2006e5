import copy
import json
from pathlib import Path

import pytest
from helpers import PAPER

from fmu_ctrl.exceptions import ScenarioError
from fmu_ctrl.scenario.scenario import load_scenario, scenario_schema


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
    assert [sig.name for sig in s.plant.inputs] == ["u[1]", "u[2]"]
    assert [sig.name for sig in s.plant.velocities] == ["qd[1]", "qd[2]"]
    assert s.plant.builtin_model == "TwoLinkArm" and s.plant.interface is None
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
    (
        "signal not a name",
        mutate("plant.inputs", ["u[1]", 5]),
        'plant.inputs[1]: expected a variable name or {"name"',
    ),
    (
        "signal scale type",
        mutate("plant.positions", ["q[1]", {"name": "q[2]", "scale": "deg"}]),
        'plant.positions[1].scale: expected number, got "deg"',
    ),
    (
        "signal unknown key",
        mutate("plant.positions", ["q[1]", {"name": "q[2]", "unit": "deg"}]),
        "plant.positions[1].unit: unknown key",
    ),
    (
        "cs needs sampled",
        mutate("plant.interface", "co_simulation"),
        'plant.interface: co_simulation needs simulation.mode "sampled"',
    ),
    (
        "sampled needs period",
        mutate("simulation.mode", "sampled"),
        "simulation.period: required key is missing",
    ),
    (
        "period only sampled",
        mutate("simulation.period", 0.001),
        "simulation.period: only for sampled mode",
    ),
    (
        "estimator and velocities",
        lambda d: mutate(
            "plant.velocity_estimator", {"type": "filtered_derivative", "cutoff_hz": 100}
        )(mutate("plant.velocities", ["qd[1]", "qd[2]"])(d)),
        "plant.velocity_estimator: give either plant.velocities or an estimator",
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
        ('{"a": 1, "a": 2}', ": a: duplicate key"),
        ('{"b": [{"a": 1, "a": 2}]}', r": b\[0\]\.a: duplicate key"),
        ('{"x": NaN}', ": x: NaN is not a JSON number"),
        ('{"y": {"x": -Infinity}}', ": y.x: -Infinity is not a JSON number"),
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


def sampled(doc: dict, **simulation) -> dict:
    doc["simulation"].update(mode="sampled", **simulation)
    return doc


def test_sampled_output_interval_must_be_a_multiple_of_the_period(tmp_path):
    doc = sampled(paper_document(), period=0.003)
    with pytest.raises(ScenarioError, match="must be a whole multiple of the period 0.003"):
        load_scenario(write(tmp_path, doc))
    s = load_scenario(write(tmp_path, sampled(paper_document(), period=0.0002, substeps=2)))
    assert (s.simulation.mode, s.simulation.period, s.simulation.substeps) == ("sampled", 2e-4, 2)
    assert isinstance(s.simulation.substeps, int)


def test_vendor_mapping_with_scales_and_estimator(tmp_path):
    (tmp_path / "arm.fmu").write_bytes(b"x")
    doc = sampled(paper_document(), period=0.001)
    doc["plant"] = {
        "fmu": "arm.fmu",
        "interface": "co_simulation",
        "inputs": [{"name": "j1.tau", "scale": -1.0}, "j2.tau"],
        "positions": [{"name": "j1.deg", "scale": 0.0174}, {"name": "j2.deg", "scale": 0.0174}],
        "velocity_estimator": {"type": "backward_difference"},
    }
    s = load_scenario(write(tmp_path, doc))
    assert s.plant.inputs[0].scale == -1.0 and s.plant.inputs[1].scale == 1.0
    assert s.plant.positions[1].name == "j2.deg" and s.plant.velocities == ()
    assert s.plant.velocity_estimator.kind == "backward_difference"
    assert s.plant.builtin_model is None and s.plant.torques == ()


def test_builtin_model_names(tmp_path):
    doc = paper_document()
    doc["plant"]["fmu"] = "builtin:ThreeLinkArm"
    assert load_scenario(write(tmp_path, doc)).plant.builtin_model == "ThreeLinkArm"
    doc["plant"]["fmu"] = "builtin:"
    with pytest.raises(ScenarioError, match="plant.fmu: name the model"):
        load_scenario(write(tmp_path, doc))


def test_schema_is_valid_draft_2020_12():
    import jsonschema

    jsonschema.Draft202012Validator.check_schema(scenario_schema())
