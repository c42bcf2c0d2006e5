r"""The scenario schema's ``description``s, written from docs/scenario-format.md.

The format page is the one source of what a scenario key means: each key's
table row (``key | default | unit | meaning``).  This tool copies every row's
meaning, as plain text (backticks dropped, ``\|`` unescaped), into the
``description`` of that key's property in ``fmu_ctrl/scenario/scenario.schema.json``,
so editors that read the schema show the documented meaning.  A new key is a
schema entry (its type and range) plus a table row; then
``python tools/schema_descriptions.py --write``.  Without ``--write`` the tool
checks: it exits 1 naming each key whose description differs from its row
(``tests/scenario/test_scenario_doc.py`` runs it).
"""

import argparse
import json
import re
import sys
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
DOC = ROOT / "docs" / "scenario-format.md"
SCHEMA = ROOT / "fmu_ctrl" / "scenario" / "scenario.schema.json"
BACKTICKED = re.compile(r"`([^`]+)`")
COMBINATORS = ("anyOf", "oneOf", "allOf", "then", "else")


def doc_rows(text: str) -> dict[str, dict[str, str]]:
    """Return every documented key path with its row's cells (default, unit, meaning).

    A table whose header starts with ``key`` documents keys under the prefixes
    backticked in the heading above it (none: the top level); a row's first
    cell may name several keys (```rtol`, `atol```).
    """
    rows: dict[str, dict[str, str]] = {}
    prefixes = [""]
    header: list[str] | None = None
    for line in text.splitlines():
        if line.startswith("#"):
            prefixes = BACKTICKED.findall(line) or [""]
            header = None
            continue
        if not line.startswith("|"):
            header = None
            continue
        cells = [c.strip() for c in re.split(r"(?<!\\)\|", line.strip().strip("|"))]
        if header is None:
            header = cells
            continue
        if set(line) <= set("|-: ") or header[0] != "key":
            continue
        for key in BACKTICKED.findall(cells[0]):
            for prefix in prefixes:
                rows[f"{prefix}.{key}" if prefix else key] = dict(zip(header, cells, strict=False))
    return rows


def plain(meaning: str) -> str:
    """Return a Markdown table cell as the plain text of a schema description."""
    return meaning.replace("`", "").replace("\\|", "|").strip()


def resolve(node: dict[str, Any], root: dict[str, Any]) -> dict[str, Any]:
    """Follow a local ``$ref`` (``#/$defs/name``) to the schema it names."""
    while "$ref" in node:
        target = root
        for part in node["$ref"].removeprefix("#/").split("/"):
            target = target[part]
        node = target
    return node


def property_nodes(
    node: dict[str, Any], root: dict[str, Any], prefix: str = ""
) -> list[tuple[str, dict[str, Any]]]:
    """Return (dotted key path, property schema) for every named key the schema accepts.

    The walk of ``tests/scenario/test_scenario_doc.py``: properties, list items (``a[]``),
    ``$ref``, the combinators, and free-form names (``a.*``).
    """
    node = resolve(node, root)
    found = []
    for name, child in node.get("properties", {}).items():
        path = f"{prefix}.{name}" if prefix else name
        found.append((path, child))
        found += property_nodes(child, root, path)
    items = node.get("items")
    for item in items if isinstance(items, list) else [items] if items else []:
        found += property_nodes(item, root, f"{prefix}[]")
    for combinator in COMBINATORS:
        branches = node.get(combinator, [])
        for branch in branches if isinstance(branches, list) else [branches]:
            found += property_nodes(branch, root, prefix)
    extra = node.get("additionalProperties")
    if isinstance(extra, dict):
        found += property_nodes(extra, root, f"{prefix}.*")
    return found


def schema_keys(schema: dict[str, Any]) -> set[str]:
    """Return the dotted path of every named key the schema accepts."""
    return {path for path, _ in property_nodes(schema, schema)}


def described(schema: dict[str, Any], rows: dict[str, dict[str, str]]) -> list[str]:
    """Set each property's ``description`` (first key) from its row; return the problems.

    A property reached by several paths (a ``$defs`` entry used in four places)
    takes its text once; rows that disagree for it are a problem, as is a key
    without a row or a row without a meaning.
    """
    problems: list[str] = []
    first: dict[int, str] = {}
    for path, node in property_nodes(schema, schema):
        meaning = plain(rows.get(path, {}).get("meaning", ""))
        if not meaning:
            problems.append(f"{path}: no meaning in docs/scenario-format.md")
            continue
        if id(node) in first and node.get("description") != meaning:
            problems.append(f"{path}: its meaning differs from {first[id(node)]}'s, same schema")
            continue
        first.setdefault(id(node), path)
        rest = {k: v for k, v in node.items() if k != "description"}
        node.clear()
        node.update({"description": meaning, **rest})
    return problems


def schema_text(schema: dict[str, Any]) -> str:
    """Return the schema file's text: two-space indented JSON, UTF-8 kept."""
    return json.dumps(schema, indent=2, ensure_ascii=False) + "\n"


def differing_keys(old: dict[str, Any], new: dict[str, Any]) -> list[str]:
    """Return the key paths whose description differs between two schemas."""
    before = {p: n.get("description") for p, n in property_nodes(old, old)}
    return sorted(p for p, n in property_nodes(new, new) if before.get(p) != n["description"])


def check(schema_path: Path = SCHEMA, doc_path: Path = DOC, write: bool = False) -> list[str]:
    """Return the problems: rows missing, or descriptions that differ (``--write``: fixed)."""
    text = schema_path.read_text("utf-8")
    schema = json.loads(text)
    new = json.loads(text)
    problems = described(new, doc_rows(doc_path.read_text("utf-8")))
    if problems:
        return problems
    if write:
        schema_path.write_text(schema_text(new), "utf-8")
        return []
    stale = differing_keys(schema, new)
    return [f"{path}: description differs from docs/scenario-format.md" for path in stale]


def main(argv: list[str] | None = None) -> int:
    """Check (or with ``--write`` rewrite) the schema's descriptions; 1 on a problem."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true", help="write the descriptions")
    parser.add_argument("--schema", type=Path, default=SCHEMA)
    parser.add_argument("--doc", type=Path, default=DOC)
    args = parser.parse_args(argv)
    problems = check(args.schema, args.doc, args.write)
    for problem in problems:
        print(problem)
    if problems and not args.write:
        print("run: python tools/schema_descriptions.py --write")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
