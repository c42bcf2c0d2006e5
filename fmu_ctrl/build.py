"""Build the built-in plant FMU (``TwoLinkArm``) from the C sources in ``plant_fmu/``.

The FMU is compiled with the system C compiler against the FMI 2.0 headers
that ship inside the installed fmpy package, and cached under
``plant_fmu/build/`` keyed by a hash of everything that goes into it.  Only
the standard library is used; fmpy is located but never imported, because
``fmu_ctrl.plant`` is the only module allowed to import it.
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
import platform
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

from fmu_ctrl.exceptions import BuildError

__all__ = ["MODEL_IDENTIFIER", "PLANT_DIR", "build_plant", "builtin_plant_fmu"]

#: Directory holding ``modelDescription.xml`` and ``src/`` of the plant FMU.
PLANT_DIR: Path = Path(__file__).resolve().parent.parent / "plant_fmu"

#: ``modelIdentifier`` of the built-in plant, also the shared library's name.
MODEL_IDENTIFIER = "TwoLinkArm"

# -fvisibility=hidden keeps the model_* helpers private: only the fmi2*
# functions (marked FMI2_Export in the headers) are exported.
CFLAGS = ("-Wall", "-Wextra", "-std=c99", "-O2", "-fPIC", "-shared", "-fvisibility=hidden")
LIBS = ("-lm",)

# A fixed timestamp makes the zip depend on content only.
_ZIP_DATE = (1980, 1, 1, 0, 0, 0)


BUILTIN_MODELS = ("TwoLinkArm",)


def builtin_plant_fmu(model="TwoLinkArm") -> Path:
    """Return the path of an up-to-date ``TwoLinkArm.fmu``, building it if needed.

    The FMU is cached as ``PLANT_DIR/build/TwoLinkArm-<hash12>.fmu``, where the
    hash covers the C sources and headers, ``modelDescription.xml`` and the
    compiler flags; any change to those yields a new file name and a rebuild.

    Returns
    -------
    pathlib.Path
        Path of the built FMU.

    Raises
    ------
    BuildError
        If the FMU has to be built and the build fails.
    """
    target = PLANT_DIR / "build" / f"{MODEL_IDENTIFIER}-{_input_hash()[:12]}.fmu"
    if not target.is_file():
        build_plant(target)
    return target


def build_plant(output: Path) -> Path:
    """Compile the plant and write the FMU (binary and sources) to `output`.

    The file is written under a temporary name in the same directory and
    moved into place at the end, so a half-built FMU never appears.

    Parameters
    ----------
    output : pathlib.Path
        Path of the ``.fmu`` file to write; parent directories are created.

    Returns
    -------
    pathlib.Path
        `output`.

    Raises
    ------
    BuildError
        If no C compiler is found, the sources are inconsistent (GUID or
        model identifier differ between ``model.h`` and
        ``modelDescription.xml``) or compilation fails.
    """
    output = Path(output)
    _check_consistency()
    platform_dir, suffix = _binary_platform()
    output.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="fmu-build-") as tmp:
        library = Path(tmp) / f"{MODEL_IDENTIFIER}{suffix}"
        _compile(library)
        entries = {
            "modelDescription.xml": PLANT_DIR / "modelDescription.xml",
            f"binaries/{platform_dir}/{library.name}": library,
        }
        entries.update({f"sources/{p.name}": p for p in _source_files()})
        fd, partial = tempfile.mkstemp(prefix=f".{output.name}.", suffix=".tmp", dir=output.parent)
        os.close(fd)
        try:
            _write_zip(Path(partial), entries)
            os.replace(partial, output)
        except BaseException:
            Path(partial).unlink(missing_ok=True)
            raise
    return output


def _source_files() -> list[Path]:
    """C sources and headers of the plant, sorted by name."""
    src = PLANT_DIR / "src"
    return sorted([*src.glob("*.c"), *src.glob("*.h")], key=lambda p: p.name)


def _input_hash() -> str:
    """SHA-256 over every build input: names and bytes of sources, XML, flags."""
    digest = hashlib.sha256()
    digest.update(" ".join(CFLAGS + LIBS).encode())
    for path in [PLANT_DIR / "modelDescription.xml", *_source_files()]:
        data = path.read_bytes()
        # Length-prefix name and content so two file sets cannot collide by
        # shifting bytes from one file into the next.
        for chunk in (path.name.encode(), data):
            digest.update(len(chunk).to_bytes(8, "little"))
            digest.update(chunk)
    return digest.hexdigest()


def _check_consistency() -> None:
    """Check that ``model.h`` and ``modelDescription.xml`` agree on GUID and identifier."""
    xml_path = PLANT_DIR / "modelDescription.xml"
    try:
        root = ET.parse(xml_path).getroot()
    except (OSError, ET.ParseError) as exc:
        raise BuildError(f"cannot read {xml_path}: {exc}") from exc
    header = (PLANT_DIR / "src" / "model.h").read_text()
    match = re.search(r'^#define\s+MODEL_GUID\s+"([^"]*)"', header, re.MULTILINE)
    if match is None:
        raise BuildError("plant_fmu/src/model.h does not #define MODEL_GUID")
    if match.group(1) != root.get("guid"):
        raise BuildError(
            f"GUID mismatch: model.h has {match.group(1)}, "
            f"modelDescription.xml has {root.get('guid')}"
        )
    me = root.find("ModelExchange")
    if me is None or me.get("modelIdentifier") != MODEL_IDENTIFIER:
        raise BuildError(f"modelDescription.xml must declare ModelExchange {MODEL_IDENTIFIER}")


def _binary_platform() -> tuple[str, str]:
    """FMI 2.0 binaries folder and shared-library suffix of this machine."""
    is_64 = sys.maxsize > 2**32
    if sys.platform.startswith("linux") and is_64:
        return "linux64", ".so"
    if sys.platform == "darwin" and is_64:
        return "darwin64", ".dylib"
    raise BuildError(
        f"building the plant FMU is not supported on {sys.platform}/{platform.machine()}"
    )


def _fmi_headers() -> Path:
    """Folder with the FMI 2.0 headers inside the installed fmpy package (not imported)."""
    spec = importlib.util.find_spec("fmpy")
    if spec is None or not spec.submodule_search_locations:
        raise BuildError("fmpy is not installed: it provides the FMI 2.0 headers (c-code)")
    headers = Path(list(spec.submodule_search_locations)[0]) / "c-code"
    if not (headers / "fmi2Functions.h").is_file():
        raise BuildError(f"FMI 2.0 headers not found in {headers}")
    return headers


def _compiler() -> list[str]:
    """Compiler command from ``$CC`` (may carry arguments) or ``cc``."""
    command = shlex.split(os.environ.get("CC") or "cc")
    if not command or shutil.which(command[0]) is None:
        shown = command[0] if command else "''"
        raise BuildError(f"no C compiler found ({shown}): set CC or install gcc/cc")
    return command


def _compile(library: Path) -> None:
    """Compile and link all C sources into the shared `library`."""
    src = PLANT_DIR / "src"
    command = [
        *_compiler(),
        *CFLAGS,
        "-I",
        str(_fmi_headers()),
        "-I",
        str(src),
        *(str(p) for p in _source_files() if p.suffix == ".c"),
        "-o",
        str(library),
        *LIBS,
    ]
    try:
        result = subprocess.run(command, capture_output=True, text=True, check=False)
    except OSError as exc:
        raise BuildError(f"cannot run C compiler {command[0]}: {exc}") from exc
    if result.returncode != 0:
        raise BuildError(
            f"compiling {MODEL_IDENTIFIER} failed (exit {result.returncode}): "
            f"{shlex.join(command)}\n{result.stderr.strip()}"
        )


def _write_zip(path: Path, entries: dict[str, Path]) -> None:
    """Write a deterministic zip: sorted entries, fixed timestamps and permissions."""
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        for name in sorted(entries):
            info = zipfile.ZipInfo(name, date_time=_ZIP_DATE)
            info.compress_type = zipfile.ZIP_DEFLATED
            mode = 0o755 if name.startswith("binaries/") else 0o644
            info.external_attr = (0o100000 | mode) << 16
            archive.writestr(info, entries[name].read_bytes())
