"""Print the import graph of the ``fmu_ctrl`` package and check its layering rules.

``python tools/import_graph.py`` reads every module of ``fmu_ctrl`` and of its
subpackages with :mod:`ast` (nothing is imported), prints one line per module
(its dotted name below ``fmu_ctrl``, e.g. ``fmu.plant``; a subpackage's
``__init__`` is the subpackage's name) with the project modules it imports,
then every rule broken, and exits 1 if there is one.  Imports inside functions
count (they are dependencies too); imports under ``if TYPE_CHECKING:`` do not
(they never run).  The rules (``docs/architecture.md``):

- no import cycle between project modules;
- the pure controller math (``controllers/``) imports no project module outside
  it but :mod:`fmu_ctrl.exceptions`;
- third-party packages only where they belong (``CONFINED``): fmpy only in
  ``fmu/``, python-control only in ``review/stability.py``, matplotlib only in
  the figure modules, ctypes only at the C boundaries;
- a subpackage's ``__init__.py`` imports nothing when it runs (a docstring only:
  importing ``fmu_ctrl.sim.master`` runs ``sim/__init__.py`` too, and startup
  time matters), so an import of a subpackage is no edge of the graph; the one
  exception is ``sweep/__init__.py``, which makes the package callable as the
  public ``fmu_ctrl.sweep(...)``: it may import what the interpreter has loaded
  before any user code (``STARTUP_MODULES``) at its top level, and import in a
  function body (run on a call, not on import);
- a module path written as a string (``"fmu_ctrl.sweep.worker"``: the sweep's
  preload list, ``-m`` entry points, the public API's table) names a module of
  the package, or a name in one.
"""

import ast
import re
import sys
from pathlib import Path

PACKAGE = "fmu_ctrl"
ROOT = Path(__file__).resolve().parents[1] / PACKAGE
#: The controller math: its modules may import each other and these, nothing else of the project.
PURE = "controllers"
PURE_MAY_IMPORT = frozenset({"exceptions"})
#: Third-party packages and where they may be imported: a module, or a subpackage and all in it.
CONFINED = {
    "fmpy": frozenset({"fmu", "export.container"}),  # the container FMU is fmpy's
    "control": frozenset({"review.stability"}),
    "matplotlib": frozenset(
        {"outputs.plots", "outputs.pyplot_files", "review.plots", "sweep.plots", "tune.plots"}
    ),
    "optuna": frozenset({"tune"}),
    "ctypes": frozenset({"fmu", "compiled", "process"}),
}
#: Imports that break a rule above and are known: fixed in step 2 of issue 20
#: (the compiled loops call FMI functions themselves, without a stated seam).
KNOWN_EXCEPTIONS = frozenset({
    ("ctypes", "sim.continuous_compiled"),
    ("ctypes", "sim.sampled_compiled"),
})  # fmt: skip
#: A string that is a dotted path into the package.
MODULE_STRING = re.compile(rf"{PACKAGE}(\.[A-Za-z_][A-Za-z0-9_]*)+")


def is_type_checking_block(node: ast.AST) -> bool:
    """Whether `node` is ``if TYPE_CHECKING:`` (or ``typing.TYPE_CHECKING``)."""
    if not isinstance(node, ast.If):
        return False
    test = node.test
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def imported_names(tree: ast.AST) -> set[str]:
    """Return the dotted names a module imports at run time (``from a import b``: a and a.b)."""
    names: set[str] = set()
    pending = [tree]
    while pending:
        node = pending.pop()
        if is_type_checking_block(node):
            pending.extend(node.orelse)
            continue
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
            if node.module.startswith(PACKAGE):  # from fmu_ctrl.sim import master
                names.update(f"{node.module}.{alias.name}" for alias in node.names)
        pending.extend(ast.iter_child_nodes(node))
    return names


def module_name(path: Path, root: Path) -> str:
    """Return the dotted name below the package: ``fmu/plant.py`` -> ``fmu.plant``."""
    parts = path.relative_to(root).with_suffix("").parts
    if len(parts) > 1 and parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def package_modules(root: Path = ROOT) -> dict[str, Path]:
    """Return dotted name -> path of every module of the package, subpackages included."""
    return {module_name(path, root): path for path in sorted(root.rglob("*.py"))}


def subpackages(modules: dict[str, Path]) -> set[str]:
    """Return the subpackages' names among `modules` (their ``__init__.py``, not the package's)."""
    found = {name for name, path in modules.items() if path.name == "__init__.py"}
    return found - {"__init__"}


