"""The FMU file a sweep's run uses on a Dask worker: the client's, or the bytes it sent.

An FMU file the client names may not exist on a worker; its bytes are sent,
and written once per machine into a cache of the worker's user (platformdirs',
or ``$FMU_CTRL_CACHE_DIR``): a folder the user owns, mode 0700, not a
symbolic link, checked before anything in it is read or written, never a
fixed name in the shared temporary folder (another user could plant a file or
a link there).  A cached file is read without following a link and written
without following one (``O_NOFOLLOW``), then renamed into place.
"""

import hashlib
import multiprocessing
import os
import stat
from pathlib import Path

from fmu_ctrl.files import file_sha256

#: Folder of the sent FMUs in the user's cache folder.
CACHE_PART = "sweep-fmus"


def private_cache() -> Path:
    """Return this user's folder of sent FMUs, made if missing and checked.

    Raises
    ------
    PermissionError
        If the folder is a symbolic link, not a folder, not the user's, or
        writable by others.
    """
    from fmu_ctrl.builtin.c_sources import cache_dir

    folder = cache_dir() / CACHE_PART
    folder.parent.mkdir(parents=True, exist_ok=True)
    try:
        folder.mkdir(mode=0o700)
    except FileExistsError:
        pass
    info = os.lstat(folder)
    if not stat.S_ISDIR(info.st_mode) or info.st_uid != os.getuid() or info.st_mode & 0o077:
        raise PermissionError(
            f"{folder}: not a private folder of this user (mode "
            f"{stat.filemode(info.st_mode)}, owner {info.st_uid}): FMUs are not cached there"
        )
    return folder


def local_fmu(path: str, sha256: str, content: bytes | None) -> Path:
    """Return a local FMU file with the given content hash.

    The path the client named is used when it holds that content (a shared
    disk, or the client's own machine); otherwise the sent bytes are written
    into :func:`private_cache`, keyed by the hash, once per machine.
    """
    named = Path(path)
    if named.is_file() and file_sha256(named) == sha256:
        return named
    target = private_cache() / f"{sha256}.fmu"
    if file_sha256(target, follow_links=False) == sha256:
        return target
    if content is None or hashlib.sha256(content).hexdigest() != sha256:
        raise FileNotFoundError(f"FMU {path} is not on this worker and was not sent")
    partial = target.with_suffix(f".{multiprocessing.current_process().pid}.part")
    descriptor = os.open(partial, os.O_WRONLY | os.O_CREAT | os.O_TRUNC | os.O_NOFOLLOW, 0o600)
    with os.fdopen(descriptor, "wb") as handle:
        handle.write(content)
    partial.replace(target)  # atomic: another worker may write the same file
    return target
