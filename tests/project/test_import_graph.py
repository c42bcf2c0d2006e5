"""The layering of fmu_ctrl, checked by tools/import_graph.py (an AST reading, nothing imported)."""

import subprocess
import sys
from pathlib import Path

from helpers import ROOT
from helpers import load_tool as load

SCRIPT = ROOT / "tools" / "import_graph.py"


def load_tool():
    return load("import_graph")


def test_the_package_breaks_no_layering_rule():
    done = subprocess.run([sys.executable, str(SCRIPT)], capture_output=True, text=True)
    assert done.returncode == 0, done.stdout
    assert "0 rule(s) broken" in done.stdout


def write_package(root: Path, modules: dict[str, str]) -> Path:
    package = root / "fmu_ctrl"
    for name, text in modules.items():
        path = package / f"{name.replace('.', '/')}.py"
        path.parent.mkdir(parents=True, exist_ok=True)
        (path.parent / "__init__.py").touch()
        path.write_text(text)
    return package


def test_a_cycle_and_a_back_arrow_are_reported(tmp_path):
    tool = load_tool()
    package = write_package(
        tmp_path,
        {
            "controllers.nussbaum_pid": "from fmu_ctrl.controllers.rbf import RBF\n",
            "controllers.rbf": "def f():\n    from fmu_ctrl.sim import master\n",  # lazy counts
            "sim.master": "import fmu_ctrl.controllers.nussbaum_pid\n",
            "outputs.plots": "import fmpy\n",
            "typed": "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n"
            "    from fmu_ctrl.sim.master import x\n",
        },
    )
    project, external = tool.import_graph(package)
    assert project["typed"] == set()  # type-only imports never run
    problems = tool.violations(project, external)
    cycle = "controllers.nussbaum_pid -> controllers.rbf -> sim.master -> controllers.nussbaum_pid"
    assert any(p.startswith(f"import cycle: {cycle}") for p in problems)
    assert "back-arrow into the controller math: controllers.rbf imports sim.master" in problems
    assert any(p.startswith("fmpy imported by outputs.plots") for p in problems)


def test_a_module_path_in_a_string_must_resolve(tmp_path):
    tool = load_tool()
    package = write_package(
        tmp_path,
        {"sweep.executor": 'PRELOAD = ["fmu_ctrl.sweep.worker", "fmu_ctrl.sweep_worker"]\n',
         "sweep.worker": "def run_task(): pass\n"},
    )  # fmt: skip
    assert tool.unresolved_strings(package) == [
        "sweep.executor names 'fmu_ctrl.sweep_worker', which is no module of the package"
    ]


def test_the_public_api_is_lazy_and_complete():
    code = (
        "import sys, fmu_ctrl\n"
        "heavy = {'numpy', 'scipy', 'fmpy', 'fmu_ctrl.sim.master'} & set(sys.modules)\n"
        "assert not heavy, heavy\n"
        "for name in fmu_ctrl.__all__: getattr(fmu_ctrl, name)\n"
        "assert fmu_ctrl.RunStatus.OK == 'ok'\n"
        "print('ok')\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.stdout == "ok\n", done.stderr
