"""tools/function_lengths.py --check: the project's length limits, failing on a break."""

import subprocess
import sys
from pathlib import Path

from helpers import ROOT, load_tool

SCRIPT = ROOT / "tools" / "function_lengths.py"


def function_of(lines: int, name: str = "f") -> str:
    """Return the text of a function `lines` long, docstring included."""
    body = "".join("    x = 1\n" for _ in range(lines - 2))
    return f'def {name}():\n    """Doc."""\n{body}'


def write_module(root: Path, name: str, text: str) -> None:
    path = root / f"{name}.py"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)


def test_a_tree_within_the_limits_passes(tmp_path):
    tool = load_tool("function_lengths")
    write_module(tmp_path, "sub/ok", function_of(tool.MAX_FUNCTION_LINES))
    write_module(tmp_path, "big_enough", "x = 1\n" * tool.MAX_MODULE_LINES)
    assert tool.over_the_limits(tmp_path) == []


def test_a_long_function_and_a_long_module_are_named(tmp_path):
    tool = load_tool("function_lengths")
    long_method = "class C:\n" + "".join(
        f"    {line}\n" for line in function_of(61, "m").splitlines()
    )
    write_module(tmp_path, "sub/long", long_method)
    write_module(tmp_path, "huge", "x = 1\n" * (tool.MAX_MODULE_LINES + 1))
    assert tool.over_the_limits(tmp_path) == [
        "function sub.long:C.m: 61 lines > 60",
        "module huge: 451 lines > 450",
    ]


def test_the_package_is_within_the_limits():
    done = subprocess.run([sys.executable, str(SCRIPT), "--check"], capture_output=True, text=True)
    assert done.returncode == 0, done.stdout
    assert done.stdout.startswith("0 functions or modules over the limits")


def test_check_exits_1_on_a_tree_over_the_limits(tmp_path, capsys):
    tool = load_tool("function_lengths")
    write_module(tmp_path, "long", function_of(tool.MAX_FUNCTION_LINES + 1))
    assert tool.main(["--check"], tmp_path) == 1
    assert capsys.readouterr().out == "function long:f: 61 lines > 60\n"
