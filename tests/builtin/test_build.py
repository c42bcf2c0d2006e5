"""fmu_ctrl.builtin.build: model registry, generated files, caching, atomic output, errors."""

from __future__ import annotations

import concurrent.futures
import dataclasses
import shutil
import threading
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import pytest

from fmu_ctrl.builtin import arm_catalogue, build, c_sources, codegen
from fmu_ctrl.exceptions import BuildError, FmuCtrlError, InputError


@pytest.fixture
def plant_copy(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A private copy of plant_fmu/src that build.py is pointed at (its cache beside it)."""
    copy = tmp_path / "plant_fmu"
    shutil.copytree(build.plant_sources().src, copy / "src")
    sources = c_sources.CSources(copy / "src", copy / "build")
    monkeypatch.setattr(build, "plant_sources", lambda: sources)
    return copy


def test_builtin_models_and_defaults() -> None:
    assert build.BUILTIN_MODELS == ("TwoLinkArm", "ThreeLinkArm")
    assert build.MODEL_IDENTIFIER == "TwoLinkArm"
    assert build.builtin_plant_fmu() == build.builtin_plant_fmu("TwoLinkArm")
    three = build.builtin_plant_fmu("ThreeLinkArm")
    assert three.name.startswith("ThreeLinkArm-") and three.suffix == ".fmu"
    with zipfile.ZipFile(three) as archive:
        assert "binaries/linux64/ThreeLinkArm.so" in archive.namelist()


def test_unknown_model_is_an_input_error(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="unknown built-in plant model 'FourLinkArm'") as info:
        build.builtin_plant_fmu("FourLinkArm")
    assert "TwoLinkArm, ThreeLinkArm" in str(info.value)
    with pytest.raises(InputError):
        build.build_plant(tmp_path / "x.fmu", "FourLinkArm")
    assert not (tmp_path / "x.fmu").exists()


def test_guids_identifiers_and_generated_files_agree() -> None:
    guids = set()
    for model in build.BUILTIN_MODELS:
        arm = arm_catalogue.arm_model(model)
        files = codegen.generated_files(arm)
        root = ET.fromstring(files["modelDescription.xml"])
        assert root.get("guid") == arm.guid and root.get("modelName") == model
        for interface in ("ModelExchange", "CoSimulation"):
            assert root.find(interface).get("modelIdentifier") == model
        assert f'#define MODEL_GUID "{arm.guid}"' in files["model_description.h"]
        assert f'#define MODEL_IDENTIFIER "{model}"' in files["model_description.h"]
        names = [v.get("name") for v in root.iter("ScalarVariable")]
        assert files["model_description.c"].count("CAUSALITY_") == len(names)
        for name in names:
            assert f'{{"{name}", ' in files["model_description.c"]
        guids.add(arm.guid)
    assert len(guids) == len(build.BUILTIN_MODELS)


def test_cache_hit_does_not_rebuild(plant_copy: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    first = build.builtin_plant_fmu()
    assert first.parent == plant_copy / "build" and first.name.startswith("TwoLinkArm-")
    stamp = first.stat().st_mtime_ns
    monkeypatch.setenv("CC", "/nonexistent/cc")  # any rebuild attempt would now raise
    assert build.builtin_plant_fmu() == first
    assert first.stat().st_mtime_ns == stamp


@pytest.mark.parametrize(
    "changed", ["src/two_link_arm.c", "src/model_api.h", "src/fmi2_co_simulation.c", "src/joints.h"]
)
def test_changed_source_triggers_rebuild(plant_copy: Path, changed: str) -> None:
    first = build.builtin_plant_fmu()
    path = plant_copy / changed
    marker = "/* edited */"
    path.write_text(path.read_text() + marker + "\n")
    second = build.builtin_plant_fmu()
    assert second != first and second.is_file()
    with zipfile.ZipFile(second) as archive:
        assert marker in archive.read(f"sources/{path.name}").decode()
    assert not list((plant_copy / "build").glob("*.tmp"))


def test_changed_description_triggers_rebuild(
    plant_copy: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    first = build.builtin_plant_fmu()
    heavier = dataclasses.replace(arm_catalogue.arm_model("TwoLinkArm"), masses=(5.0, 2.5))
    monkeypatch.setitem(arm_catalogue.ARMS, "TwoLinkArm", heavier)
    second = build.builtin_plant_fmu()
    assert second != first
    with zipfile.ZipFile(second) as archive:
        xml = archive.read("modelDescription.xml").decode()
        table = archive.read("sources/model_description.c").decode()
    assert '<ScalarVariable name="m2"' in xml and 'start="2.5"' in xml
    assert '{"m2", CAUSALITY_PARAMETER, VARIABILITY_FIXED, 2.5},' in table


def test_missing_compiler_raises_build_error(
    plant_copy: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("CC", "/nonexistent/cc")
    with pytest.raises(BuildError, match="no C compiler found") as info:
        build.builtin_plant_fmu()
    assert isinstance(info.value, FmuCtrlError) and isinstance(info.value, RuntimeError)
    assert "set CC" in str(info.value).splitlines()[0]
    # Nothing but the (empty) build lock is left behind.
    assert [p.suffix for p in (plant_copy / "build").glob("*")] == [".lock"]


def test_concurrent_builds_compile_once(plant_copy: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Two builders at once (as two pytest-xdist workers): one compiles, both get the FMU."""
    compiled: list[Path] = []
    real_compile = build._compile
    entered = threading.Barrier(2)

    def counting_compile(arm, generated, library, *version):  # noqa: ANN001
        compiled.append(library)
        real_compile(arm, generated, library, *version)

    monkeypatch.setattr(build, "_compile", counting_compile)

    def builder() -> Path:
        entered.wait()
        return build.builtin_plant_fmu()

    with concurrent.futures.ThreadPoolExecutor(2) as pool:
        paths = list(pool.map(lambda _: builder(), range(2)))
    assert paths[0] == paths[1] and len(compiled) == 1
    with zipfile.ZipFile(paths[0]) as archive:
        assert archive.testzip() is None
    assert not list((plant_copy / "build").glob("*.tmp"))


@pytest.mark.parametrize(
    ("model", "source"), [("TwoLinkArm", "two_link_arm.c"), ("ThreeLinkArm", "nlink_arm.c")]
)
def test_compile_error_carries_compiler_stderr(
    plant_copy: Path, tmp_path: Path, model: str, source: str
) -> None:
    path = plant_copy / "src" / source
    path.write_text(path.read_text() + "\nthis is not C;\n")
    with pytest.raises(BuildError) as info:
        build.build_plant(tmp_path / "out" / "arm.fmu", model)
    first_line, *details = str(info.value).splitlines()
    assert first_line.startswith(f"compiling {model} failed")
    assert any(source in line and "error" in line for line in details)
    assert not (tmp_path / "out" / "arm.fmu").exists()
    assert not list((tmp_path / "out").glob("*.tmp"))


def test_two_link_source_refuses_another_link_count(
    plant_copy: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    three_link = arm_catalogue.arm_model("ThreeLinkArm")
    wrong = dataclasses.replace(three_link, equations=("two_link_arm.c", "two_link_arm.h"))
    monkeypatch.setitem(arm_catalogue.ARMS, "ThreeLinkArm", wrong)
    with pytest.raises(BuildError, match="build it with N_LINKS = 2"):
        build.build_plant(tmp_path / "arm.fmu", "ThreeLinkArm")


@pytest.mark.parametrize("model", build.BUILTIN_MODELS)
def test_build_is_deterministic(tmp_path: Path, model: str) -> None:
    first = build.build_plant(tmp_path / "a" / "arm.fmu", model)
    second = build.build_plant(tmp_path / "b" / "arm.fmu", model=model)
    assert first == tmp_path / "a" / "arm.fmu"
    assert first.read_bytes() == second.read_bytes()
    with zipfile.ZipFile(first) as archive:
        names = archive.namelist()
        assert names == sorted(names)
        assert {info.date_time for info in archive.infolist()} == {(1980, 1, 1, 0, 0, 0)}
