"""fmu_ctrl.builtin.c_sources: a checkout's sources and caches, else the package's, the user's."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from fmu_ctrl.builtin import c_sources
from fmu_ctrl.exceptions import BuildError


def test_a_checkout_uses_its_own_sources_and_build_folders() -> None:
    plant = c_sources.plant_sources()
    assert plant.src == c_sources.CHECKOUT / "plant_fmu" / "src"
    assert plant.build == c_sources.CHECKOUT / "plant_fmu" / "build"
    assert c_sources.controller_sources().build == c_sources.CHECKOUT / "controller_fmu" / "build"


def test_an_installed_package_uses_its_copy_and_the_users_cache(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(c_sources, "CHECKOUT", tmp_path / "site-packages")
    monkeypatch.setenv(c_sources.CACHE_ENV, str(tmp_path / "cache"))
    plant = c_sources.plant_sources()
    assert plant.src == c_sources.PACKAGED / "plant"
    assert plant.build == tmp_path / "cache" / "build" / "plant"
    assert c_sources.controller_sources().src == c_sources.PACKAGED / "controller"


def test_a_read_only_checkout_caches_in_the_users_cache(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    shutil.copytree(c_sources.CHECKOUT / "plant_fmu" / "src", tmp_path / "plant_fmu" / "src")
    monkeypatch.setattr(c_sources, "CHECKOUT", tmp_path)
    monkeypatch.setenv(c_sources.CACHE_ENV, str(tmp_path / "cache"))
    monkeypatch.setattr(c_sources.os, "access", lambda path, mode: False)
    plant = c_sources.plant_sources()
    assert plant.src == tmp_path / "plant_fmu" / "src"
    assert plant.build == tmp_path / "cache" / "build" / "plant"


def test_missing_sources_are_a_build_error(tmp_path: Path) -> None:
    with pytest.raises(BuildError, match="the C sources are missing"):
        c_sources.read_sources([tmp_path / "two_link_arm.c"])


def test_auto_falls_back_to_python_with_one_line_when_nothing_can_be_built(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """No compiler (or no sources): ``auto`` runs the Python controller and says so once."""
    import json

    from fmu_ctrl.scenario.scenario import scenario_from_document
    from fmu_ctrl.sim import loops

    document = json.loads((c_sources.CHECKOUT / "scenarios" / "deployed.json").read_text())
    scenario = scenario_from_document(document, c_sources.CHECKOUT / "scenarios" / "x.json", "x")
    monkeypatch.setattr(loops, "compiler_available", lambda: False)
    monkeypatch.setattr(loops, "_FELL_BACK", [])
    assert loops.implementation(scenario) == loops.PYTHON
    assert loops.implementation(scenario) == loops.PYTHON
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and "running the Python controller" in lines[0]
