"""docs/architecture.md's map names every module of the package, in its subpackage's row.

The map is the one place a reader learns where a module lives and what it
holds; a module added without a line there fails here, and so does a line
left for a module that is gone.
"""

import re

from helpers import ROOT

PACKAGE = ROOT / "fmu_ctrl"
MAP_ROW = re.compile(r"^\| (`[a-z_]+/`|top level) \|")


def documented_modules() -> dict[str, set[str]]:
    """Return each map row's subpackage ("" for the top level) and the module files it names."""
    rows: dict[str, set[str]] = {}
    for line in (ROOT / "docs" / "architecture.md").read_text().splitlines():
        match = MAP_ROW.match(line)
        if match:
            where = "" if match.group(1) == "top level" else match.group(1).strip("`/")
            named = set(re.findall(r"`([a-z_0-9]+\.py)`", line)) - {"__init__.py"}
            rows.setdefault(where, set()).update(named)
    return rows


def package_modules() -> dict[str, set[str]]:
    """Return each subpackage ("" for the top level) and its module files, ``__init__`` aside."""
    modules: dict[str, set[str]] = {}
    for path in PACKAGE.rglob("*.py"):
        where = path.parent.relative_to(PACKAGE).as_posix()
        if path.name != "__init__.py":
            modules.setdefault("" if where == "." else where, set()).add(path.name)
    return modules


def test_every_module_is_on_the_map_in_its_subpackage_row() -> None:
    documented, present = documented_modules(), package_modules()
    missing = {f"{k}/{m}" for k, names in present.items() for m in names - documented.get(k, set())}
    assert not missing, f"modules missing from docs/architecture.md's map: {sorted(missing)}"


def test_the_map_names_no_module_that_is_gone() -> None:
    documented, present = documented_modules(), package_modules()
    gone = {f"{k}/{m}" for k, names in documented.items() for m in names - present.get(k, set())}
    assert not gone, f"docs/architecture.md's map names modules that do not exist: {sorted(gone)}"
