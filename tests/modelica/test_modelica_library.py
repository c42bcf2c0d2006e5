"""The Modelica library modelica/NussbaumPID, checked and simulated by rumoca (docs/modelica.md).

rumoca (a test extra) is the only Modelica compiler installable here.  The tests
check that every file parses, that every model and block compiles, that every
function, type and connector of the library is used by a compiled model, and that
the three examples simulate over 20 s and agree with ``fmu_ctrl.simulate`` of their
scenarios run at rtol 1e-12: within 1e-6 rad and within 10x the project's own
difference between its runs at rtol 1e-10 and 1e-12.

Each model is compiled once (a fresh Session per load: a second file of one package
in one Session is a "Duplicate class"), each example simulated once, each scenario
run twice; the module's fixtures share them.
"""

import json
import re
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
import rumoca

import fmu_ctrl

ROOT = Path(__file__).resolve().parents[2]
LIBRARY = ROOT / "modelica" / "NussbaumPID"
PACKAGE = LIBRARY / "package.mo"

#: Example model -> the scenario it reproduces.
EXAMPLES = {
    "Paper": "paper.json",
    "PaperKappaNeg": "paper_kappa_neg.json",
    "ThreeLink": "three_link.json",
}
STOP_TIME = 20.0
GRID = 0.01
#: rumoca's BDF: the tightest tolerance at which all three examples run.  At rtol
#: 1e-12, 2e-12 and 2.5e-12 rumoca 0.10.2 stops some of them with its own
#: "accepted-interval left endpoint sampler state" consistency check (docs/modelica.md).
RUMOCA_RTOL, RUMOCA_ATOL = 3e-12, 3e-14
#: The project's reference run and the run its own difference is measured against.
REFERENCE_TOLERANCES = (1e-12, 1e-14)
COARSER_TOLERANCES = (1e-10, 1e-12)
MAX_DIFFERENCE = 1e-6  # rad
MAX_RATIO_TO_OWN = 10.0


# ------------------------------------------------------------ library walk

_HEADER = re.compile(
    r"^\s*(?:(?:partial|encapsulated|final)\s+)*"
    r"(package|model|block|function|type|connector|record)\s+(\w+)\b(.*)$"
)
_END = re.compile(r"^\s*end\s+(\w+)\s*;")
_WITHIN = re.compile(r"^\s*within\s*([\w.]*)\s*;")


def _declarations() -> list[tuple[str, str, bool, Path]]:
    """Return (kind, qualified name, partial?, file) of every class the library declares."""
    found = []
    for path in sorted(LIBRARY.rglob("*.mo")):
        stack: list[str] = []
        for line in path.read_text().splitlines():
            if within := _WITHIN.match(line):
                stack = [within.group(1)] if within.group(1) else []
                continue
            if header := _HEADER.match(line):
                kind, name, rest = header.groups()
                qualified = ".".join([*stack, name])
                found.append((kind, qualified, "partial" in line.split(kind)[0], path))
                if not rest.lstrip().startswith("="):  # a short class definition has no end
                    stack.append(name)
            elif (end := _END.match(line)) and stack and end.group(1) == stack[-1]:
                stack.pop()
    return found


DECLARATIONS = _declarations()
COMPILABLE = [
    q for kind, q, partial, _ in DECLARATIONS if kind in ("model", "block") and not partial
]
PARTIAL = [q for kind, q, partial, _ in DECLARATIONS if partial]
USABLE = {q for kind, q, _, _ in DECLARATIONS if kind in ("function", "type", "connector")}


def _short_definitions() -> dict[str, str]:
    """Return each short type or connector definition's name -> the type it is defined by."""
    aliases = {}
    for kind, qualified, _, path in DECLARATIONS:
        if kind not in ("type", "connector"):
            continue
        name = qualified.rsplit(".", 1)[1]
        match = re.search(
            rf"\b{kind}\s+{name}\s*=\s*(?:input\s+|output\s+)?([\w.]+)", path.read_text()
        )
        aliases[qualified] = _qualify(match.group(1), qualified)
    return aliases


def _qualify(name: str, scope: str) -> str:
    """Resolve `name` as written in class `scope` to a library class (Modelica lookup, outwards)."""
    parts = scope.split(".")
    for depth in range(len(parts), 0, -1):
        candidate = ".".join([*parts[:depth], name])
        if candidate in USABLE or candidate in COMPILABLE:
            return candidate
    return name  # a built-in type (Real, Integer, ...)


