"""Check an FMU archive before anything in it is extracted, parsed by lxml or loaded.

An FMU is a zip file, and a vendor's zip is untrusted input.  Before
:mod:`fmu_ctrl.fmu.plant` hands the file to fmpy, :func:`check_fmu_archive` refuses:

- a path that is not a file, or a file that is not a zip archive;
- entry names that could land outside the extraction folder: a ``..``
  component, an absolute path, a drive letter or device (``C:``), a backslash
  (a separator on Windows); symbolic-link entries; duplicates.
  (fmpy's ``extract`` refuses backslashes, colons and a leading slash, but
  lets ``zipfile`` silently strip ``..``, which hides a malicious archive
  instead of reporting it);
- an archive that unpacks to more than ``limits.max_fmu_unpacked_mib`` or
  holds more than ``limits.max_fmu_entries`` entries (a zip bomb: a few MB
  of zeros that extract to gigabytes), judged from the sizes the archive
  declares, before anything is read (extraction never writes more than the
  declared size of an entry: Python's ``zipfile`` stops there);
- names the file system cannot hold: a component longer than 255 bytes, a
  path longer than :data:`MAX_PATH_BYTES`, a name that is both a file and a
  folder (``resources`` and ``resources/x``);
- a missing ``modelDescription.xml``, one larger than :data:`MAX_XML_BYTES`, one
  that is not well-formed, and one with a document type declaration.  Any DTD
  is refused: it is the carrier of external entities (XXE) and of entity
  expansion bombs, and no FMI 2.0 model description needs one.  The installed
  fmpy parses with lxml, whose default parser (lxml >= 5) does not fetch
  external entities but does expand internal ones; with an external entity
  it fails with a bare "Entity 'x' not defined".  Here the stdlib expat parser
  stops at the ``<!DOCTYPE`` itself, before any entity is declared or expanded;
- a ``modelIdentifier`` that is not a C identifier (fmpy builds the library's
  path from it, so ``../x`` would load a file from outside the FMU);
- an FMU without a binary for this platform for any of the interfaces
  (model exchange, co-simulation) it declares: FMI 2.0's ``binaries/linux64``,
  FMI 3.0's platform tuple ``binaries/x86_64-linux``, as its ``fmiVersion`` says.
  An FMU that ships C sources instead passes only when the caller allows it
  (``plant.compile_sources``, :mod:`fmu_ctrl.fmu.sources` compiles them); the
  refusal names that key.

Only the standard library is used; fmpy is never imported here.
"""

import platform
import re
import stat
import sys
import xml.parsers.expat
import zipfile
from dataclasses import dataclass
from pathlib import Path, PurePosixPath

from fmu_ctrl.exceptions import FmuError

MODEL_DESCRIPTION = "modelDescription.xml"

#: Largest modelDescription.xml read, so a zip bomb cannot exhaust memory.
MAX_XML_BYTES = 64 * 1024 * 1024

INTERFACES = ("ModelExchange", "CoSimulation")

#: Longest entry name component and whole entry name, in bytes (Linux NAME_MAX, a safe path).
MAX_NAME_BYTES = 255
MAX_PATH_BYTES = 1024

MIB = 1 << 20

#: How the compile of a source-only FMU is asked for, for messages.
COMPILE_SOURCES_HINT = "plant.compile_sources: true or simulate --compile-sources"


@dataclass(frozen=True)
class ArchiveLimits:
    """How large an FMU archive may unpack (``simulation.limits``, ``--max-fmu-*``).

    Attributes
    ----------
    max_unpacked_mib : float
        Sum of the entries' uncompressed sizes, MiB.
    max_entries : int
        Number of entries.
    """

    max_unpacked_mib: float = 1024.0
    max_entries: int = 10000


#: FMI 2.0 requires the modelIdentifier to be a valid C function-name prefix.
C_IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


