"""Every script in benchmarks/ and tools/ still imports: a moved or renamed module breaks here.

The scripts are not part of the package and no other test imports most of
them, so a refactor could break one silently.  Importing runs their module-level
code (imports, constants) but not their ``main``.
"""

import importlib.util
from pathlib import Path

import pytest
from helpers import ROOT

SCRIPTS = sorted([*(ROOT / "benchmarks").glob("*.py"), *(ROOT / "tools").glob("*.py")])


@pytest.mark.parametrize("path", SCRIPTS, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_script_imports_without_running(path: Path) -> None:
    spec = importlib.util.spec_from_file_location(f"script_{path.stem}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert callable(getattr(module, "main", None)), f"{path.name} has no main()"


def test_every_script_is_found() -> None:
    assert len(SCRIPTS) >= 15
