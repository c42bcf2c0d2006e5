"""FMU archives that are bombs, binaries that do not load, and fmi2Fatal (issue 11, 6, 7, 9)."""

import struct
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from helpers.fault_runs import PLACES, fault_scenario, results

from fmu_ctrl.builtin.build import c_compiler
from fmu_ctrl.cli.main import main

LIBRARY = "binaries/linux64/FaultPlant.so"


def rezip(source: Path, target: Path, replace: dict[str, bytes | None]) -> Path:
    """Copy an FMU, replacing (or with None dropping) some entries and adding others."""
    with zipfile.ZipFile(source) as old, zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as new:
        for info in old.infolist():
            if info.filename not in replace:
                new.writestr(info, old.read(info))
        for name, payload in replace.items():
            if payload is not None:
                new.writestr(name, payload)
    return target


def declare_size(path: Path, entry: str, size: int) -> None:
    """Make the central directory declare `size` uncompressed bytes for `entry` (a zip bomb)."""
    data = bytearray(path.read_bytes())
    start = data.index(b"PK\x01\x02" + bytes(0))
    while True:
        name_length = struct.unpack_from("<H", data, start + 28)[0]
        name = bytes(data[start + 46 : start + 46 + name_length]).decode()
        if name == entry:
            struct.pack_into("<I", data, start + 24, size)
            break
        start = data.index(b"PK\x01\x02", start + 4)
    path.write_bytes(bytes(data))


def validate_line(scenario: Path, capsys, *flags: str) -> tuple[int, str]:
    status = main(["validate", str(scenario), *flags])
    captured = capsys.readouterr()
    return status, captured.err or captured.out


def test_a_zip_bomb_declared_in_resources_is_refused_before_extracting(tmp_path, fault_fmu, capsys):
    fmu = rezip(fault_fmu("none"), tmp_path / "bomb.fmu", {"resources/zeros": bytes(1024)})
    declare_size(fmu, "resources/zeros", 3 << 30)  # 3 GiB of zeros, as the archive says
    status, line = validate_line(fault_scenario(tmp_path, fmu), capsys)
    assert status == 2
    assert line.startswith(f"fmu-ctrl: error: {fmu}: not a usable FMU: unpacks to 3072 MiB, ")
    assert line.endswith(
        "more than limits.max_fmu_unpacked_mib = 1024 (raise it in simulation.limits or with "
        "--max-fmu-size)\n"
    )


def test_the_unpacked_size_limit_is_the_scenarios_and_the_command_lines(
    tmp_path, fault_fmu, capsys
):
    fmu = rezip(fault_fmu("none"), tmp_path / "big.fmu", {"resources/zeros": bytes(2 << 20)})
    scenario = fault_scenario(tmp_path, fmu, limits={"max_fmu_unpacked_mib": 1})
    status, line = validate_line(scenario, capsys)
    assert status == 2 and "unpacks to 2.02 MiB, more than limits.max_fmu_unpacked_mib = 1 " in line
    # Simulate refuses it with the same line, before extracting anything.
    assert main(["simulate", str(scenario), "--quiet"]) == 2
    assert capsys.readouterr().err == line
    assert validate_line(scenario, capsys, "--max-fmu-size", "3") == (0, f"{scenario}: ok\n")


def test_too_many_entries_are_refused(tmp_path, fault_fmu, capsys):
    extra = {f"resources/{i}.txt": b"x" for i in range(20)}
    fmu = rezip(fault_fmu("none"), tmp_path / "many.fmu", extra)
    status, line = validate_line(fault_scenario(tmp_path, fmu), capsys, "--max-fmu-entries", "5")
    assert status == 2
    assert line == (
        f"fmu-ctrl: error: {fmu}: not a usable FMU: has 22 entries, more than "
        "limits.max_fmu_entries = 5 (raise it in simulation.limits or with --max-fmu-entries)\n"
    )


