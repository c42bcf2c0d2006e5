"""Injection: what fmu-ctrl echoes stays on one harmless line; names and targets are checked."""

import json
import os

import pytest
from helpers import ROOT

from fmu_ctrl.cli.main import main
from fmu_ctrl.fmu.fmi_log import LOG_SINKS, route_log_message
from fmu_ctrl.outputs.echo import quote_text


def test_control_characters_are_escaped_and_letters_kept():
    assert quote_text("a\nb\r\t\x1b[31mred\x9b\u2028 ü") == "a\\nb\\r\\t\\x1b[31mred\\x9b\\u2028 ü"


def test_an_fmu_log_message_with_newlines_and_ansi_escapes_is_kept_escaped():
    sink: list[str] = []
    LOG_SINKS[-7] = sink
    try:
        route_log_message(-7, b"plant", 3, b"logStatusError", b"\x1b[2Jgone\nfmu-ctrl: ok")
    finally:
        del LOG_SINKS[-7]
    assert sink == ["[logStatusError] \\x1b[2Jgone\\nfmu-ctrl: ok"]


def test_a_file_named_only_dots_gives_no_run_name(tmp_path, capsys):
    doc = json.loads((ROOT / "scenarios" / "paper.json").read_text())
    del doc["name"]
    doc.pop("output", None)
    path = tmp_path / "...json"  # its stem is "..": results/.. is the current folder
    path.write_text(json.dumps(doc))
    assert main(["validate", str(path)]) == 2
    assert capsys.readouterr().err == (
        f"fmu-ctrl: error: {path}: name: the file name gives no usable run name ('..'): set "
        "name (letters, digits, _ . -, not only dots)\n"
    )


@pytest.mark.parametrize("kind", ["directory", "symlink", "fifo"])
def test_build_plant_replaces_only_a_regular_file(tmp_path, capsys, kind):
    target = tmp_path / "arm.fmu"
    if kind == "directory":
        target.mkdir()
    elif kind == "symlink":
        (tmp_path / "elsewhere").write_text("mine")
        target.symlink_to(tmp_path / "elsewhere")
    else:
        os.mkfifo(target)  # stands in for a device such as /dev/full
    assert main(["build-plant", "-o", str(target)]) == 2
    article = {"directory": "a directory", "symlink": "a symbolic link", "fifo": "a FIFO"}[kind]
    assert capsys.readouterr().err == (
        f"fmu-ctrl: error: {target}: not a regular file ({article}); fmu-ctrl replaces only "
        "regular files\n"
    )
    assert os.path.lexists(target) and not target.is_file() or target.is_symlink()
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        ["arm.fmu", *(["elsewhere"] if kind == "symlink" else [])]
    )  # nothing written beside it either


def test_build_plant_under_a_file_is_one_line(tmp_path, capsys):
    a_file = tmp_path / "a_file"
    a_file.write_text("mine")
    assert main(["build-plant", "-o", str(a_file / "arm.fmu")]) == 2
    err = capsys.readouterr().err
    assert (
        err.startswith(f"fmu-ctrl: error: {a_file}/arm.fmu: cannot write: ")
        and err.count("\n") == 1
    )
