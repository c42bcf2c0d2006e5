"""Malicious and broken FMU archives are refused before anything is extracted."""

import json
import stat
import tempfile
import zipfile
from pathlib import Path

import pytest
from helpers import PAPER

from fmu_ctrl.cli.main import main
from fmu_ctrl.exceptions import FmuError, InputError
from fmu_ctrl.fmu.archive import binary_platform, check_fmu_archive

PLATFORM, SUFFIX = binary_platform()


def plant_entries(plant_fmu_path: Path) -> dict[str, bytes]:
    with zipfile.ZipFile(plant_fmu_path) as archive:
        return {name: archive.read(name) for name in archive.namelist()}


def write_zip(path: Path, entries: dict[str, bytes], extra: list[zipfile.ZipInfo] = ()) -> Path:
    with zipfile.ZipFile(path, "w") as archive:
        for name, data in entries.items():
            archive.writestr(name, data)
        for info, data in extra:
            archive.writestr(info, data)
    return path


def model_description(plant_fmu_path: Path) -> str:
    return plant_entries(plant_fmu_path)["modelDescription.xml"].decode("utf-8")


def refused(path: Path) -> str:
    with pytest.raises(FmuError) as info:
        check_fmu_archive(path)
    message = str(info.value)
    assert message.startswith(f"{path}: not a usable FMU: ")
    assert "\n" not in message
    return message.removeprefix(f"{path}: not a usable FMU: ")


def test_the_built_in_plant_passes(plant_fmu_path):
    facts = check_fmu_archive(plant_fmu_path)
    assert facts.model_identifiers["ModelExchange"] == "TwoLinkArm"
    assert facts.model_name == "TwoLinkArm" and facts.guid.startswith("{")
    assert "ModelExchange" in facts.binaries


@pytest.mark.parametrize(
    ("name", "reason"),
    [
        ("../evil.txt", "parent-directory component '..'"),
        ("binaries/../../evil.txt", "parent-directory component '..'"),
        ("resources/..", "parent-directory component '..'"),
        ("/tmp/evil.txt", "absolute path"),
        ("C:/evil.txt", "drive letter or device in the name"),
        ("C:evil.txt", "drive letter or device in the name"),
        ("..\\evil.txt", "backslash in the name"),
    ],
)
def test_entries_that_escape_the_folder_are_refused(tmp_path, plant_fmu_path, name, reason):
    entries = plant_entries(plant_fmu_path) | {name: b"owned"}
    path = write_zip(tmp_path / "evil.fmu", entries)
    assert refused(path) == f"unsafe entry {name!r}: {reason}"


def test_symbolic_link_entries_are_refused(tmp_path, plant_fmu_path):
    link = zipfile.ZipInfo("resources/passwd")
    link.external_attr = (stat.S_IFLNK | 0o777) << 16
    path = write_zip(tmp_path / "link.fmu", plant_entries(plant_fmu_path), [(link, b"/etc/passwd")])
    assert refused(path) == "unsafe entry 'resources/passwd': symbolic link"


def test_duplicate_entries_are_refused(tmp_path, plant_fmu_path):
    second = zipfile.ZipInfo("modelDescription.xml")
    with pytest.warns(UserWarning, match="Duplicate name"):
        path = write_zip(tmp_path / "dup.fmu", plant_entries(plant_fmu_path), [(second, b"<x/>")])
    assert refused(path) == "duplicate entry 'modelDescription.xml'"


def test_not_a_zip_and_not_a_file(tmp_path):
    text = tmp_path / "plant.fmu"
    text.write_text("I am not a zip")
    assert refused(text).startswith("not a zip archive")
    assert refused(tmp_path) == "not a file"


def test_missing_model_description(tmp_path, plant_fmu_path):
    entries = plant_entries(plant_fmu_path)
    del entries["modelDescription.xml"]
    assert refused(write_zip(tmp_path / "x.fmu", entries)) == "modelDescription.xml is missing"


XXE = '<!DOCTYPE fmiModelDescription [<!ENTITY xxe SYSTEM "file:///etc/passwd">]>\n'


@pytest.mark.parametrize("encoding", ["utf-8", "utf-16"])
def test_a_dtd_is_refused_in_any_encoding(tmp_path, plant_fmu_path, encoding):
    xml = model_description(plant_fmu_path)
    declaration, rest = xml.split("\n", 1)
    xml = declaration.replace("UTF-8", encoding.upper()) + "\n" + XXE + rest
    xml = xml.replace('description="Two-link', 'description="&xxe; Two-link')
    entries = plant_entries(plant_fmu_path) | {"modelDescription.xml": xml.encode(encoding)}
    assert refused(write_zip(tmp_path / "xxe.fmu", entries)) == (
        "modelDescription.xml has a document type declaration (<!DOCTYPE>); refused, "
        "since entities can read local files or expand without bound"
    )


def test_malformed_xml(tmp_path, plant_fmu_path):
    entries = plant_entries(plant_fmu_path) | {"modelDescription.xml": b"<fmiModelDescription>"}
    assert refused(write_zip(tmp_path / "x.fmu", entries)).startswith(
        "modelDescription.xml is not well-formed XML: no element found"
    )


def test_no_binary_for_this_platform(tmp_path, plant_fmu_path):
    entries = {
        name.replace(f"binaries/{PLATFORM}/", "binaries/win64/").replace(SUFFIX, ".dll"): data
        for name, data in plant_entries(plant_fmu_path).items()
    }
    assert refused(write_zip(tmp_path / "win.fmu", entries)) == (
        f"no binary for {PLATFORM} (looked for binaries/{PLATFORM}/TwoLinkArm{SUFFIX}; "
        "binaries in the FMU: win64); it ships C sources: compile them with "
        "plant.compile_sources: true or simulate --compile-sources"
    )


def test_model_identifier_must_not_be_a_path(tmp_path, plant_fmu_path):
    xml = model_description(plant_fmu_path).replace(
        'modelIdentifier="TwoLinkArm"', 'modelIdentifier="../../tmp/evil"'
    )
    entries = plant_entries(plant_fmu_path) | {"modelDescription.xml": xml.encode()}
    assert refused(write_zip(tmp_path / "x.fmu", entries)) == (
        "ModelExchange modelIdentifier '../../tmp/evil' is not a C identifier"
    )


@pytest.mark.parametrize("bad_entry", ["../evil.txt", "binaries/../../../evil.txt"])
def test_simulate_refuses_before_extracting_anything(
    tmp_path, plant_fmu_path, monkeypatch, capsys, bad_entry
):
    """Exit 2, one line, and no file created anywhere: not even an extraction folder."""
    work = tmp_path / "work"
    scratch = tmp_path / "scratch"
    work.mkdir()
    scratch.mkdir()
    entries = plant_entries(plant_fmu_path) | {bad_entry: b"owned"}
    write_zip(work / "evil.fmu", entries)
    doc = json.loads(PAPER.read_text())
    doc["plant"]["fmu"] = "evil.fmu"
    (work / "s.json").write_text(json.dumps(doc))
    monkeypatch.setattr(tempfile, "tempdir", str(scratch))
    monkeypatch.chdir(work)
    before = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*"))
    assert main(["simulate", "s.json", "--out", "out", "--quiet"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert err == [
        f"fmu-ctrl: error: {work / 'evil.fmu'}: not a usable FMU: unsafe entry "
        f"{bad_entry!r}: parent-directory component '..'"
    ]
    assert sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*")) == before
    assert issubclass(FmuError, InputError)