@dataclass(frozen=True)
class ArchiveFacts:
    """What the archive check learnt about an FMU, for the caller's messages.

    Attributes
    ----------
    model_name, guid : str
        Attributes of ``fmiModelDescription``.
    model_identifiers : dict of str to str
        ``modelIdentifier`` per declared interface (``"ModelExchange"``...).
    binaries : tuple of str
        Interfaces whose shared library for this platform is in the archive.
    sources : bool
        Whether the archive holds C or C++ sources (``sources/*.c`` ...).
    fmi_version : str
        ``fmiVersion`` of the model description.
    """

    model_name: str
    guid: str
    model_identifiers: dict[str, str]
    binaries: tuple[str, ...]
    sources: bool = False
    fmi_version: str = ""


#: FMI 3.0 platform tuples' architecture names, by ``platform.machine()`` (lower case).
FMI3_ARCHITECTURES = {
    "x86_64": "x86_64", "amd64": "x86_64", "aarch64": "aarch64", "arm64": "aarch64",
    "i386": "x86", "i686": "x86", "x86": "x86",
}  # fmt: skip


def binary_platform(fmi_version: str = "2.0") -> tuple[str, str]:
    """Return the ``binaries/`` folder name and library suffix of this machine.

    Parameters
    ----------
    fmi_version : str, optional
        The FMU's ``fmiVersion``: FMI 2.0's folder names (``linux64``), or, for
        ``"3.0"``, FMI 3.0's platform tuples ``<arch>-<system>`` (``x86_64-linux``).

    Returns
    -------
    tuple of str
        E.g. ``("linux64", ".so")`` or ``("x86_64-linux", ".so")``.
    """
    bits = "64" if sys.maxsize > 2**32 else "32"
    if fmi_version.startswith("3."):
        machine = platform.machine().lower()
        arch = FMI3_ARCHITECTURES.get(machine, machine)
        if arch == "x86_64" and bits == "32":
            arch = "x86"
        system, suffix = (
            ("linux", ".so") if sys.platform.startswith("linux")
            else ("darwin", ".dylib") if sys.platform == "darwin"
            else ("windows", ".dll") if sys.platform.startswith("win")
            else (sys.platform, ".so")
        )  # fmt: skip
        return f"{arch}-{system}", suffix
    if sys.platform.startswith("linux"):
        return f"linux{bits}", ".so"
    if sys.platform == "darwin":
        return f"darwin{bits}", ".dylib"
    if sys.platform.startswith("win"):
        return f"win{bits}", ".dll"
    return f"{sys.platform}{bits}", ".so"


def check_fmu_archive(
    path: str | Path, limits: ArchiveLimits | None = None, sources_will_do: bool = False
) -> ArchiveFacts:
    """Refuse an FMU file that is unsafe to extract or cannot run here.

    Parameters
    ----------
    path : str or Path
        The ``.fmu`` file.
    limits : ArchiveLimits, optional
        Size bounds; the defaults when omitted.
    sources_will_do : bool, optional
        Accept an FMU without a binary for this platform if it ships sources
        (``plant.compile_sources``; ``inspect``, which runs nothing).

    Returns
    -------
    ArchiveFacts

    Raises
    ------
    FmuError
        One line, ``"<path>: not a usable FMU: <reason>"``; nothing has been
        extracted when it is raised.
    """
    path = Path(path)
    if not path.is_file():
        raise unusable(path, "not a file")
    try:
        with zipfile.ZipFile(path) as archive:
            entries = archive.infolist()
            refuse_oversized(path, entries, limits or ArchiveLimits())
            for info in entries:
                reason = unsafe_entry_reason(info)
                if reason:
                    raise unusable(path, f"unsafe entry {info.filename!r}: {reason}")
            refuse_duplicates(path, entries)
            refuse_file_and_folder(path, entries)
            root, identifiers = model_identifiers(path, read_model_description_bytes(path, archive))
    except zipfile.BadZipFile as exc:
        raise unusable(path, f"not a zip archive ({exc})") from None
    except OSError as exc:
        raise unusable(path, f"cannot read: {exc.strerror or exc}") from None
    names = {info.filename for info in entries}
    version = root.get("fmiVersion", "")
    sources = any(
        n.startswith("sources/") and n.endswith((".c", ".cc", ".cpp", ".cxx")) for n in names
    )
    return ArchiveFacts(
        model_name=root.get("modelName", ""),
        # FMI 3.0 calls the GUID the instantiation token
        guid=root.get("guid", "") or root.get("instantiationToken", ""),
        model_identifiers=identifiers,
        binaries=interfaces_with_binaries(
            path, identifiers, names, version, sources and sources_will_do, sources
        ),
        sources=sources,
        fmi_version=version,
    )


