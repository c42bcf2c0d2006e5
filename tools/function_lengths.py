"""Print the longest functions of fmu_ctrl (lines from ``def`` to the end, docstring included).

``python tools/function_lengths.py [COUNT]`` reads the sources (the package and
its subpackages) with :mod:`ast` and prints the COUNT (default 10) longest
functions and methods, then the line count of every module, each named by its
dotted path below ``fmu_ctrl`` (``fmu.plant``).  It prints figures only.

``python tools/function_lengths.py --check`` prints instead every function over
:data:`MAX_FUNCTION_LINES` lines (docstring included) and every module over
:data:`MAX_MODULE_LINES` lines, the project's limits, and exits 1 if there is
one (0 and a line saying so if not): ``make lint`` runs it.
"""

import argparse
import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1] / "fmu_ctrl"

#: The longest a function may be, from ``def`` to its last line, docstring included.
MAX_FUNCTION_LINES = 60
#: The longest a module may be, in lines.
MAX_MODULE_LINES = 450


def module_name(path: Path, root: Path = ROOT) -> str:
    """Return the dotted name below the package: ``fmu/plant.py`` -> ``fmu.plant``."""
    return ".".join(path.relative_to(root).with_suffix("").parts)


def function_lengths(root: Path = ROOT) -> list[tuple[int, int, str]]:
    """Return (lines, lines without the docstring, module:qualified name) per function."""
    found = []
    for path in sorted(root.rglob("*.py")):
        tree = ast.parse(path.read_text(), str(path))
        pending = [(tree, "")]
        while pending:
            node, prefix = pending.pop()
            for child in ast.iter_child_nodes(node):
                if isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
                    name = f"{prefix}{child.name}"
                    if not isinstance(child, ast.ClassDef):
                        total = child.end_lineno - child.lineno + 1
                        body = child.body
                        doc = body[0] if body and isinstance(body[0], ast.Expr) else None
                        doc_lines = doc.end_lineno - doc.lineno + 1 if doc else 0
                        found.append(
                            (total, total - doc_lines, f"{module_name(path, root)}:{name}")
                        )
                    pending.append((child, f"{name}."))
    return sorted(found, reverse=True)


def module_lengths(root: Path = ROOT) -> list[tuple[int, str]]:
    """Return (lines, dotted name) per module, the longest first."""
    sizes = [(len(p.read_text().splitlines()), module_name(p, root)) for p in root.rglob("*.py")]
    return sorted(sizes, key=lambda size: (-size[0], size[1]))


def over_the_limits(root: Path = ROOT) -> list[str]:
    """Return one line per function or module longer than the project allows."""
    lines = [
        f"function {name}: {total} lines > {MAX_FUNCTION_LINES}"
        for total, _, name in function_lengths(root)
        if total > MAX_FUNCTION_LINES
    ]
    lines += [
        f"module {name}: {total} lines > {MAX_MODULE_LINES}"
        for total, name in module_lengths(root)
        if total > MAX_MODULE_LINES
    ]
    return lines


def main(argv: list[str] | None = None, root: Path = ROOT) -> int:
    """Print the longest functions and the module sizes of `root`, or check them (``--check``)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("count", nargs="?", type=int, default=10, help="functions to print")
    parser.add_argument("--check", action="store_true", help="exit 1 if a limit is broken")
    args = parser.parse_args(argv)
    if args.check:
        broken = over_the_limits(root)
        print("\n".join(broken) if broken else "0 functions or modules over the limits")
        return 1 if broken else 0
    print("lines  code  function")
    for total, code, name in function_lengths(root)[: args.count]:
        print(f"{total:5d} {code:5d}  {name}")
    print("\nlines  module")
    for total, name in module_lengths(root):
        print(f"{total:5d}  {name}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
