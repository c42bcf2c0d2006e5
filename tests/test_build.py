"""Tests of fmu_ctrl.build: caching, atomic output, error reporting."""

from __future__ import annotations

import shutil
import zipfile
from pathlib import Path

import pytest

from fmu_ctrl import build
from fmu_ctrl.exceptions import BuildError, FmuCtrlError


@pytest.fixture
def plant_copy(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A private copy of plant_fmu/ that build.py is pointed at."""
    copy = tmp_path / "plant_fmu"
    copy.mkdir()
    shutil.copy(build.PLANT_DIR / "modelDescription.xml", copy)
    shutil.copytree(build.PLANT_DIR / "src", copy / "src")
    monkeypatch.setattr(build, "PLANT_DIR", copy)
    return copy


def test_cache_hit_does_not_rebuild(plant_copy: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    first = build.builtin_plant_fmu()
    assert first.parent == plant_copy / "build" and first.name.startswith("TwoLinkArm-")
    stamp = first.stat().st_mtime_ns
    monkeypatch.setenv("CC", "/nonexistent/cc")  # any rebuild attempt would now raise
    assert build.builtin_plant_fmu() == first
    assert first.stat().st_mtime_ns == stamp


@pytest.mark.parametrize("changed", ["src/model.c", "src/model_api.h", "modelDescription.xml"])
def test_changed_input_triggers_rebuild(plant_copy: Path, changed: str) -> None:
    first = build.builtin_plant_fmu()
    path = plant_copy / changed
    text = path.read_text()
    marker = "<!-- edited -->" if path.suffix == ".xml" else "/* edited */"
    path.write_text(text + marker + "\n")
    second = build.builtin_plant_fmu()
    assert second != first and second.is_file()
    with zipfile.ZipFile(second) as archive:
        shipped = "modelDescription.xml" if path.suffix == ".xml" else f"sources/{path.name}"
        assert marker in archive.read(shipped).decode()
    assert not list((plant_copy / "build").glob("*.tmp"))


def test_missing_compiler_raises_build_error(
    plant_copy: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("CC", "/nonexistent/cc")
    with pytest.raises(BuildError, match="no C compiler found") as info:
        build.builtin_plant_fmu()
    assert isinstance(info.value, FmuCtrlError) and isinstance(info.value, RuntimeError)
    assert "set CC" in str(info.value).splitlines()[0]
    assert not list((plant_copy / "build").glob("*"))


def test_compile_error_carries_compiler_stderr(plant_copy: Path, tmp_path: Path) -> None:
    model_c = plant_copy / "src" / "model.c"
    model_c.write_text(model_c.read_text() + "\nthis is not C;\n")
    with pytest.raises(BuildError) as info:
        build.build_plant(tmp_path / "out" / "arm.fmu")
    first_line, *details = str(info.value).splitlines()
    assert first_line.startswith("compiling TwoLinkArm failed")
    assert any("model.c" in line and "error" in line for line in details)
    assert not (tmp_path / "out" / "arm.fmu").exists()
    assert not list((tmp_path / "out").glob("*.tmp"))


def test_guid_mismatch_is_a_build_error(plant_copy: Path, tmp_path: Path) -> None:
    xml = plant_copy / "modelDescription.xml"
    xml.write_text(xml.read_text().replace("{f9e71f36", "{00000000", 1))
    with pytest.raises(BuildError, match="GUID mismatch"):
        build.build_plant(tmp_path / "arm.fmu")


def test_build_is_deterministic(tmp_path: Path) -> None:
    first = build.build_plant(tmp_path / "a" / "arm.fmu")
    second = build.build_plant(tmp_path / "b" / "arm.fmu")
    assert first == tmp_path / "a" / "arm.fmu"
    assert first.read_bytes() == second.read_bytes()
    with zipfile.ZipFile(first) as archive:
        names = archive.namelist()
        assert names == sorted(names)
        assert {info.date_time for info in archive.infolist()} == {(1980, 1, 1, 0, 0, 0)}
