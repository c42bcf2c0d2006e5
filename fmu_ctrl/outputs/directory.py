"""The output directory of a run: checked before the run, locked during it, tidied after.

Three promises (docs/reliability.md, "The output directory"):

- **checked first**: the directory is resolved to an absolute path (so an
  FMU that changes the working directory cannot move it), created, and
  probed for writing *before* anything runs; a location that cannot hold the
  results is bad input (exit status 2, one line), not a traceback after an
  hour of simulation;
- **one run at a time**: an exclusive lock (``.fmu-ctrl.lock``, an
  ``flock``, released by the kernel even when the process is killed) is held
  from the check to the last file written, so two runs into one directory
  fail fast instead of mixing their files;
- **no stale files, none of the user's touched**: ``.fmu-ctrl-manifest.json``
  lists the files fmu-ctrl wrote there, each with the sha256 of its content
  as written.  Before the next run writes, the previous run's last file
  (``summary.json``) and any of its files the new run does not rewrite
  (figures of a run that ended early) are removed; a file not in the
  manifest, or whose content is not the one recorded (a planted manifest, a
  file the user replaced), is never removed, so ``--out .`` is safe.  ``simulate``
  and a sweep refuse a folder holding a file of one of their fixed names
  (results.csv, summary.json; runs.csv, sweep.json) that the manifest does
  not show fmu-ctrl wrote (:meth:`OutputDirectory.refuse_foreign`),
  so it never replaces the user's own file of that name.
"""

import errno
import fcntl
import json
import os
from pathlib import Path

from fmu_ctrl.exceptions import FmuCtrlError, InputError
from fmu_ctrl.files import file_sha256, read_regular_file, replace_file

LOCK_NAME = ".fmu-ctrl.lock"
MANIFEST_NAME = ".fmu-ctrl-manifest.json"

#: Largest manifest read (a planted one may be anything).
MAX_MANIFEST_BYTES = 1 << 20

#: Files every run may write, checked before the run (figures are checked when written).
FIXED_NAMES = ("results.csv", "summary.json")


class OutputWriteError(FmuCtrlError, OSError):
    """A results file could not be written after the run (exit status 1)."""


def atomic_write_bytes(path: Path, payload: bytes) -> None:
    """Write bytes to `path` with the one safe writer (:func:`fmu_ctrl.files.replace_file`).

    Parameters
    ----------
    path : Path
        Destination; its folder must exist.
    payload : bytes
    """
    replace_file(path, payload)


def unusable_directory(path: Path, reason: str) -> InputError:
    """Return the one-line error for an output location that cannot be used."""
    return InputError(f"{path}: cannot write results there: {reason}")


def os_reason(exc: OSError) -> str:
    """Return the OS's reason in a few words (``Permission denied``)."""
    if exc.errno is not None:
        return os.strerror(exc.errno)
    return str(exc)


