"""Source-only FMUs: compiling the C sources an FMU ships into the user's cache, on request.

FMI lets an FMU ship ``sources/`` instead of (or beside) a binary.  Such an FMU
is refused unless the scenario says ``plant.compile_sources: true`` (or
``simulate --compile-sources``): compiling is running a foreign build, so it is
opt-in.  With it, :func:`compiled_libraries` compiles the declared source
files with the system C compiler (``$CC`` or ``cc``, as the built-in plant)
against the FMI headers of the installed fmpy, once per FMU file: the library
is cached under :func:`cache_dir` by the FMU's sha256 and the compile command,
and :class:`fmu_ctrl.fmu.plant.PlantFMU` copies it into the extracted FMU.

What is compiled is what the FMU declares: FMI 2.0, the ``<SourceFiles>`` of
``modelDescription.xml``; FMI 3.0, ``sources/buildDescription.xml`` (source
files, include directories, preprocessor definitions, language), both as
fmpy reads them.  fmpy's own ``fmpy.build.build_platform_binary`` is not used:
it needs CMake, and given a relative extraction folder it writes source paths
relative to that folder into the CMake cache, which CMake resolves against
fmpy's ``c-code`` folder instead ("No SOURCES given to target"); it also links
without the maths library.
"""

from __future__ import annotations

import hashlib
import os
import shlex
import subprocess
import tempfile
import zipfile
from pathlib import Path, PurePosixPath

from fmpy.model_description import ModelDescription

from fmu_ctrl.builtin.c_sources import CACHE_ENV as CACHE_ENV  # re-exported
from fmu_ctrl.builtin.c_sources import cache_dir
from fmu_ctrl.exceptions import FmuError
from fmu_ctrl.fmu.archive import binary_platform

#: Flags of every source build; the FMU's own language, definitions and include folders
#: come on top.  No -fvisibility=hidden: a vendor's copy of the FMI headers may not
#: mark its functions for export.
CFLAGS = ("-O2", "-fPIC", "-shared")
LIBS = ("-lm",)

#: FMI 3.0 buildDescription languages the C compiler takes as -std.
C_STANDARDS = {"C89": "c89", "C90": "c90", "C99": "c99", "C11": "c11", "C17": "c17"}

#: Characters of the compiler's first error line quoted in the one-line message.
QUOTED_ERROR = 300


def compiled_libraries(path: Path, description: ModelDescription, sha256: str) -> dict[str, Path]:
    """Return the library compiled from an FMU's sources for each model identifier.

    Compiled on first use into :func:`cache_dir` (atomically: a half-written
    library never appears), then reused for the same FMU file and compiler.

    Parameters
    ----------
    path : Path
        The FMU file, its archive checked (:func:`fmu_ctrl.fmu.archive.check_fmu_archive`).
    description : ModelDescription
        Its model description, as fmpy read it (with its build configurations).
    sha256 : str
        The file's hash: the cache key.

    Returns
    -------
    dict of str to Path
        Model identifier -> shared library for this platform.

    Raises
    ------
    FmuError
        One line naming the FMU and ``plant.compile_sources``: nothing to
        compile, a declared file missing, no compiler, or the compile failing.
    """
    from fmu_ctrl.builtin.build import fmi_headers
    from fmu_ctrl.builtin.compile import build_once, c_compiler

    configurations = {c.modelIdentifier: c for c in description.buildConfigurations}
    if not configurations:
        where = (
            "sources/buildDescription.xml"
            if description.fmiVersion.startswith("3.")
            else "<SourceFiles> in modelDescription.xml"
        )
        raise _refused(path, f"declares no source files to compile ({where})")
    platform, suffix = binary_platform(description.fmiVersion)
    try:
        compiler = c_compiler()
        headers = fmi_headers()
    except Exception as exc:  # BuildError: no compiler or no fmpy headers
        raise _refused(path, str(exc)) from None
    libraries = {}
    for identifier, configuration in configurations.items():
        key = hashlib.sha256(
            " ".join([sha256, identifier, *compiler, *CFLAGS, *LIBS]).encode()
        ).hexdigest()[:16]
        target = cache_dir() / "compiled" / key / platform / f"{identifier}{suffix}"
        # The one cache discipline of every build (builtin/compile.py): lock, check, build.
        libraries[identifier] = build_once(
            target, lambda t, c=configuration: _compile(path, c, compiler, headers, t)
        )
    return libraries


def _refused(path: Path, why: str) -> FmuError:
    return FmuError(f"{path}: plant.compile_sources: {why}")


def _compile(path: Path, configuration: object, compiler: list[str], headers: Path, target: Path):
    """Extract the FMU's sources, compile them into `target` (atomically), keep the log."""
    target.parent.mkdir(parents=True, exist_ok=True)
    log = target.with_suffix(".log")
    with tempfile.TemporaryDirectory(prefix="fmu-sources-") as tmp:
        sources = Path(tmp) / "sources"
        with zipfile.ZipFile(path) as archive:  # checked safe by the archive check
            for info in archive.infolist():
                if info.filename.startswith("sources/") and not info.is_dir():
                    archive.extract(info, tmp)
        command = [*compiler, *CFLAGS]
        file_sets = getattr(configuration, "sourceFileSets", [])
        files: list[Path] = []
        for file_set in file_sets:
            language = (file_set.language or "").upper()
            if language in C_STANDARDS:
                command.append(f"-std={C_STANDARDS[language]}")
            for definition in file_set.preprocessorDefinitions:
                value = "" if definition.value is None else f"={definition.value}"
                command.append(f"-D{definition.name}{value}")
            for folder in file_set.includeDirectories:
                command += ["-I", str(_inside(path, sources, folder, "include directory"))]
            files += [_inside(path, sources, name, "source file") for name in file_set.sourceFiles]
        missing = [f for f in files if not f.is_file()]
        if missing:
            name = missing[0].relative_to(sources).as_posix()
            raise _refused(path, f"sources/{name} is declared but not in the FMU")
        partial = target.with_name(f".{target.name}.{os.getpid()}.tmp")
        command += ["-I", str(sources), "-I", str(headers), *map(str, files), "-o", str(partial)]
        command += list(LIBS)
        try:
            result = subprocess.run(command, capture_output=True, text=True, cwd=tmp, check=False)
        except OSError as exc:
            raise _refused(path, f"cannot run the C compiler {command[0]}: {exc}") from None
        log.write_text(f"{shlex.join(command)}\n{result.stdout}{result.stderr}")
        if result.returncode != 0:
            partial.unlink(missing_ok=True)
            first = next(
                (line for line in result.stderr.splitlines() if "error" in line),
                result.stderr.strip().splitlines()[0] if result.stderr.strip() else "",
            ).replace(str(sources) + os.sep, "sources/")
            raise _refused(
                path, f"compiling the FMU's sources failed (exit {result.returncode}): "
                f"{first[:QUOTED_ERROR]}; the compiler's output is in {log}",
            )  # fmt: skip
        os.replace(partial, target)


def _inside(path: Path, sources: Path, name: str, what: str) -> Path:
    """Return ``sources/<name>``, refusing a name that leaves the sources folder."""
    relative = PurePosixPath(name)
    if relative.is_absolute() or ".." in relative.parts or "\\" in name:
        raise _refused(path, f"{what} {name!r} is outside sources/")
    return sources / relative
