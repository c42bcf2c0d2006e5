"""The one way fmu-ctrl writes a file and the one way it reads an input file.

Writing: regular files only replaced, atomically, at the umask's mode.

Every file the tool writes (results, summaries, figures, reports, exported
FMUs and SSPs, sweep tables) goes through :func:`replace_file`:

- the target is replaced only if it is missing or a **regular file**: a
  symbolic link (even one to a regular file), a directory, a device, a FIFO
  or a socket is refused with :class:`NotARegularFile` (bad input, one line),
  so nothing is ever written through a link or into ``/dev/...``, and a read
  of a FIFO's other end never blocks the tool;
- it is written to a hidden temporary file **in the target's directory**
  (``.NAME.XXXX.part``) and renamed over the target: a file under its final
  name is always complete; a full disk leaves the old file as it was and no
  temporary file behind;
- the new file gets the mode a new file gets (``0666`` less the umask), not
  ``mkstemp``'s ``0600``.

:func:`refuse_unsafe_target` is the same check alone, for a command that
checks its ``-o`` before long work (compiling an FMU).

Reading: :func:`read_regular_file` reads a regular file only, up to a limit.
A FIFO, a device (``/dev/zero``), a directory or a socket is refused at once
(the file is opened without blocking and checked before a byte is read), a
file larger than the limit is refused after reading one byte more than it,
and a file that cannot be read (``/proc/self/mem``) is one line too.
"""

import errno
import hashlib
import os
import stat
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import BinaryIO

from fmu_ctrl.exceptions import InputError

#: Reading without blocking (a FIFO's open waits for a writer otherwise), never inherited.
READ_FLAGS = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0)

#: What a file that is not a regular one is, by its type bits.
KINDS = (
    (stat.S_ISLNK, "a symbolic link"),
    (stat.S_ISDIR, "a directory"),
    (stat.S_ISFIFO, "a FIFO"),
    (stat.S_ISCHR, "a device"),
    (stat.S_ISBLK, "a device"),
    (stat.S_ISSOCK, "a socket"),
)


class FileRefused(InputError, OSError):
    """A file fmu-ctrl will not read or write (bad input): its `path` and the `reason`."""

    def __init__(self, path: Path | str, reason: str) -> None:
        super().__init__(f"{path}: {reason}")
        self.path, self.reason = path, reason


class NotARegularFile(FileRefused):
    """A path fmu-ctrl would read or write is not a regular file (a link, a FIFO, a device...)."""


def file_kind(mode: int) -> str:
    """Return what a file of `mode` is, e.g. ``"a FIFO"`` (``"a regular file"``)."""
    return next((kind for test, kind in KINDS if test(mode)), "a regular file")


def refuse_unsafe_target(path: Path) -> None:
    """Raise :class:`NotARegularFile` if `path` is there and not a regular file (no link followed).

    Raises
    ------
    NotARegularFile
    """
    try:
        mode = os.lstat(path).st_mode
    except (FileNotFoundError, NotADirectoryError):  # nothing there (the writer says why)
        return
    if not stat.S_ISREG(mode):
        raise NotARegularFile(
            path, f"not a regular file ({file_kind(mode)}); fmu-ctrl replaces only regular files"
        )


def current_umask() -> int:
    """Return the process umask (reading it means setting it, so set it straight back)."""
    mask = os.umask(0)
    os.umask(mask)
    return mask


def replace_file(path: Path, content: bytes | Callable[[BinaryIO], None]) -> None:
    """Write `content` to `path` as the module says: regular files only, atomic, umask mode.

    Parameters
    ----------
    path : Path
        Destination; its folder must exist.
    content : bytes or callable
        The bytes, or a function that writes them to the binary file it is given.

    Raises
    ------
    NotARegularFile
        `path` is a link, a directory, a device, a FIFO or a socket.
    OSError
        The file could not be written (the target is then as it was).
    """
    path = Path(path)
    refuse_unsafe_target(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as handle:
            if callable(content):
                content(handle)
            else:
                handle.write(content)
            os.fchmod(handle.fileno(), 0o666 & ~current_umask())  # mkstemp makes 0600
        refuse_unsafe_target(path)  # again: something may have been put there meanwhile
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def read_regular_file(path: Path, limit: int, follow_links: bool = True) -> bytes:
    """Return the bytes of the regular file `path`, at most `limit` of them.

    Parameters
    ----------
    path : Path
    limit : int
        Most bytes the file may hold.
    follow_links : bool
        False for a file fmu-ctrl found itself (a sweep's figure): a link is refused.

    Raises
    ------
    NotARegularFile
        A FIFO, a device, a directory, a socket (or a link, not following them).
    FileRefused
        The file is missing (``no such file``), unreadable or larger than `limit`.
    """
    flags = READ_FLAGS | (0 if follow_links else getattr(os, "O_NOFOLLOW", 0))
    try:
        fd = os.open(path, flags)
    except FileNotFoundError:
        raise FileRefused(path, "no such file") from None
    except OSError as exc:
        if exc.errno == errno.ELOOP and not follow_links:
            raise NotARegularFile(path, "a symbolic link; not read") from None
        raise FileRefused(path, f"cannot read: {reason(exc)}") from None
    with os.fdopen(fd, "rb") as handle:
        mode = os.fstat(fd).st_mode
        if not stat.S_ISREG(mode):
            raise NotARegularFile(path, f"not a regular file ({file_kind(mode)}); not read")
        try:
            data = handle.read(limit + 1)
        except OSError as exc:
            raise FileRefused(path, f"cannot read: {reason(exc)}") from None
    if len(data) > limit:
        raise FileRefused(path, f"larger than {size_text(limit)}")
    return data


def file_sha256(path: Path, follow_links: bool = True) -> str | None:
    """Return the hex sha256 of the regular file `path`, None when it is not one or unreadable.

    The one file hash: an FMU's content hash, a sweep's FMU check, the output
    manifest (which follows no link: ``follow_links=False``).  Opened without
    blocking, so a FIFO is refused rather than waited on.
    """
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0)
    if not follow_links:
        flags |= getattr(os, "O_NOFOLLOW", 0)
    try:
        fd = os.open(path, flags)
    except OSError:
        return None
    with os.fdopen(fd, "rb") as handle:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            return None
        try:
            return hashlib.file_digest(handle, "sha256").hexdigest()
        except OSError:
            return None


def size_text(size: int) -> str:
    """Return a limit in bytes as text: ``16 MiB``, ``1 GiB``, ``512 bytes``."""
    for unit, shift in (("GiB", 30), ("MiB", 20), ("KiB", 10)):
        if size >= 1 << shift and size % (1 << shift) == 0:
            return f"{size >> shift} {unit}"
    return f"{size} bytes"


def reason(exc: OSError) -> str:
    """Return the OS's reason in a few words (``Permission denied``)."""
    return os.strerror(exc.errno) if exc.errno is not None else str(exc)
