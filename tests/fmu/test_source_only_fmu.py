"""Source-only FMUs: the built-in plant with its binaries removed, compiled on request.

Without ``plant.compile_sources`` (or ``--compile-sources``) such an FMU is
refused with one line naming the flag; with it, its declared sources are
compiled into the cache (``FMU_CTRL_CACHE_DIR`` here) once, and the run equals
the run on the FMU with its binary.
"""

import json
import zipfile
from pathlib import Path

import numpy as np
import pytest
from helpers import PAPER, run_cli

from fmu_ctrl.builtin.build import builtin_plant_fmu
from fmu_ctrl.exceptions import FmuError
from fmu_ctrl.fmu import sources
from fmu_ctrl.fmu.archive import binary_platform
from fmu_ctrl.scenario.scenario import load_scenario
from fmu_ctrl.sim.master import simulate


def without_binaries(fmu: Path, target: Path, drop: str = "", patch: dict | None = None) -> Path:
    """Copy `fmu` to `target` without ``binaries/`` (and without the entry `drop`, patched)."""
    with zipfile.ZipFile(fmu) as old, zipfile.ZipFile(target, "w") as new:
        for info in old.infolist():
            if info.filename.startswith("binaries/") or info.filename == drop:
                continue
            data = old.read(info)
            if patch and info.filename in patch:
                data = patch[info.filename]
            new.writestr(info, data)
    return target


@pytest.fixture(autouse=True)
def cache(tmp_path, monkeypatch) -> Path:
    folder = tmp_path / "cache"
    monkeypatch.setenv(sources.CACHE_ENV, str(folder))
    return folder


def scenario_file(folder: Path, fmu: Path, compile_sources: bool | None = None) -> Path:
    document = json.loads(PAPER.read_text())
    document["plant"]["fmu"] = str(fmu)
    document["plant"].pop("kappa")
    document["plant"]["interface"] = "co_simulation"
    if compile_sources is not None:
        document["plant"]["compile_sources"] = compile_sources
    document["simulation"].update(mode="sampled", period=2e-4, stop_time=0.2)
    document["output"] = {"directory": str(folder / "out"), "figures": False}
    path = folder / f"{fmu.stem}.json"
    path.write_text(json.dumps(document))
    return path


def test_a_source_only_fmu_is_refused_naming_the_flag(tmp_path, cache):
    fmu = without_binaries(builtin_plant_fmu(), tmp_path / "arm.fmu")
    done = run_cli("simulate", scenario_file(tmp_path, fmu), "--quiet",
                   env={sources.CACHE_ENV: str(cache)})  # fmt: skip
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in done.stderr, done.stderr
    assert lines[0].startswith(f"fmu-ctrl: error: {fmu}: not a usable FMU: no binary for linux64")
    assert "--compile-sources" in lines[0] and "plant.compile_sources: true" in lines[0]
    assert not cache.exists()  # nothing compiled


@pytest.mark.parametrize("version", [2, 3])
def test_compiled_sources_run_like_the_shipped_binary(tmp_path, cache, monkeypatch, version):
    shipped = builtin_plant_fmu("TwoLinkArm", version)
    fmu = without_binaries(shipped, tmp_path / f"arm{version}.fmu")
    compiled = simulate(load_scenario(scenario_file(tmp_path, fmu, compile_sources=True)))
    reference = simulate(load_scenario(scenario_file(tmp_path, shipped)))
    assert compiled.status == reference.status == "ok", compiled.message
    for name in reference.data.dtype.names:
        np.testing.assert_allclose(
            compiled.data[name], reference.data[name], rtol=0, atol=1e-12, err_msg=name
        )
    libraries = list(cache.glob("compiled/*/*/TwoLinkArm.*"))
    assert {p.suffix for p in libraries} == {".so", ".log"}
    assert libraries[0].parent.name == binary_platform(f"{version}.0")[0]

    def no_second_compile(*_args: object) -> None:
        raise AssertionError("compiled again")

    monkeypatch.setattr(sources, "_compile", no_second_compile)
    again = simulate(load_scenario(scenario_file(tmp_path, fmu, compile_sources=True)))
    assert again.status == "ok"


def test_the_command_line_flag_compiles_and_writes_results(tmp_path, cache):
    fmu = without_binaries(builtin_plant_fmu(), tmp_path / "arm.fmu")
    done = run_cli("simulate", scenario_file(tmp_path, fmu), "--quiet", "--compile-sources",
                   env={sources.CACHE_ENV: str(cache)})  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "out" / "results.csv").is_file()
    inspected = run_cli("inspect", fmu)
    assert inspected.returncode == 0 and "interfaces   model exchange, co-simulation" in (
        inspected.stdout
    )


def test_a_declared_source_file_missing_is_one_line(tmp_path):
    fmu = without_binaries(builtin_plant_fmu(), tmp_path / "arm.fmu", drop="sources/joints.c")
    with pytest.raises(FmuError) as failed:
        simulate(load_scenario(scenario_file(tmp_path, fmu, compile_sources=True)))
    message = str(failed.value)
    assert message == (
        f"{fmu}: plant.compile_sources: sources/joints.c is declared but not in the FMU"
    )


def test_a_compile_error_is_one_line_with_the_log(tmp_path, cache):
    broken = {"sources/joints.c": b"#include <math.h>\nthis is not C;\n"}
    fmu = without_binaries(builtin_plant_fmu(), tmp_path / "arm.fmu", patch=broken)
    with pytest.raises(FmuError) as failed:
        simulate(load_scenario(scenario_file(tmp_path, fmu, compile_sources=True)))
    message = str(failed.value)
    assert "\n" not in message
    assert message.startswith(f"{fmu}: plant.compile_sources: compiling the FMU's sources failed")
    assert "sources/joints.c:2" in message
    log = Path(message.rsplit("the compiler's output is in ", 1)[1])
    assert log.is_file() and log.is_relative_to(cache) and "error" in log.read_text()
    assert not list(cache.glob("compiled/*/*/*.so"))  # no half-built library left


def test_no_declared_sources_is_refused(tmp_path):
    shipped = builtin_plant_fmu()
    with zipfile.ZipFile(shipped) as archive:
        text = archive.read("modelDescription.xml").decode()
    while "<SourceFiles>" in text:
        start = text.index("<SourceFiles>")
        end = text.index("</SourceFiles>") + len("</SourceFiles>")
        text = text[:start] + text[end:]
    patched = {"modelDescription.xml": text.encode()}
    fmu = without_binaries(shipped, tmp_path / "arm.fmu", patch=patched)
    with pytest.raises(FmuError, match=r"plant\.compile_sources: declares no source files"):
        simulate(load_scenario(scenario_file(tmp_path, fmu, compile_sources=True)))