def refuse_oversized(path: Path, entries: list[zipfile.ZipInfo], limits: ArchiveLimits) -> None:
    """Refuse a zip bomb by what the archive declares, before anything is read."""
    if len(entries) > limits.max_entries:
        raise unusable(
            path, f"has {len(entries)} entries, more than limits.max_fmu_entries = "
            f"{limits.max_entries:g} (raise it in simulation.limits or with --max-fmu-entries)",
        )  # fmt: skip
    total = sum(info.file_size for info in entries)
    if total > limits.max_unpacked_mib * MIB:
        raise unusable(
            path, f"unpacks to {total / MIB:.4g} MiB, more than limits.max_fmu_unpacked_mib = "
            f"{limits.max_unpacked_mib:g} (raise it in simulation.limits or with --max-fmu-size)",
        )  # fmt: skip


def refuse_file_and_folder(path: Path, entries: list[zipfile.ZipInfo]) -> None:
    """Refuse a name that is a file in one entry and a folder in another: it cannot extract."""
    files = {info.filename for info in entries if not info.is_dir()}
    for info in entries:
        parts = PurePosixPath(info.filename).parts
        # A folder entry ("x/") names its own folder too: "x" as a file cannot be both.
        for depth in range(1, len(parts) + info.is_dir()):
            folder = "/".join(parts[:depth])
            if folder in files:
                what = "a folder entry" if folder == info.filename.rstrip("/") else "the folder of"
                raise unusable(path, f"{folder!r} is a file and also {what} {info.filename!r}")


def unusable(path: Path, reason: str) -> FmuError:
    """Return the one-line error for an FMU that cannot be used."""
    return FmuError(f"{path}: not a usable FMU: {reason}")


def unsafe_entry_reason(info: zipfile.ZipInfo) -> str:
    """Return why a zip entry could escape the extraction folder, or ``""``.

    Parameters
    ----------
    info : zipfile.ZipInfo

    Returns
    -------
    str
    """
    name = info.filename
    if "\\" in name:
        return "backslash in the name"
    if name.startswith("/"):
        return "absolute path"
    if ":" in name:
        return "drive letter or device in the name"
    if ".." in PurePosixPath(name).parts:
        return "parent-directory component '..'"
    if len(name.encode("utf-8")) > MAX_PATH_BYTES:
        return f"name longer than {MAX_PATH_BYTES} bytes"
    if any(len(part.encode("utf-8")) > MAX_NAME_BYTES for part in PurePosixPath(name).parts):
        return f"a name component longer than {MAX_NAME_BYTES} bytes"
    if any(ord(c) < 0x20 or ord(c) == 0x7F for c in name):
        return "control character in the name"
    # The creating system's Unix mode lives in the high 16 bits of external_attr.
    if stat.S_ISLNK(info.external_attr >> 16):
        return "symbolic link"
    return ""


def refuse_duplicates(path: Path, entries: list[zipfile.ZipInfo]) -> None:
    """Refuse two entries of one name: which one a tool reads or extracts differs."""
    seen: set[str] = set()
    for info in entries:
        if info.filename in seen:
            raise unusable(path, f"duplicate entry {info.filename!r}")
        seen.add(info.filename)


def read_model_description_bytes(path: Path, archive: zipfile.ZipFile) -> bytes:
    """Return the bytes of modelDescription.xml, bounded by :data:`MAX_XML_BYTES`."""
    try:
        info = archive.getinfo(MODEL_DESCRIPTION)
    except KeyError:
        raise unusable(path, f"{MODEL_DESCRIPTION} is missing") from None
    if info.file_size > MAX_XML_BYTES:
        raise unusable(path, f"{MODEL_DESCRIPTION} is larger than {MAX_XML_BYTES >> 20} MiB")
    with archive.open(info) as handle:
        # Read one byte more than allowed: the size in the header may lie.
        data = handle.read(MAX_XML_BYTES + 1)
    if len(data) > MAX_XML_BYTES:
        raise unusable(path, f"{MODEL_DESCRIPTION} is larger than {MAX_XML_BYTES >> 20} MiB")
    return data


