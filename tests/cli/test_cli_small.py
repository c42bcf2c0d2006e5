"""Small things of the command line: did-you-mean, build-plant's models and file mode (issue 15)."""

import os
import stat
import zipfile

import pytest

from fmu_ctrl.cli.main import main


def test_a_mistyped_command_gets_a_did_you_mean(capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["simulte", "x.json"])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert "unknown command 'simulte'; did you mean 'simulate'?" in err
    assert "check-gains" in err  # the choices are still listed


def test_build_plant_help_lists_the_models(capsys):
    with pytest.raises(SystemExit):
        main(["build-plant", "--help"])
    assert "TwoLinkArm|ThreeLinkArm" in capsys.readouterr().out


def test_build_plant_writes_the_three_link_arm_with_the_umasks_mode(tmp_path, capsys):
    target = tmp_path / "arm3.fmu"
    previous = os.umask(0o027)
    try:
        assert main(["build-plant", "--model", "ThreeLinkArm", "-o", str(target)]) == 0
    finally:
        os.umask(previous)
    assert stat.S_IMODE(target.stat().st_mode) == 0o640  # 0666 & ~umask, not mkstemp's 0600
    with zipfile.ZipFile(target) as archive:
        assert 'modelName="ThreeLinkArm"' in archive.read("modelDescription.xml").decode()
    assert f"wrote {target}" in capsys.readouterr().out
