"""Shared fixtures and helpers: paths, running the CLI, the built-in and fault-injection FMUs.

The FMUs are built once per session (the built-in ones hash-cached in
``plant_fmu/build``, the fault ones in a session temporary folder).  Test
modules import the plain helpers (``ROOT``, ``cli_env``, ``run_cli``) from here.
"""

import os
import subprocess
import sys
import uuid
import zipfile
from collections.abc import Callable, Iterator
from pathlib import Path
from string import Template
from typing import NamedTuple

import fmpy
import pytest
from fmpy import read_model_description
from fmpy.fmi2 import fmi2ModelExchange
from fmu_instance import Instance

from fmu_ctrl.build import builtin_plant_fmu, c_compiler, fmi_headers
from fmu_ctrl.fmu_archive import binary_platform

#: The repository root: the checkout under test.
ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = ROOT / "scenarios"
PAPER = SCENARIOS / "paper.json"
PLANT_DIR = ROOT / "plant_fmu"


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
    timeout: float = 120.0,
    env: dict[str, str] | None = None,
) -> subprocess.CompletedProcess[str]:
    """Run ``fmu-ctrl ARGS`` as a user would, in a process of its own, and capture its output.

    `env` holds extra environment variables on top of :func:`cli_env`.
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


class ExtractedFMU(NamedTuple):
    """An FMU file, the folder it was extracted to and its model description."""

    path: Path
    folder: Path
    md: fmpy.model_description.ModelDescription

    @property
    def joints(self) -> int:
        """Number of joints (links) of a built-in arm: half its continuous states."""
        return len(self.md.derivatives) // 2


def extract_fmu(path: Path, folder: Path) -> ExtractedFMU:
    """Extract the FMU at `path` into `folder` and read its model description."""
    unzipped = Path(fmpy.extract(str(path), str(folder)))
    return ExtractedFMU(path, unzipped, read_model_description(str(path)))


FAULT_DIR = Path(__file__).resolve().parent / "fault_fmus"
FAULT_GUID = "{0f1e2d3c-fa17-4b1d-9e57-000000000001}"  # as in fault_plant.c
FAULTS = (
    "none",
    "derivative_error",
    "nan_derivative",
    "nan_output",
    "discard",
    "segfault",
    "hang",
    "fatal",
    "exit",
    "garbage",
    "slow",
    "fork",
    "chdir",
)
INTERFACE = {
    "me": '  <ModelExchange modelIdentifier="FaultPlant"/>',
    "cs": '  <CoSimulation modelIdentifier="FaultPlant"'
    ' canHandleVariableCommunicationStepSize="true"/>',
}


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


def build_fault_fmu(target: Path, fault: str, interface: str, guid: str) -> Path:
    """Compile ``fault_plant.c`` with one fault and zip it with a generated model description."""
    platform_dir, suffix = binary_platform()
    library = target.with_suffix(suffix)
    command = [
        *c_compiler(), "-std=c99", "-Wall", "-Wextra", "-Werror", "-O1", "-fPIC", "-shared",
        f"-DFAULT=FAULT_{fault.upper()}", "-I", str(fmi_headers()),
        str(FAULT_DIR / "fault_plant.c"), "-o", str(library), "-lm",
    ]  # fmt: skip
    subprocess.run(command, check=True, capture_output=True, text=True)
    xml = Template((FAULT_DIR / "modelDescription.xml.in").read_text("utf-8")).substitute(
        guid=guid, fault=fault, interfaces=INTERFACE[interface]
    )
    with zipfile.ZipFile(target, "w") as archive:
        archive.writestr("modelDescription.xml", xml)
        archive.write(library, f"binaries/{platform_dir}/FaultPlant{suffix}")
    library.unlink()
    return target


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