class _DoctypeFound(Exception):
    """Raised from inside expat to stop at a document type declaration."""


def model_identifiers(path: Path, xml_bytes: bytes) -> tuple[dict[str, str], dict[str, str]]:
    """Parse modelDescription.xml with expat; return root attributes and identifiers.

    Parameters
    ----------
    path : Path
        FMU file, for messages.
    xml_bytes : bytes
        The model description.

    Returns
    -------
    root : dict of str to str
        Attributes of the root element.
    identifiers : dict of str to str
        ``modelIdentifier`` per declared interface.

    Raises
    ------
    FmuError
        For a DTD, malformed XML, or no interface declared.
    """
    root, found = interface_elements(path, xml_bytes)
    if not found:
        raise unusable(path, f"{MODEL_DESCRIPTION} declares neither ModelExchange nor CoSimulation")
    for kind, identifier in found.items():
        # fmpy joins the identifier into the library's path: "../x" would load a foreign file.
        if not C_IDENTIFIER.fullmatch(identifier):
            raise unusable(path, f"{kind} modelIdentifier {identifier!r} is not a C identifier")
    return root, found


def interface_elements(path: Path, xml_bytes: bytes) -> tuple[dict[str, str], dict[str, str]]:
    """Return the root's attributes and each interface's ``modelIdentifier``, read by expat.

    A document type declaration is refused before any entity is expanded.

    Raises
    ------
    FmuError
        For a DTD or malformed XML.
    """
    root: dict[str, str] = {}
    found: dict[str, str] = {}
    depth = 0
    parser = xml.parsers.expat.ParserCreate()

    def refuse_doctype(*_: object) -> None:
        raise _DoctypeFound

    def start(name: str, attributes: dict[str, str]) -> None:
        nonlocal depth
        depth += 1
        if depth == 1:
            root.update(attributes)
        # Interfaces are direct children of fmiModelDescription (depth 2).
        if depth == 2 and name in INTERFACES:
            found[name] = attributes.get("modelIdentifier", "")

    def end(_name: str) -> None:
        nonlocal depth
        depth -= 1

    parser.StartDoctypeDeclHandler = refuse_doctype
    parser.EntityDeclHandler = refuse_doctype
    parser.StartElementHandler = start
    parser.EndElementHandler = end
    try:
        parser.Parse(xml_bytes, True)
    except _DoctypeFound:
        raise unusable(
            path, f"{MODEL_DESCRIPTION} has a document type declaration (<!DOCTYPE>); refused, "
            "since entities can read local files or expand without bound",
        ) from None  # fmt: skip
    except xml.parsers.expat.ExpatError as exc:
        raise unusable(path, f"{MODEL_DESCRIPTION} is not well-formed XML: {exc}") from None
    return root, found


def interfaces_with_binaries(
    path: Path,
    identifiers: dict[str, str],
    names: set[str],
    fmi_version: str = "2.0",
    none_will_do: bool = False,
    sources: bool = False,
) -> tuple[str, ...]:
    """Return the declared interfaces whose library for this platform is in the archive.

    Raises
    ------
    FmuError
        If there is none (and `none_will_do` is false), naming the files looked
        for and the platforms present, and, for an FMU with `sources`, the key
        that compiles them.
    """
    folder, suffix = binary_platform(fmi_version)
    wanted = {kind: f"binaries/{folder}/{ident}{suffix}" for kind, ident in identifiers.items()}
    present = tuple(kind for kind, name in wanted.items() if name in names)
    if present or none_will_do:
        return present
    platforms = sorted(
        {n.split("/")[1] for n in names if n.startswith("binaries/") and n.count("/") >= 2} - {""}
    )
    shipped = ", ".join(platforms) if platforms else "none"
    looked = " or ".join(sorted(set(wanted.values())))
    hint = f"; it ships C sources: compile them with {COMPILE_SOURCES_HINT}" if sources else ""
    raise unusable(
        path, f"no binary for {folder} (looked for {looked}; binaries in the FMU: {shipped}){hint}"
    )