def import_graph(root: Path = ROOT) -> tuple[dict[str, set[str]], dict[str, set[str]]]:
    """Return, per module, the project modules and the top-level packages it imports."""
    modules = package_modules(root)
    packages = subpackages(modules)
    project: dict[str, set[str]] = {}
    external: dict[str, set[str]] = {}
    for name, path in modules.items():
        imported = imported_names(ast.parse(path.read_text(), str(path)))
        inside = {n.removeprefix(f"{PACKAGE}.") for n in imported if n.startswith(f"{PACKAGE}.")}
        project[name] = {m for m in inside if m in modules and m != name and m not in packages}
        external[name] = {n.split(".")[0] for n in imported if n.split(".")[0] != PACKAGE}
    return project, external


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Return one cycle per strongly connected group of modules that import each other."""
    found, state = [], dict.fromkeys(graph, 0)  # 0 unseen, 1 on the path, 2 done

    def visit(node: str, path: list[str]) -> None:
        state[node] = 1
        for nxt in sorted(graph[node]):
            if state[nxt] == 1:
                found.append(path[path.index(nxt) :] + [nxt])
            elif state[nxt] == 0:
                visit(nxt, path + [nxt])
        state[node] = 2

    for node in sorted(graph):
        if state[node] == 0:
            visit(node, [node])
    return found


def inside(module: str, places: frozenset[str]) -> bool:
    """Whether `module` is one of `places` or in a subpackage among them."""
    return any(module == place or module.startswith(f"{place}.") for place in places)


def violations(project: dict[str, set[str]], external: dict[str, set[str]]) -> list[str]:
    """Return every layering rule the graph breaks, one line each."""
    problems = [f"import cycle: {' -> '.join(cycle)}" for cycle in cycles(project)]
    pure = frozenset({PURE})
    for module in sorted(m for m in project if inside(m, pure)):
        for target in sorted(project[module]):
            if not inside(target, pure) and target not in PURE_MAY_IMPORT:
                problems.append(f"back-arrow into the controller math: {module} imports {target}")
    for package, allowed in CONFINED.items():
        for module in sorted(external):
            if package in external[module] and not inside(module, allowed):
                if (package, module) not in KNOWN_EXCEPTIONS:
                    problems.append(
                        f"{package} imported by {module} (only in {', '.join(sorted(allowed))})"
                    )
    return problems


#: Subpackages whose ``__init__.py`` is more than a docstring, and what it may import
#: at its top level: modules every interpreter has loaded before user code runs.
CALLABLE_SUBPACKAGES = {"sweep"}
STARTUP_MODULES = {"sys", "types", "typing"}


def init_imports(name: str, path: Path) -> set[str]:
    """Return what a subpackage's ``__init__.py`` imports when it is imported."""
    tree = ast.parse(path.read_text())
    if name not in CALLABLE_SUBPACKAGES:
        return imported_names(tree)
    body = [n for n in tree.body if not isinstance(n, ast.FunctionDef | ast.ClassDef)]
    classes = [n for n in tree.body if isinstance(n, ast.ClassDef)]
    top = imported_names(ast.Module(body=body, type_ignores=[]))
    for node in classes:  # a class body runs on import; its methods' bodies do not
        top |= imported_names(ast.Module(body=[n for n in node.body if not isinstance(
            n, ast.FunctionDef)], type_ignores=[]))  # fmt: skip
    return top - STARTUP_MODULES


def importing_subpackages(root: Path = ROOT) -> list[str]:
    """Return one line per subpackage ``__init__.py`` that imports anything on import."""
    modules = package_modules(root)
    return [f"subpackage {name} imports {', '.join(sorted(found))} in its __init__.py"
            for name in sorted(subpackages(modules))
            if (found := init_imports(name, modules[name]))]  # fmt: skip


def unresolved_strings(root: Path = ROOT) -> list[str]:
    """Return every module path written as a string that names no module nor a name in one."""
    modules = package_modules(root)
    holders = modules.keys() - subpackages(modules)  # a subpackage's __init__.py defines nothing
    problems = []
    for name, path in modules.items():
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if not (isinstance(node, ast.Constant) and isinstance(node.value, str)):
                continue
            if not MODULE_STRING.fullmatch(node.value):
                continue
            dotted = node.value.removeprefix(f"{PACKAGE}.")
            if dotted not in modules and dotted.rpartition(".")[0] not in holders:
                problems.append(f"{name} names {node.value!r}, which is no module of the package")
    return problems


def main() -> int:
    """Print the graph and the broken rules; return 1 if any rule is broken."""
    project, external = import_graph()
    for module in sorted(project):
        print(f"{module:30s} -> {', '.join(sorted(project[module])) or '-'}")
    problems = violations(project, external) + importing_subpackages() + unresolved_strings()
    print(f"{len(project)} modules, {sum(map(len, project.values()))} project imports, "
          f"{len(problems)} rule(s) broken")  # fmt: skip
    for problem in problems:
        print(f"BROKEN: {problem}")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
