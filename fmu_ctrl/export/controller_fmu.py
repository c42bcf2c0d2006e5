"""Export the scenario's controller as a co-simulation FMU, FMI 2.0 or 3.0 (``NussbaumPID.fmu``).

The FMU is described once, from the scenario
(:mod:`fmu_ctrl.export.controller_variables`: its inputs q, qd and an optional
external reference; outputs u, every recorded term and the plant's command
``u_plant``; parameters for the gains, the RBF network, the Nussbaum function,
the reference, the period and the mapping's unit scales, with the scenario's
values as start values).  From that description come ``modelDescription.xml``
(:mod:`~fmu_ctrl.export.controller_xml` for FMI 2.0,
:mod:`~fmu_ctrl.export.controller_xml3` for FMI 3.0) and the C variable table
(``controller_description.h`` / ``.c``), so value references, names, types and
start values cannot disagree between the XML and the binary.  The C sources
(``controller_fmu/src``: the equations, shared with the master's compiled path,
and the FMI glue; ``plant_fmu/src``: the FMI 2.0 glue and, for FMI 3.0, the
plant's FMI 3.0 layer over it) go into ``sources/`` of the FMU.

The deployment layer (:mod:`fmu_ctrl.controllers.deployment`, in C ``npid_deployment.c``)
is in every FMU, off unless the scenario has ``controller.deployment``; its
parameters default to that block's values.  The number of joints and of RBF
nodes are fixed by the scenario (they size the variables); everything else is
a settable parameter.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

from fmu_ctrl.builtin.build import (
    _export_flags,
    build_platform,
    fmi_headers,
    fmu_entries,
    write_zip,
)
from fmu_ctrl.builtin.c_sources import controller_sources, plant_sources
from fmu_ctrl.builtin.compile import compile_command, run_compiler
from fmu_ctrl.exceptions import InputError
from fmu_ctrl.export.controller_variables import (
    FMI3_TYPED_DEFINE,
    NUSSBAUM_KIND,
    ControllerKind,
    own_source_names,
    shared_source_names,
)
from fmu_ctrl.export.controller_xml import c_header, c_source, guid_of, model_description_xml
from fmu_ctrl.export.controller_xml3 import build_description_xml, model_description_xml3
from fmu_ctrl.files import replace_file
from fmu_ctrl.scenario.scenario import Scenario

#: The FMI versions the controller exports as (``export-controller --fmi-version``).
FMI_VERSIONS = (2, 3)


def check_fmi_version(fmi_version: int) -> int:
    """Return `fmi_version` if the controller exports as it, else raise InputError."""
    if fmi_version not in FMI_VERSIONS:
        versions = ", ".join(map(str, FMI_VERSIONS))
        raise InputError(f"no FMI version {fmi_version!r} for the controller FMU ({versions})")
    return fmi_version


def generated_files(
    scenario: Scenario, kind: ControllerKind = NUSSBAUM_KIND, fmi_version: int = 2
) -> dict[str, str]:
    """Name -> text of every file generated from the description for `fmi_version`."""
    if check_fmi_version(fmi_version) == 3:
        xml = model_description_xml3(scenario, kind)
        extra = {"buildDescription.xml": build_description_xml(kind)}
    else:
        xml, extra = model_description_xml(scenario, kind), {}
    return {
        "modelDescription.xml": xml,
        "controller_description.h": c_header(scenario, guid_of(xml), kind),
        "controller_description.c": c_source(scenario, kind),
        **extra,
    }


def hand_written_sources(kind: ControllerKind = NUSSBAUM_KIND, fmi_version: int = 2) -> list[Path]:
    """Return the hand-written C sources and headers that go into the FMU, sorted by name.

    Those of ``controller_fmu/src`` and the FMI glue shared with the plant FMUs
    (``plant_fmu/src``): each FMU ships every file it is built from.
    """
    own = [controller_sources().src / name for name in own_source_names(kind, fmi_version)]
    shared = [plant_sources().src / name for name in shared_source_names(fmi_version)]
    return sorted([*own, *shared], key=lambda p: p.name)


def export_controller(
    scenario: Scenario, output: Path, kind: ControllerKind = NUSSBAUM_KIND, fmi_version: int = 2
) -> Path:
    """Compile the scenario's controller FMU, write it to `output` (:func:`write_archive`).

    Parameters
    ----------
    scenario : Scenario
    output : pathlib.Path
        The ``.fmu`` file to write, and what is returned.
    kind : ControllerKind
        The scenario's controller FMU (``fmu_ctrl.export.switching_fmu.fmu_kind``).
    fmi_version : int
        2 or 3 (Co-Simulation either way).

    Raises
    ------
    InputError
        If `fmi_version` is neither 2 nor 3.
    BuildError
        If there is no C compiler or compilation fails.
    """
    files = generated_files(scenario, kind, fmi_version)
    platform_dir, suffix = build_platform(fmi_version)
    with tempfile.TemporaryDirectory(prefix="fmu-ctrl-export-") as tmp:
        folder = Path(tmp)
        for name, text in files.items():
            (folder / name).write_text(text)
        library = folder / f"{kind.identifier}{suffix}"
        _compile(folder, library, kind, fmi_version)
        generated = [folder / name for name in files if name != "modelDescription.xml"]
        sources = [*hand_written_sources(kind, fmi_version), *generated]
        entries = fmu_entries(folder / "modelDescription.xml", platform_dir, library, sources)
        return write_archive(output, entries)


def write_archive(output: Path, entries: dict[str, Path]) -> Path:
    """Write `entries` (name in the archive -> file) as the zip `output`; return its path.

    The parent directories are created, the zip is deterministic (``write_zip``) and
    written by the safe writer: the three exports (FMU, SSP, container) end here.
    """
    output = Path(output)
    output.parent.mkdir(parents=True, exist_ok=True)
    replace_file(output, lambda handle: write_zip(handle, entries))
    return output


def _compile(generated: Path, library: Path, kind: ControllerKind, fmi_version: int) -> None:
    """Compile the equations, the glue and the generated table into `library`.

    Through the one compile pipeline (:mod:`fmu_ctrl.builtin.compile`); FMI 3.0 adds its
    export list and the define that leaves Int32/Boolean to the controller's typed layer.
    """
    sources = [p for p in hand_written_sources(kind, fmi_version) if p.suffix == ".c"]
    sources.append(generated / "controller_description.c")
    includes = [fmi_headers(), controller_sources().src, plant_sources().src, generated]
    defines = [f"-D{FMI3_TYPED_DEFINE}"] if fmi_version == 3 else []
    link = [*_export_flags(generated, fmi_version), *defines]
    run_compiler("the controller FMU", compile_command(sources, library, includes, link))