class OutputDirectory:
    """A checked, locked output directory; use as a context manager.

    Parameters
    ----------
    path : Path
        The directory; created (with its parents) if missing.
    names : tuple of str
        The files the run will write whatever happens, checked before it
        (``results.csv`` and ``summary.json`` for ``simulate``).
    last : str
        The file written last, whose presence means the others are complete:
        removed first when the previous run's files are tidied.

    Raises
    ------
    InputError
        If it cannot be created, is not a directory, is not writable, is
        locked by another run, or a file name fmu-ctrl writes is taken by
        something that is not a regular file.
    """

    def __init__(self, path: Path, names: tuple[str, ...] = FIXED_NAMES,
                 last: str = "summary.json") -> None:  # fmt: skip
        self.given = path
        self.names = names
        self.last = last
        self.path = Path(os.path.abspath(path))
        self._lock_fd: int | None = None
        self._created: Path | None = None  # topmost folder this run created, if any

    def __enter__(self) -> "OutputDirectory":
        self._create()
        self._lock()
        try:
            self._check_names()
        except BaseException:
            self.close()
            raise
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _create(self) -> None:
        missing = [p for p in (self.path, *self.path.parents) if not os.path.lexists(p)]
        try:
            self.path.mkdir(parents=True, exist_ok=True)
            self._created = missing[-1] if missing else None
        except FileExistsError:
            try:
                os.stat(self.path)
            except OSError as exc:  # a dangling link or a link loop
                raise unusable_directory(self.given, os_reason(exc)) from None
            raise unusable_directory(self.given, "exists and is not a directory") from None
        except OSError as exc:
            if exc.errno == errno.ENOTDIR:
                raise unusable_directory(self.given, "a parent is not a directory") from None
            raise unusable_directory(self.given, os_reason(exc)) from None
        if not self.path.is_dir():
            raise unusable_directory(self.given, "exists and is not a directory")

    def _lock(self) -> None:
        lock = self.path / LOCK_NAME
        try:
            fd = os.open(lock, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_CLOEXEC, 0o666)
        except OSError as exc:
            raise unusable_directory(
                self.given, f"cannot create {LOCK_NAME}: {os_reason(exc)}"
            ) from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(fd)
            raise unusable_directory(
                self.given, f"another fmu-ctrl run is writing there (it holds {LOCK_NAME})"
            ) from None
        self._lock_fd = fd

    def _check_names(self) -> None:
        for name in self.names:
            target = self.path / name
            if target.is_symlink() or (target.exists() and not target.is_file()):
                raise unusable_directory(self.given, f"{name} exists and is not a regular file")

    def close(self) -> None:
        """Release the lock; the lock file stays, unless this run made the folder and wrote nothing.

        (Removing a lock file others may have opened could let two runs hold
        two different locks; a folder this run created is not expected to be
        another run's.)
        """
        fd, self._lock_fd = self._lock_fd, None
        if fd is None:
            return
        # A run that wrote nothing (it could not even start) leaves no folder it made.
        if self._created is not None and os.listdir(self.path) == [LOCK_NAME]:
            os.unlink(self.path / LOCK_NAME)
            for folder in (self.path, *self.path.parents):
                os.rmdir(folder)
                if folder == self._created:
                    break
        os.close(fd)

    # -- the manifest -------------------------------------------------------------------

    def previous_files(self) -> dict[str, frozenset[str]]:
        """Return the files the previous run recorded in the manifest, name -> sha256s.

        An entry is one sha256, or a list of them while a sweep replaces its
        files (the old content and the new are both its own).  Bad entries are
        dropped: only plain names of this folder (a manifest can never point
        elsewhere) with a sha256; a manifest of the older list layout records
        no content and so shows nothing.
        """
        try:
            text = read_regular_file(self.path / MANIFEST_NAME, MAX_MANIFEST_BYTES, False)
            files = json.loads(text.decode("utf-8"))["files"]
        except (OSError, ValueError, KeyError, TypeError):
            return {}
        if not isinstance(files, dict):
            return {}
        shown = {}
        for name, digests in files.items():
            digests = [digests] if isinstance(digests, str) else digests
            if name != Path(name).name or name in ("", ".", "..", LOCK_NAME, MANIFEST_NAME):
                continue
            if isinstance(digests, list) and all(isinstance(d, str) for d in digests):
                shown[name] = frozenset(d for d in digests if len(d) == 64)
        return shown

    def wrote(self, name: str, previous: dict[str, frozenset[str]] | None = None) -> bool:
        """Whether `name` is a regular file whose content the manifest shows fmu-ctrl wrote."""
        recorded = (self.previous_files() if previous is None else previous).get(name, ())
        return bool(recorded) and file_sha256(self.path / name, follow_links=False) in recorded

    def refuse_foreign(self, names: tuple[str, ...] | list[str]) -> None:
        """Refuse the folder when a file of one of `names` is there that fmu-ctrl did not write.

        Raises
        ------
        InputError
            Naming the file: it is the user's (or its content changed since).
        """
        previous = self.previous_files()
        for name in names:
            if os.path.lexists(self.path / name) and not self.wrote(name, previous):
                raise unusable_directory(
                    self.given, f"{name} is there and fmu-ctrl did not write it (not in "
                    f"{MANIFEST_NAME} with this content); move it or choose another folder",
                )  # fmt: skip

    def remove_previous(self, keep: set[str]) -> None:
        """Remove the previous run's last file and its files not in `keep`.

        The last file (summary.json) goes first: it must always describe the
        files beside it.  Only files whose content is the one the manifest
        recorded are removed.
        """
        previous = self.previous_files()
        order = sorted(previous, key=lambda n: n != self.last)
        for name in order:
            if name in keep and name != self.last:
                continue  # replaced atomically when written
            if self.wrote(name, previous):
                (self.path / name).unlink(missing_ok=True)

    def record(self, files: dict[str, str | list[str] | None]) -> bytes:
        """Return the manifest content listing `files` (name -> sha256(s); None: not recorded)."""
        known = {name: digest for name, digest in sorted(files.items()) if digest is not None}
        return (json.dumps({"files": known}, indent=1) + "\n").encode("utf-8")

    def write_manifest(self, files: dict[str, str | list[str] | None]) -> None:
        """Write the manifest listing `files` (see :meth:`record`)."""
        atomic_write_bytes(self.path / MANIFEST_NAME, self.record(files))
