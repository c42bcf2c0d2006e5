"""Fixtures of the test suite: the paper run, the built-in and fault-injection FMUs, instances.

The FMUs are built once per session (the built-in ones hash-cached in
``plant_fmu/build``, the fault ones in a session temporary folder).  Plain
helpers (paths, running the CLI) are in the ``helpers`` package.
"""

import uuid
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
from fmpy.fmi2 import fmi2ModelExchange
from helpers import PAPER
from helpers.fmu_instance import Instance
from helpers.fmus import FAULT_GUID, FAULTS, INTERFACE, ExtractedFMU, build_fault_fmu, extract_fmu

from fmu_ctrl.builtin.build import builtin_plant_fmu


@pytest.fixture(scope="session")
def paper_run(tmp_path_factory: pytest.TempPathFactory, plant_fmu_path: Path) -> tuple[int, Path]:
    """``fmu-ctrl simulate scenarios/paper.json`` in full (20 s, figures): status and folder.

    One run per worker, shared by every test that reads the paper run's results
    (read-only: copy before changing anything).
    """
    from fmu_ctrl.cli.main import main

    out = tmp_path_factory.mktemp("paper")
    return main(["simulate", str(PAPER), "--out", str(out), "--quiet"]), out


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


#: The files with the longest wall time (``pytest --durations``, docs/performance.md
#: "Tests"), longest first.  pytest-xdist's ``--dist loadfile`` hands files out in
#: collection order as workers free up, so starting with these and ending with the
#: many short files keeps the workers busy until the end (the order of the tests
#: inside a file, and what any test sees, is unchanged).
LONGEST_FILES = (
    "test_sweep_dask.py",
    "test_vendor_fmu.py",
    "test_simulate.py",
    "test_interrupts.py",
    "test_sweep_faults.py",
    "test_sampled.py",
    "test_run_outputs.py",
    "test_ssp_libcosim.py",
    "test_sweep.py",
    "test_check_gains_cli.py",
    "test_fault_fmus.py",
    "test_watchdog.py",
    "test_run_reliability.py",
)


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Put the tests of :data:`LONGEST_FILES` first, in that order (a stable sort)."""
    rank = {name: k for k, name in enumerate(LONGEST_FILES)}
    items.sort(key=lambda item: rank.get(item.path.name, len(rank)))
