"""Plain helpers of the test suite: paths, running the CLI, scenarios for tests.

Fixtures live in ``tests/conftest.py``; the helpers here are imported by name
(``from helpers import ROOT, run_cli``).  pytest puts ``tests/`` on ``sys.path``
(``pythonpath`` in pyproject.toml), so ``helpers`` is importable from every
test folder.
"""

import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import pytest

#: The repository root: the checkout under test.
ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = ROOT / "scenarios"
PAPER = SCENARIOS / "paper.json"
PLANT_DIR = ROOT / "plant_fmu"
#: The tests' data: bad scenarios, fault and vendor FMU sources, stored reference runs.
DATA = ROOT / "tests" / "data"


def load_tool(name: str) -> ModuleType:
    """Import ``tools/<name>.py`` (the tools are scripts, not a package) and return it."""
    spec = importlib.util.spec_from_file_location(name, ROOT / "tools" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def cli_env(**extra: str) -> dict[str, str]:
    """Return the environment for running this checkout's ``python -m fmu_ctrl``, plus `extra`."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT), env.get("PYTHONPATH")]))
    return env | extra


def cli_command(*args: object) -> list[str]:
    """Return the command line of ``fmu-ctrl ARGS`` run by this interpreter."""
    return [sys.executable, "-m", "fmu_ctrl", *map(str, args)]


def run_cli(
    *args: object,
    cwd: Path | None = None,
    timeout: float = 600.0,
    env: dict[str, str] | None = None,
) -> subprocess.CompletedProcess[str]:
    """Run ``fmu-ctrl ARGS`` as a user would, in a process of its own, and capture its output.

    `env` holds extra environment variables on top of :func:`cli_env`.  `timeout`
    only ends a hung process: at load average 25 a 2-second check-gains took 120 s
    of wall time, so the default is far above what any command here needs.
    """
    return subprocess.run(
        cli_command(*args),
        capture_output=True,
        text=True,
        cwd=cwd,
        env=cli_env(**(env or {})),
        timeout=timeout,
        check=False,
    )


def scenario_without_figures(path: Path, folder: Path, **simulation: object) -> Path:
    """Write the scenario at `path` into `folder` with figures off and `simulation` keys set.

    For tests that read the numbers only: the figures cost as much CPU as a
    short run, and ``tests/sim/test_simulate.py`` / ``tests/outputs/test_run_outputs.py``
    check them.
    """
    document = json.loads(path.read_text())
    document.setdefault("output", {})["figures"] = False
    document["simulation"].update(simulation)
    target = folder / path.name
    target.write_text(json.dumps(document))
    return target


def main_output(argv: list[object], capsys: "pytest.CaptureFixture[str]") -> tuple[int, str, str]:
    """Run ``fmu-ctrl ARGV`` in this process; return its status, stdout and stderr (`capsys`'s)."""
    from fmu_ctrl.cli.main import main

    status = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return status, out, err
