"""Fixtures of the test suite: the paper run, the built-in and fault-injection FMUs, instances.

The FMUs are built once per session (the built-in ones hash-cached in
``plant_fmu/build``, the fault ones in a session temporary folder).  Plain
helpers (paths, running the CLI) are in the ``helpers`` package.
"""

import fcntl
import json
import sys
import uuid
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
from fmpy.fmi2 import fmi2ModelExchange
from helpers import PAPER
from helpers.fmu_instance import Instance
from helpers.fmus import FAULT_GUID, FAULTS, INTERFACE, ExtractedFMU, build_fault_fmu, extract_fmu
from helpers.vendor_fmus import build_vendor_fmu

from fmu_ctrl.builtin.build import builtin_plant_fmu


@pytest.fixture(scope="session")
def paper_run(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory,
              plant_fmu_path: Path) -> tuple[int, Path]:  # fmt: skip
    """``fmu-ctrl simulate scenarios/paper.json`` in full (20 s, figures): status and folder.

    One run for the whole test session, shared by every test that reads the
    paper run's results (read-only: copy before changing anything): the first
    pytest-xdist worker to need it runs it under a lock in the folder all
    workers share, the others wait for it and read its status.
    """
    from fmu_ctrl.cli.main import main

    base = tmp_path_factory.getbasetemp()
    shared = base.parent if hasattr(request.config, "workerinput") else base
    out, status = shared / "paper_run", shared / "paper_run.status"
    with (shared / "paper_run.lock").open("w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # released when the file closes
        if not status.exists():
            status.write_text(str(main(["simulate", str(PAPER), "--out", str(out), "--quiet"])))
    return int(status.read_text()), out


@pytest.fixture(scope="session")
def plant_fmu_path() -> Path:
    """Path of the up-to-date built-in TwoLinkArm FMU."""
    return builtin_plant_fmu()


@pytest.fixture(scope="session")
def three_link_fmu_path() -> Path:
    """Path of the up-to-date built-in ThreeLinkArm FMU."""
    return builtin_plant_fmu("ThreeLinkArm")


@pytest.fixture(scope="session", params=["TwoLinkArm", "ThreeLinkArm"])
def builtin_fmu(request: pytest.FixtureRequest) -> Path:
    """Path of each built-in plant FMU in turn."""
    return builtin_plant_fmu(request.param)


@pytest.fixture(scope="session")
def builtin_arm(builtin_fmu: Path, tmp_path_factory: pytest.TempPathFactory) -> ExtractedFMU:
    """Each built-in plant FMU in turn, extracted."""
    return extract_fmu(builtin_fmu, tmp_path_factory.mktemp(builtin_fmu.stem))


@pytest.fixture(scope="session")
def two_link_arm(plant_fmu_path: Path, tmp_path_factory: pytest.TempPathFactory) -> ExtractedFMU:
    """The built-in TwoLinkArm, extracted."""
    return extract_fmu(plant_fmu_path, tmp_path_factory.mktemp("two_link"))


@pytest.fixture
def instances() -> Iterator[Callable[..., Instance]]:
    """Return ``make(fmu, kind=fmi2ModelExchange) -> Instance``; all freed after the test.

    At teardown every instance is freed, must have returned all the memory it
    took through the callbacks, and its library is unloaded.
    """
    made: list[Instance] = []

    def make(fmu: ExtractedFMU, kind: int = fmi2ModelExchange) -> Instance:
        made.append(Instance(fmu.folder, fmu.md, kind))
        return made[-1]

    yield make
    for instance in made:
        instance.close()
        assert instance.live_blocks == set()
        instance.fmu.freeLibrary()


@pytest.fixture(scope="session")
def fault_fmu(tmp_path_factory) -> Callable[..., Path]:
    """Return ``make(fault, interface="me", wrong_guid=False) -> Path``, cached per session."""
    folder = tmp_path_factory.mktemp("fault_fmus")
    cache: dict[tuple[str, str, bool], Path] = {}

    def make(fault: str, interface: str = "me", wrong_guid: bool = False) -> Path:
        assert fault in FAULTS and interface in INTERFACE
        key = (fault, interface, wrong_guid)
        if key not in cache:
            guid = str(uuid.UUID(int=1)).join("{}") if wrong_guid else FAULT_GUID
            name = f"{fault}_{interface}{'_wrong_guid' if wrong_guid else ''}.fmu"
            cache[key] = build_fault_fmu(folder / name, fault, interface, guid)
        return cache[key]

    return make


@pytest.fixture(scope="module")
def dask_cluster() -> Iterator[str]:
    """Two real ``dask worker`` processes under nannies (daemonic: isolation must cope)."""
    from distributed import LocalCluster

    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        yield cluster.scheduler_address


@pytest.fixture(scope="session")
def geared_fmu(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The geared vendor arm of ``tests/data/vendor/geared_arm.py``, built with pythonfmu."""
    return build_vendor_fmu("geared_arm.py", tmp_path_factory.mktemp("geared"))


@pytest.fixture(scope="session")
def vendor_fmu_shared(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The pythonfmu vendor arm of ``tests/data/vendor/vendor_arm.py`` (the warm-sweep tests)."""
    return build_vendor_fmu("vendor_arm.py", tmp_path_factory.mktemp("vendor_shared"))


@pytest.fixture
def restore_sys_path() -> Iterator[None]:
    """Undo pythonfmu's sys.path edits: each instance puts its resources folder first, for good."""
    saved = list(sys.path)
    yield
    sys.path[:] = saved


#: Each test file's and each test's wall time from the last ``--store-durations`` run,
#: seconds: the order of collection and the ``slow`` marker come from it, not from a
#: hand-kept list.
DURATIONS = Path(__file__).resolve().parent / "data" / "durations.json"
#: The share of the stored suite time left to the tests not marked ``slow``: the
#: longest tests are ``slow`` until the rest add up to at most this much, so the
#: inner loop (``-m "not slow and not subprocess"``, serial) stays a small part of
#: the full suite (two workers) however the tests' times change.
FAST_SHARE = 0.05
#: Module-level names that say a test module starts processes (the CLI, children, workers).
SPAWNS = ("run_cli", "subprocess", "processes_marked", "Popen", "LocalCluster")
#: Fixtures that compile C (the built-in and fault FMUs, the controller library).
COMPILES = {"plant_fmu_path", "three_link_fmu_path", "builtin_fmu", "builtin_arm",
            "two_link_arm", "fault_fmu", "paper_run"}  # fmt: skip


def pytest_addoption(parser: pytest.Parser) -> None:
    """Add ``--store-durations``: record this run's wall times for the next runs' order."""
    parser.addoption(
        "--store-durations", action="store_true",
        help=f"write each test's and file's wall time to {DURATIONS.relative_to(Path.cwd())}",
    )  # fmt: skip


def pytest_configure(config: pytest.Config) -> None:
    """Keep the longest-files-first order of collection for ``--dist loadfile``.

    pytest-xdist (3.6 and later) re-sorts the files by their number of tests
    unless told ``--no-loadscope-reorder``, which would put a long file of few
    tests (a sweep, a study) last, on one worker, while the other idles.
    """
    if hasattr(config.option, "loadscopereorder"):
        config.option.loadscopereorder = False


def stored_durations() -> dict[str, dict[str, float]]:
    """Return the stored ``{"files": {path: s}, "tests": {nodeid: s}}`` (empty if none)."""
    try:
        stored = json.loads(DURATIONS.read_text())
    except (OSError, ValueError):
        return {"files": {}, "tests": {}}
    return {"files": stored.get("files", {}), "tests": stored.get("tests", {})}


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Longest files first (pytest-xdist hands files out in this order), then the markers.

    ``--dist loadfile`` gives each worker whole files as it frees up, so
    starting with the longest and ending with the many short ones keeps both
    workers busy until the end; the order inside a file is unchanged.
    """
    durations = stored_durations()
    items.sort(key=lambda item: -durations["files"].get(file_id(item), 0.0))
    slow, means = slow_seconds(durations["tests"]), file_means(durations["tests"])
    for item in items:
        # A test the stored run does not know counts as its file's mean test.
        if durations["tests"].get(item.nodeid, means.get(file_id(item), 0.0)) >= slow:
            item.add_marker(pytest.mark.slow)
        module = vars(item.module) if item.module is not None else {}
        if any(name in module for name in SPAWNS):
            item.add_marker(pytest.mark.subprocess)
        if "dask" in item.path.stem or "LocalCluster" in module:
            item.add_marker(pytest.mark.dask)
        if COMPILES & set(getattr(item, "fixturenames", ())):
            item.add_marker(pytest.mark.needs_cc)


def slow_seconds(tests: dict[str, float]) -> float:
    """Return the stored time from which a test is ``slow``: the shorter ones sum to FAST_SHARE.

    The threshold comes from the stored run alone, not a hand-kept number: a
    uniformly slower machine (a loaded one) scales it with the times it divides.
    """
    budget, total = FAST_SHARE * sum(tests.values()), 0.0
    for seconds in sorted(tests.values()):
        total += seconds
        if total > budget:
            return seconds
    return float("inf")


def file_means(tests: dict[str, float]) -> dict[str, float]:
    """Return each stored file's mean test time (``tests/sim/test_sampled.py`` -> seconds)."""
    sums: dict[str, list[float]] = {}
    for nodeid, seconds in tests.items():
        sums.setdefault(nodeid.split("::", 1)[0], []).append(seconds)
    return {path: sum(times) / len(times) for path, times in sums.items()}


def file_id(item: pytest.Item) -> str:
    """Return the test file of `item` as its node id prefix (``tests/sim/test_sampled.py``)."""
    return item.nodeid.split("::", 1)[0]


_measured: dict[str, dict[str, float]] = {"files": {}, "tests": {}}


def pytest_runtest_logreport(report: pytest.TestReport) -> None:
    """Add up each test's setup, call and teardown time (in the xdist controller too)."""
    tests, files = _measured["tests"], _measured["files"]
    tests[report.nodeid] = tests.get(report.nodeid, 0.0) + report.duration
    path = report.nodeid.split("::", 1)[0]
    files[path] = files.get(path, 0.0) + report.duration


def pytest_sessionfinish(session: pytest.Session) -> None:
    """With ``--store-durations``, write the measured times (on the controller only)."""
    if not session.config.getoption("--store-durations") or hasattr(session.config, "workerinput"):
        return
    rounded = {kind: {k: round(v, 3) for k, v in sorted(times.items())}
               for kind, times in _measured.items()}  # fmt: skip
    DURATIONS.write_text(json.dumps(rounded, indent=1) + "\n")
