"""docs/scenario-format.md and the scenario schema list the same keys (issue 15), and the
schema's descriptions are the doc's meanings (issue 23, tools/schema_descriptions.py).

The schema is walked recursively (properties, items, $ref, anyOf/oneOf/allOf,
if/then/else), so a key added to it anywhere fails this test until the format
doc has a table row for it, with a default and a unit.
"""

import json
from pathlib import Path

from helpers import load_tool

from fmu_ctrl.scenario.scenario import scenario_schema

ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "scenario-format.md"

tool = load_tool("schema_descriptions")
doc_rows = tool.doc_rows


def schema_keys(node: dict, root: dict) -> set[str]:
    return {path for path, _ in tool.property_nodes(node, root)}


def test_every_schema_key_is_documented_with_default_and_unit():
    documented = doc_rows(DOC.read_text("utf-8"))
    missing = sorted(schema_keys(scenario_schema(), scenario_schema()) - set(documented))
    assert not missing, f"in the schema, not in docs/scenario-format.md: {missing}"
    for key, row in documented.items():
        assert row.get("default"), f"{key}: no default in docs/scenario-format.md"
        assert row.get("unit"), f"{key}: no unit in docs/scenario-format.md ('–' for none)"


def test_every_documented_key_is_in_the_schema():
    documented = set(doc_rows(DOC.read_text("utf-8")))
    unknown = sorted(documented - schema_keys(scenario_schema(), scenario_schema()))
    assert not unknown, f"documented, but the schema refuses them: {unknown}"


def test_the_walk_finds_nested_and_referenced_keys():
    """The walker itself: $ref'd list entries, nested objects and combinators are reached."""
    keys = schema_keys(scenario_schema(), scenario_schema())
    for key in ("plant.positions[].scale", "reference.joints[].phase",
                "simulation.limits.max_wall_time", "plant.velocity_estimator.cutoff_hz",
                "output.figure_format", "simulation.period"):  # fmt: skip
        assert key in keys
    toy = {"properties": {"a": {"anyOf": [{"$ref": "#/$defs/b"}]}}, "$defs": {"b": {
        "type": "array", "items": {"properties": {"c": {}}}}}}  # fmt: skip
    assert schema_keys(toy, toy) == {"a", "a[].c"}


def test_every_schema_property_has_the_doc_meaning_as_its_description():
    rows = doc_rows(DOC.read_text("utf-8"))
    schema = scenario_schema()
    for path, node in tool.property_nodes(schema, schema):
        assert node.get("description") == tool.plain(rows[path]["meaning"]), path
    assert tool.check() == []


def edited_doc(tmp_path, old: str, new: str) -> Path:
    """A copy of the format page with one table cell changed."""
    text = DOC.read_text("utf-8")
    assert old in text
    doc = tmp_path / "format.md"
    doc.write_text(text.replace(old, new), "utf-8")
    return doc


def test_a_changed_meaning_is_caught_and_written(tmp_path):
    old = "| Linking parameter γ: k_p = 2γ k_Δ, k_i = γ² k_Δ. |"
    doc = edited_doc(tmp_path, old, "| Linking parameter γ, \\| `new` \\|. |")
    schema = tmp_path / "schema.json"
    schema.write_text(json.dumps(scenario_schema()), "utf-8")
    assert tool.check(schema, doc) == ["controller.gamma: description differs from "
                                       "docs/scenario-format.md"]  # fmt: skip
    assert tool.main(["--schema", str(schema), "--doc", str(doc), "--write"]) == 0
    written = json.loads(schema.read_text("utf-8"))
    gamma = written["properties"]["controller"]["properties"]["gamma"]
    assert gamma["description"] == "Linking parameter γ, | new |."
    assert tool.check(schema, doc) == []


def test_a_key_without_a_meaning_is_a_problem(tmp_path):
    row = "| `phase` | 0 | rad | Its phase at t = 0. |"
    doc = edited_doc(tmp_path, row, "| `phase` | 0 | rad | |")
    problems = tool.check(doc_path=doc)
    assert problems == ["reference.joints[].phase: no meaning in docs/scenario-format.md"]
