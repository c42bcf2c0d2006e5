"""The FMU bytes a Dask worker receives are cached privately, never through a planted link.

Issue 24: the cache sat at a fixed name in the shared temporary folder
(``$TMPDIR/fmu-ctrl-sweep-fmus``) and followed a symbolic link found there.
"""

import hashlib
import os
import stat
import tempfile

import pytest

from fmu_ctrl.sweep.fmu_cache import local_fmu

CONTENT = b"PK fake fmu bytes"
SHA = hashlib.sha256(CONTENT).hexdigest()


@pytest.fixture
def cache(tmp_path, monkeypatch):
    """A user cache folder of its own, and a shared temporary folder to watch."""
    shared = tmp_path / "shared_tmp"
    shared.mkdir()
    monkeypatch.setenv("FMU_CTRL_CACHE_DIR", str(tmp_path / "user_cache"))
    monkeypatch.setattr(tempfile, "tempdir", str(shared))
    return tmp_path


def test_sent_bytes_land_in_a_private_folder_of_the_user_cache(cache):
    path = local_fmu(str(cache / "not_here.fmu"), SHA, CONTENT)
    assert path.read_bytes() == CONTENT
    assert path.parent == cache / "user_cache" / "sweep-fmus"
    assert stat.S_IMODE(path.parent.stat().st_mode) == 0o700
    assert list((cache / "shared_tmp").iterdir()) == []  # nothing at a fixed shared name


def test_a_cache_folder_that_is_a_link_is_refused(cache):
    elsewhere = cache / "elsewhere"
    elsewhere.mkdir(mode=0o700)
    (cache / "user_cache").mkdir()
    (cache / "user_cache" / "sweep-fmus").symlink_to(elsewhere)
    with pytest.raises(PermissionError, match="not a private folder"):
        local_fmu(str(cache / "not_here.fmu"), SHA, CONTENT)
    assert list(elsewhere.iterdir()) == []


def test_a_cache_folder_others_can_write_is_refused(cache):
    folder = cache / "user_cache" / "sweep-fmus"
    folder.mkdir(parents=True)
    os.chmod(folder, 0o777)
    with pytest.raises(PermissionError, match="not a private folder"):
        local_fmu(str(cache / "not_here.fmu"), SHA, CONTENT)


def test_a_planted_link_in_the_cache_is_neither_read_nor_written_through(cache):
    local_fmu(str(cache / "not_here.fmu"), SHA, CONTENT)  # makes the folder
    folder = cache / "user_cache" / "sweep-fmus"
    victim = cache / "victim"
    victim.write_bytes(CONTENT)  # the right hash: a followed link would be "found"
    (folder / f"{SHA}.fmu").unlink()
    (folder / f"{SHA}.fmu").symlink_to(victim)
    path = local_fmu(str(cache / "not_here.fmu"), SHA, CONTENT)
    assert not path.is_symlink() and path.read_bytes() == CONTENT
    assert victim.read_bytes() == CONTENT