def _declared_unit(type_name: str) -> str | None:
    """Return the ``unit`` a library type declares, or None."""
    kind, qualified, _, path = next(d for d in DECLARATIONS if d[1] == type_name)
    name = qualified.rsplit(".", 1)[1]
    match = re.search(rf"\btype\s+{name}\s*=[^;]*?unit\s*=\s*\"([^\"]*)\"", path.read_text())
    return match.group(1) if match else None


# ------------------------------------------------------------------ rumoca


@pytest.fixture(scope="module")
def compiled() -> dict[str, rumoca.Model]:
    """Every non-partial model and block, compiled once (a fresh Session each)."""
    return {name: rumoca.Session().load(str(PACKAGE), model=name) for name in COMPILABLE}


def _uses(name: str, model: rumoca.Model) -> Iterator[tuple[str, str, str | None, str]]:
    """Yield (what, declared type as written, unit, scope) of every declaration model `name` uses.

    ``what`` is ``"function"`` for each function the flattened model calls (its
    qualified name in place of a type), ``"variable"`` for each of its variables and
    ``"function variable"`` for each input, output and local of those functions: the
    declared type read from the declaration the compiler points at, to be looked up
    from `scope` (the model, or the function).  Every class of the library is a
    member of a member of ``NussbaumPID``, so a name written in a class the model
    extends or contains resolves from the model as it does from that class.
    """
    flat = model.to_dict()
    sources = {key: text for key, _, text in flat["source_map"]["files"]}
    storage = flat["storage"]

    def written_type(declaration: dict) -> str:
        span = declaration["span"]
        return sources[span["source"]][span["start"] : span["end"]].split()[0]

    for variable in storage["variables"]:
        unit = variable["attributes"]["unit"]
        yield "variable", written_type(variable["declaration"]), unit, name
    for function in storage["functions"]:
        yield "function", function["name"], None, name
        for kind in ("parameters", "outputs", "locals"):
            for item in function[kind]:
                yield "function variable", written_type(item["declaration"]), None, function["name"]


def test_library_declares_the_issue_classes():
    expected = {
        "NussbaumPID.Arms.TwoLinkArm",
        "NussbaumPID.Arms.ThreeLinkArm",
        "NussbaumPID.Controllers.NussbaumPIDController",
        "NussbaumPID.Sources.SinusoidReference",
        *(f"NussbaumPID.Examples.{name}" for name in EXAMPLES),
    }
    assert expected <= set(COMPILABLE)
    assert {"NussbaumPID.Functions.zeta2Cos", "NussbaumPID.Types.NussbaumFunction"} <= USABLE


def test_package_order_lists_every_class():
    for order in LIBRARY.rglob("package.order"):
        package = order.parent
        prefix = ".".join(package.relative_to(LIBRARY.parent).parts)
        members = [q for _, q, _, _ in DECLARATIONS if q.rpartition(".")[0] == prefix]
        listed = order.read_text().split()
        assert sorted(listed) == sorted(m.rsplit(".", 1)[1] for m in members), order


def test_every_file_parses():
    files = sorted(LIBRARY.rglob("*.mo"))
    assert len(files) >= 10
    for path in files:
        errors = [d for d in rumoca.validate(str(path)) if d.level == "error"]
        assert not errors, (path, [str(d) for d in errors])


def test_every_model_and_block_compiles(compiled):
    for name, model in compiled.items():
        structure = model.structure()
        assert structure.is_balanced and structure.is_matched, (name, structure)


def test_partial_classes_are_compiled_through_an_extension():
    texts = {q: path.read_text() for _, q, _, path in DECLARATIONS}
    for partial in PARTIAL:
        short = partial.rsplit(".", 1)[1]
        users = [q for q in COMPILABLE if re.search(rf"\bextends\s+{short}\b", texts[q])]
        assert users, f"{partial} is extended by no compiled model"


def test_every_function_type_and_connector_is_used(compiled):
    aliases = _short_definitions()
    used: set[str] = set()
    for name, model in compiled.items():
        for what, written, unit, scope in _uses(name, model):
            if what == "function":
                used.add(written)
                continue
            qualified = _qualify(written, scope)
            if qualified not in USABLE:
                continue
            used.add(qualified)
            # The compiler resolved the type: the variable carries the unit it declares.
            resolved = qualified
            while resolved in aliases and aliases[resolved] in USABLE:
                resolved = aliases[resolved]
                used.add(resolved)
            if what == "variable" and (declared := _declared_unit(resolved)) is not None:
                assert unit == declared, (name, written, unit, declared)
    assert USABLE - used == set()


