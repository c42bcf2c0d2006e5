"""Build the built-in plant FMUs from ``plant_fmu/``: compile, cache, zip.

Each built-in model is described once, in :mod:`fmu_ctrl.builtin.arm_catalogue`; from
that description :mod:`fmu_ctrl.builtin.codegen` generates ``modelDescription.xml``
and the C variable table (``model_description.h`` / ``model_description.c``).
The FMU is compiled by the one compile pipeline (:mod:`fmu_ctrl.builtin.compile`:
its flags and lock) with the system C compiler against the FMI 2.0 headers
that ship inside the installed fmpy package, and cached
(:func:`fmu_ctrl.builtin.c_sources.c_sources`: ``plant_fmu/build/`` of a checkout,
else the user's cache folder) keyed by a hash of everything that goes into it.
fmpy is located but never imported, because the plant modules (``preflight``,
``plant``) alone may import it.
"""

from __future__ import annotations

import hashlib
import importlib.util
import platform
import sys
import tempfile
import zipfile
from pathlib import Path
from typing import BinaryIO

from fmu_ctrl.builtin.arm_catalogue import BUILTIN_MODELS, MODEL_IDENTIFIER, ArmModel, arm_model
from fmu_ctrl.builtin.c_sources import plant_sources, read_sources
from fmu_ctrl.builtin.codegen import DEFAULT_MAX_INTERNAL_STEP, GLUE_SOURCES, generated_files
from fmu_ctrl.builtin.codegen_fmi3 import FMI3_GLUE_SOURCES, generated_files_fmi3
from fmu_ctrl.builtin.compile import (
    CFLAGS,
    LIBS,
    build_once,
    c_compiler,
    compile_command,
    run_compiler,
)
from fmu_ctrl.exceptions import BuildError, InputError
from fmu_ctrl.files import replace_file

__all__ = [
    "BUILTIN_MODELS",
    "DEFAULT_MAX_INTERNAL_STEP",
    "FMI_VERSIONS",
    "MODEL_IDENTIFIER",
    "build_platform",
    "build_plant",
    "builtin_plant_fmu",
    "c_compiler",
    "fmi_headers",
    "write_zip",
]


# A fixed timestamp makes the zip depend on content only.
_ZIP_DATE = (1980, 1, 1, 0, 0, 0)

#: The FMI versions the built-in plants are built for (``build-plant --fmi-version``).
FMI_VERSIONS = (2, 3)

#: FMI 3.0: the FMI 2.0 glue under the FMI 3.0 layer exports nothing (fmpy's
#: fmi2Functions.h marks fmi2* "default" visibility and ignores FMI2_FUNCTION_PREFIX), so
#: an importer sees fmi3* only and no other library's fmi2* can interpose on the layer's calls.
_FMI3_EXPORTS = "{ global: fmi3*; local: *; };\n"


def builtin_plant_fmu(model: str = MODEL_IDENTIFIER, fmi_version: int = 2) -> Path:
    """Return the path of an up-to-date built-in plant FMU, building it if needed.

    The FMU is cached as ``<build>/<model>-<hash12>.fmu`` (FMI 3.0:
    ``<model>-fmi3-<hash12>.fmu``; ``<build>``: :func:`plant_sources`), where the
    hash covers the C sources and headers, the generated model description
    and C variable table, and the compiler flags; any change to those yields
    a new file name and a rebuild.

    Parameters
    ----------
    model : str, optional
        One of :data:`BUILTIN_MODELS`; ``"TwoLinkArm"`` by default.
    fmi_version : int, optional
        2 (default) or 3 (:data:`FMI_VERSIONS`).

    Returns
    -------
    pathlib.Path
        Path of the built FMU.

    Raises
    ------
    InputError
        If `model` is not a built-in model.
    BuildError
        If the FMU has to be built and the build fails.
    """
    arm = arm_model(model)
    tag = "" if _fmi_version(fmi_version) == 2 else f"fmi{fmi_version}-"
    name = f"{arm.identifier}-{tag}{_input_hash(arm, fmi_version)[:12]}.fmu"
    target = plant_sources().build / name
    return build_once(target, lambda path: _build(arm, path, fmi_version))