@pytest.mark.parametrize(
    ("entries", "reason"),
    [
        pytest.param({"resources": b"a file", "resources/x": b"and a folder"},
                     "'resources' is a file and also the folder of 'resources/x'",
                     id="file-and-folder"),
        pytest.param({"resources/x": b"a file", "resources/x/": b""},
                     "'resources/x' is a file and also a folder entry 'resources/x/'",
                     id="file-and-folder-entry"),
        pytest.param({"resources/" + "n" * 300: b"x"},
                     "a name component longer than 255 bytes", id="300-character-name"),
        pytest.param({"resources/a\n[ok]": b"x"}, "control character in the name",
                     id="newline-in-name"),
    ],
)  # fmt: skip
def test_names_that_cannot_be_extracted_are_refused(tmp_path, fault_fmu, capsys, entries, reason):
    fmu = rezip(fault_fmu("none"), tmp_path / "names.fmu", entries)
    status, line = validate_line(fault_scenario(tmp_path, fmu), capsys)
    assert status == 2 and line.count("\n") == 1
    assert line.startswith(f"fmu-ctrl: error: {fmu}: not a usable FMU: ") and reason in line
    # simulate refuses it with the same line, before extracting anything
    assert main(["simulate", str(fault_scenario(tmp_path, fmu)), "--quiet"]) == 2
    assert capsys.readouterr().err == line


def library_without_fmi2_symbols(tmp_path: Path) -> bytes:
    source = tmp_path / "empty.c"
    source.write_text("int not_an_fmu = 1;\n")
    library = tmp_path / "empty.so"
    subprocess.run([*c_compiler(), "-shared", "-fPIC", str(source), "-o", str(library)],
                   check=True, capture_output=True)  # fmt: skip
    return library.read_bytes()


@pytest.mark.parametrize("place", PLACES)
@pytest.mark.parametrize("binary", ["text", "no-symbols"])
def test_a_binary_that_cannot_be_loaded_is_one_line_and_status_2(
    tmp_path, fault_fmu, capsys, place, binary
):
    payload = b"this is not a shared library\n" * 10 if binary == "text" else (
        library_without_fmi2_symbols(tmp_path))  # fmt: skip
    fmu = rezip(fault_fmu("none"), tmp_path / "broken.fmu", {LIBRARY: payload})
    scenario = fault_scenario(tmp_path, fmu)
    assert main(["simulate", str(scenario), "--quiet", place]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert err.startswith(f"fmu-ctrl: error: {fmu}: cannot load {LIBRARY}: ")
    expected = "invalid ELF header" if binary == "text" else "undefined symbol: fmi2"
    assert expected in err
    assert "fmu-ctrl-" not in err  # the temporary folder is not named


@pytest.mark.parametrize("place", PLACES)
def test_nothing_is_called_after_fmi2_fatal(tmp_path, fault_fmu, capsys, place):
    """The fault FMU aborts (SIGABRT) on any call after it returned fmi2Fatal."""
    scenario = fault_scenario(tmp_path, fault_fmu("fatal"))
    if place == "--no-isolate":  # an abort would take the test process with it
        proc = subprocess.run(
            [sys.executable, "-m", "fmu_ctrl", "simulate", str(scenario), "--quiet", place],
            capture_output=True, text=True, timeout=600,
            env={**__import__("os").environ, "PYTHONPATH": str(Path(__file__).parents[2])},
        )  # fmt: skip
        status, err = proc.returncode, proc.stderr
    else:
        status, err = main(["simulate", str(scenario), "--quiet", place]), capsys.readouterr().err
    assert status == 1, err
    rows, summary = results(tmp_path)
    assert summary["status"] == "failed"
    assert "fmi2GetDerivatives failed with status 4 (fatal)" in summary["message"]
    assert err.splitlines()[0] == f"fmu-ctrl: failed: {summary['message']}"
    assert 0.9 < rows[-1][0] <= 1.0


def test_a_model_description_error_keeps_fmpys_reason_on_one_line(tmp_path, fault_fmu, capsys):
    """fmpy says 'Failed to validate modelDescription.xml:' and the problems on the next lines."""
    with zipfile.ZipFile(fault_fmu("none")) as archive:
        xml = archive.read("modelDescription.xml").decode()
    # der(x[1]) claims to be the derivative of variable 70, which does not exist.
    broken = xml.replace('<Real derivative="7"/>', '<Real derivative="70"/>')
    entries = {"modelDescription.xml": broken.encode()}
    fmu = rezip(fault_fmu("none"), tmp_path / "broken.fmu", entries)
    status, line = validate_line(fault_scenario(tmp_path, fmu), capsys)
    assert status == 2 and line.count("\n") == 1
    assert line.startswith(f"fmu-ctrl: error: {fmu}: not a usable FMU: Failed to validate ")
    assert "derivative" in line.split("Failed to validate modelDescription.xml:", 1)[1]
    assert main(["simulate", str(fault_scenario(tmp_path, fmu)), "--quiet"]) == 2
    assert capsys.readouterr().err == line
