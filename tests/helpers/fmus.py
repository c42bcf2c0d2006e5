"""FMU helpers of the tests: extracting an FMU, building the fault-injection FMUs."""

import subprocess
import zipfile
from pathlib import Path
from string import Template
from typing import NamedTuple

import fmpy
from fmpy import read_model_description

from fmu_ctrl.builtin.build import c_compiler, fmi_headers
from fmu_ctrl.fmu.archive import binary_platform
from helpers import DATA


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


FAULT_DIR = DATA / "fault_fmus"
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
    "pickle",
    "daemon",
    "close_fds",
)
INTERFACE = {
    "me": '  <ModelExchange modelIdentifier="FaultPlant"/>',
    "cs": '  <CoSimulation modelIdentifier="FaultPlant"'
    ' canHandleVariableCommunicationStepSize="true"/>',
}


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
