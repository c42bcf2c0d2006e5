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


def script_module(path: Path) -> object:
    """Import the script at `path` without running its main; return the module."""
    spec = importlib.util.spec_from_file_location(f"script_{path.stem}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("path", SCRIPTS, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_script_imports_without_running(path: Path) -> None:
    module = script_module(path)
    assert callable(getattr(module, "main", None)), f"{path.name} has no main()"


def test_the_c_reference_loop_still_links_the_controllers_c(tmp_path: Path) -> None:
    """benchmarks/closed_loop_in_c.py compiles the controller's C with its own main: a C file
    the controller gained (npid_table.c once) must reach it, or the benchmark cannot run."""
    module = script_module(ROOT / "benchmarks" / "closed_loop_in_c.py")
    assert module.build_reference(tmp_path).is_file()


def test_every_script_is_found() -> None:
    assert len(SCRIPTS) >= 15