def _fmi_version(fmi_version: int) -> int:
    """Return `fmi_version` if the built-in plants are built for it, else raise InputError."""
    if fmi_version not in FMI_VERSIONS:
        versions = ", ".join(map(str, FMI_VERSIONS))
        raise InputError(f"no FMI version {fmi_version!r} for the built-in plants ({versions})")
    return fmi_version


def build_plant(output: Path, model: str = MODEL_IDENTIFIER, fmi_version: int = 2) -> Path:
    """Compile a built-in plant and write the FMU (binary and sources) to `output`.

    The file is written under a temporary name in the same directory and
    moved into place at the end, so a half-built FMU never appears.

    Parameters
    ----------
    output : pathlib.Path
        Path of the ``.fmu`` file to write; parent directories are created.
    model : str, optional
        One of :data:`BUILTIN_MODELS`; ``"TwoLinkArm"`` by default.
    fmi_version : int, optional
        2 (default) or 3: the FMI 3.0 FMU is the same equations and FMI 2.0 glue
        under the FMI 3.0 layer (``plant_fmu/src/fmi3_glue.h``).

    Returns
    -------
    pathlib.Path
        `output`, the FMU written (binary and sources).

    Raises
    ------
    InputError
        If `model` is not a built-in model or `fmi_version` not one of :data:`FMI_VERSIONS`.
    BuildError
        If no C compiler is found or compilation fails.
    """
    return _build(arm_model(model), Path(output), _fmi_version(fmi_version))


def _build(arm: ArmModel, output: Path, fmi_version: int = 2) -> Path:
    """Generate, compile and zip `arm` into `output` (atomically)."""
    platform_dir, suffix = build_platform(fmi_version)
    output.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="fmu-build-") as tmp:
        generated = _write_generated(arm, Path(tmp) / "generated", fmi_version)
        library = Path(tmp) / f"{arm.identifier}{suffix}"
        _compile(arm, generated, library, fmi_version)
        sources = [*_source_files(arm, fmi_version), *_generated_sources(generated)]
        entries = fmu_entries(generated / "modelDescription.xml", platform_dir, library, sources)
        if fmi_version == 3:
            entries["sources/buildDescription.xml"] = generated / "buildDescription.xml"
        replace_file(output, lambda handle: write_zip(handle, entries))
    return output


def _source_files(arm: ArmModel, fmi_version: int = 2) -> list[Path]:
    """Hand-written C sources and headers of `arm`, sorted by name."""
    src = plant_sources().src
    names = {*GLUE_SOURCES, *arm.equations, *(FMI3_GLUE_SOURCES if fmi_version == 3 else ())}
    return sorted((src / name for name in names), key=lambda p: p.name)


def _generated_sources(folder: Path) -> list[Path]:
    """Return the generated C files in `folder`, sorted by name."""
    return sorted([*folder.glob("*.c"), *folder.glob("*.h")], key=lambda p: p.name)


def _generated(arm: ArmModel, fmi_version: int) -> dict[str, str]:
    """Name -> text of the files generated for `arm` and `fmi_version`."""
    return generated_files_fmi3(arm) if fmi_version == 3 else generated_files(arm)


def _write_generated(arm: ArmModel, folder: Path, fmi_version: int = 2) -> Path:
    """Write the generated files of `arm` into `folder` and return it."""
    folder.mkdir(parents=True, exist_ok=True)
    for name, text in _generated(arm, fmi_version).items():
        (folder / name).write_text(text)
    return folder


def _input_hash(arm: ArmModel, fmi_version: int = 2) -> str:
    """SHA-256 over every build input: flags, generated files, sources (names and bytes)."""
    digest = hashlib.sha256()
    digest.update(" ".join(CFLAGS + LIBS).encode())
    if fmi_version != 2:
        digest.update(f"fmi{fmi_version} {_FMI3_EXPORTS}".encode())
    files = {name: text.encode() for name, text in _generated(arm, fmi_version).items()}
    files |= {p.name: data for p, data in read_sources(_source_files(arm, fmi_version)).items()}
    for name in sorted(files):
        # Length-prefix name and content so two file sets cannot collide by
        # shifting bytes from one file into the next.
        for chunk in (name.encode(), files[name]):
            digest.update(len(chunk).to_bytes(8, "little"))
            digest.update(chunk)
    return digest.hexdigest()