def test_examples_use_the_scenarios_gains(compiled):
    for example, scenario_file in EXAMPLES.items():
        scenario = json.loads((ROOT / "scenarios" / scenario_file).read_text())
        gains = scenario["controller"]
        parameters = compiled[f"NussbaumPID.Examples.{example}"].parameters
        for key in ("gamma", "k_delta", "alpha", "adaptation_gain", "sigma", "initial_zeta"):
            assert parameters[f"controller.{key}"].value == gains[key], (example, key)
        assert parameters["controller.nodes"].value == gains["rbf"]["nodes"]
        assert parameters["controller.width"].value == gains["rbf"]["width"]
        assert parameters["controller.n"].value == len(scenario["reference"]["joints"])
        assert gains["nussbaum"] == "zeta2_cos"  # what the examples select


# ------------------------------------------------------------- agreement


def _project_run(scenario_file: str, tolerances: tuple[float, float], tmp: Path) -> np.ndarray:
    """Return time and q of the scenario run by fmu_ctrl at `tolerances` over 20 s."""
    document = json.loads((ROOT / "scenarios" / scenario_file).read_text())
    rtol, atol = tolerances
    document["simulation"] |= {
        "stop_time": STOP_TIME,
        "output_interval": GRID,
        "rtol": rtol,
        "atol": atol,
    }
    path = tmp / f"{Path(scenario_file).stem}_{rtol:g}.json"
    path.write_text(json.dumps(document))
    result = fmu_ctrl.simulate(fmu_ctrl.load_scenario(path))
    assert result.status is fmu_ctrl.RunStatus.OK, result.message
    joints = [name for name in result.data.dtype.names if re.fullmatch(r"q\[\d+\]", name)]
    return np.column_stack([result.data["time"], *(result.data[name] for name in joints)])


def _rumoca_run(model: rumoca.Model) -> np.ndarray:
    """Return time and arm.q of one 20 s rumoca simulation (BDF) of a compiled example."""
    config = rumoca.SimConfig(solver="bdf", rtol=RUMOCA_RTOL, atol=RUMOCA_ATOL)
    result = model.simulate(STOP_TIME, dt=GRID, config=config)
    data = result.to_dict()["data"]
    joints = [f"arm.q[{i}]" for i in range(1, int(model.parameters["arm.n"].value) + 1)]
    return np.column_stack([np.asarray(result.time), *(data[name] for name in joints)])


@pytest.fixture(scope="module")
def runs(compiled, tmp_path_factory) -> dict[str, dict[str, np.ndarray]]:
    """Per example: the project's runs at rtol 1e-12 and 1e-10, and rumoca's."""
    tmp = tmp_path_factory.mktemp("modelica_scenarios")
    return {
        example: {
            "reference": _project_run(scenario, REFERENCE_TOLERANCES, tmp),
            "coarser": _project_run(scenario, COARSER_TOLERANCES, tmp),
            "rumoca": _rumoca_run(compiled[f"NussbaumPID.Examples.{example}"]),
        }
        for example, scenario in EXAMPLES.items()
    }


@pytest.mark.parametrize("example", list(EXAMPLES))
def test_example_agrees_with_the_project(runs, example):
    reference, coarser, modelica = (runs[example][k] for k in ("reference", "coarser", "rumoca"))
    assert reference[-1, 0] == pytest.approx(STOP_TIME) and modelica[-1, 0] == pytest.approx(
        STOP_TIME
    )
    assert modelica.shape[1] == reference.shape[1]  # the same joints
    np.testing.assert_array_equal(reference[:, 0], coarser[:, 0])
    own = np.abs(coarser[:, 1:] - reference[:, 1:]).max()
    # rumoca's Result.time also holds event instants: compare on the project's grid.
    on_grid = np.column_stack(
        [
            np.interp(reference[:, 0], modelica[:, 0], modelica[:, k])
            for k in range(1, modelica.shape[1])
        ]
    )
    difference = np.abs(on_grid - reference[:, 1:]).max()
    assert own > 0
    assert difference < MAX_DIFFERENCE, (difference, own)
    assert difference < MAX_RATIO_TO_OWN * own, (difference, own)
