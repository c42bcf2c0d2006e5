"""Shared fixtures: the built-in plant FMU is built once per test session."""

from pathlib import Path

import pytest

from fmu_ctrl.build import builtin_plant_fmu


@pytest.fixture(scope="session")
def plant_fmu_path() -> Path:
    """Path of the up-to-date built-in TwoLinkArm FMU."""
    return builtin_plant_fmu()


@pytest.fixture(scope="session")
def three_link_fmu_path() -> Path:
    """Path of the up-to-date built-in ThreeLinkArm FMU."""
    return builtin_plant_fmu("ThreeLinkArm")


@pytest.fixture(scope="session", params=["TwoLinkArm", "ThreeLinkArm"])
def builtin_fmu(request: pytest.FixtureRequest) -> Path:
    """Path of each built-in plant FMU in turn."""
    return builtin_plant_fmu(request.param)