def build_platform(fmi_version: int = 2) -> tuple[str, str]:
    """Return the binaries folder and library suffix to build for on this machine.

    Shared by every FMU and library the project compiles (plant, controller FMU,
    the compiled controller).

    Parameters
    ----------
    fmi_version : int, optional
        2: FMI 2.0's folder (``linux64``); 3: FMI 3.0's platform tuple (``x86_64-linux``).

    Returns
    -------
    (str, str)
        E.g. ``("linux64", ".so")`` or ``("x86_64-linux", ".so")``.

    Raises
    ------
    BuildError
        On a platform the project does not build for.
    """
    is_64 = sys.maxsize > 2**32
    machine = {"amd64": "x86_64", "arm64": "aarch64"}.get(
        platform.machine().lower(), platform.machine().lower()
    )
    if sys.platform.startswith("linux") and is_64:
        return ("linux64" if fmi_version == 2 else f"{machine}-linux"), ".so"
    if sys.platform == "darwin" and is_64:
        return ("darwin64" if fmi_version == 2 else f"{machine}-darwin"), ".dylib"
    raise BuildError(
        f"building the plant FMU is not supported on {sys.platform}/{platform.machine()}"
    )


def fmi_headers() -> Path:
    """Return the folder with the FMI 2.0 headers inside the installed fmpy package (not imported).

    Raises
    ------
    BuildError
        Without fmpy or its headers.
    """
    spec = importlib.util.find_spec("fmpy")
    if spec is None or not spec.submodule_search_locations:
        raise BuildError("fmpy is not installed: it provides the FMI 2.0 headers (c-code)")
    headers = Path(list(spec.submodule_search_locations)[0]) / "c-code"
    if not (headers / "fmi2Functions.h").is_file():
        raise BuildError(f"FMI 2.0 headers not found in {headers}")
    return headers


def _export_flags(generated: Path, fmi_version: int) -> list[str]:
    """Linker flags exporting the fmi3* functions alone (FMI 3.0; none for FMI 2.0)."""
    if fmi_version == 2:
        return []
    if sys.platform == "darwin":
        return ["-Wl,-exported_symbol,_fmi3*"]
    script = generated / "fmi3_exports.map"
    script.write_text(_FMI3_EXPORTS)
    return [f"-Wl,--version-script={script}"]


def _compile_command(
    arm: ArmModel, generated: Path, library: Path, fmi_version: int = 2
) -> list[str]:
    """Return the command compiling `arm` (generated files in `generated`) into `library`."""
    sources = [
        p
        for p in [*_source_files(arm, fmi_version), *_generated_sources(generated)]
        if p.suffix == ".c"
    ]
    includes = [fmi_headers(), plant_sources().src, generated]
    return compile_command(sources, library, includes, _export_flags(generated, fmi_version))


def _compile(arm: ArmModel, generated: Path, library: Path, fmi_version: int = 2) -> None:
    """Compile and link the sources of `arm` into the shared `library`."""
    run_compiler(arm.identifier, _compile_command(arm, generated, library, fmi_version))


def fmu_entries(
    description: Path, platform_dir: str, library: Path, sources: list[Path]
) -> dict[str, Path]:
    """Return an FMU's archive entries: the description, the binary, the sources by name."""
    entries = {
        "modelDescription.xml": description,
        f"binaries/{platform_dir}/{library.name}": library,
    }
    entries.update({f"sources/{path.name}": path for path in sources})
    return entries


def write_zip(path: Path | BinaryIO, entries: dict[str, Path]) -> None:
    """Write a deterministic zip (an FMU, an SSP): sorted entries, fixed timestamps and modes.

    Parameters
    ----------
    path : pathlib.Path or binary file
        The archive to write (a file of :func:`fmu_ctrl.files.replace_file`).
    entries : dict
        Name in the archive -> file to store.
    """
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        for name in sorted(entries):
            info = zipfile.ZipInfo(name, date_time=_ZIP_DATE)
            info.compress_type = zipfile.ZIP_DEFLATED
            mode = 0o755 if name.startswith("binaries/") else 0o644
            info.external_attr = (0o100000 | mode) << 16
            archive.writestr(info, entries[name].read_bytes())
