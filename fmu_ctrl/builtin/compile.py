"""The one compile pipeline of the C fmu-ctrl ships: one set of flags, one lock, one writer.

Three builds compile shared libraries from the package's C sources: the
built-in plant FMUs (:mod:`fmu_ctrl.builtin.build`), the compiled controller's
library (:mod:`fmu_ctrl.compiled.controller`) and the controller FMU
(:mod:`fmu_ctrl.export.controller_fmu`).  They compile with :data:`CFLAGS`
through :func:`compile_command` and :func:`run_compiler`, and write their file
with the one safe writer (:func:`fmu_ctrl.files.replace_file`: a temporary name,
then renamed), so a half-built one never appears; a cached build (the plant
FMU, the controller library) is made by :func:`build_once` under an exclusive
lock beside it, so two processes never compile the same file at once.  (A
vendor FMU's own sources are compiled with their own, laxer flags:
:mod:`fmu_ctrl.fmu.sources`.)
"""

import contextlib
import os
import shlex
import shutil
import subprocess
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path

from fmu_ctrl.exceptions import BuildError

try:
    import fcntl
except ImportError:  # not POSIX: builds run unlocked (still atomic)
    fcntl = None  # type: ignore[assignment]

#: The flags of every library built here.  ``-std=c99`` keeps GNU extensions out;
#: ``-ffp-contract=off`` keeps the compiler from fusing ``a * b + c`` into one FMA
#: on machines that have it, so C computes what Python computes, in the same order.
CFLAGS = ("-Wall", "-Wextra", "-std=c99", "-O2", "-fPIC", "-shared", "-fvisibility=hidden",
          "-ffp-contract=off")  # fmt: skip
LIBS = ("-lm",)


def c_compiler() -> list[str]:
    """Return the C compiler command: ``$CC`` (may carry arguments) or ``cc``.

    Raises
    ------
    BuildError
        When the compiler is not found.
    """
    command = shlex.split(os.environ.get("CC") or "cc")
    if not command or shutil.which(command[0]) is None:
        shown = command[0] if command else "''"
        raise BuildError(f"no C compiler found ({shown}): set CC or install gcc/cc")
    return command


def compile_command(
    sources: Sequence[Path],
    library: Path,
    includes: Sequence[Path] = (),
    link: Sequence[str] = (),
) -> list[str]:
    """Return the command compiling the C `sources` into the shared `library`.

    Parameters
    ----------
    sources : sequence of Path
        The ``.c`` files.
    library : Path
        The shared library to write.
    includes : sequence of Path
        Folders searched for headers (``-I``), in order.
    link : sequence of str
        Further linker flags (an export list).
    """
    include_flags = [flag for folder in includes for flag in ("-I", str(folder))]
    return [*c_compiler(), *CFLAGS, *link, *include_flags, *map(str, sources), "-o", str(library),
            *LIBS]  # fmt: skip


def run_compiler(what: str, command: list[str]) -> None:
    """Run a compile `command`; raise BuildError naming `what` with the compiler's output."""
    try:
        result = subprocess.run(command, capture_output=True, text=True, check=False)
    except OSError as exc:
        raise BuildError(f"cannot run C compiler {command[0]}: {exc}") from exc
    if result.returncode != 0:
        raise BuildError(
            f"compiling {what} failed (exit {result.returncode}): "
            f"{shlex.join(command)}\n{result.stderr.strip()}"
        )


@contextlib.contextmanager
def exclusive(lock_path: Path) -> Iterator[None]:
    """Hold an exclusive advisory lock on `lock_path` (created if needed) while inside.

    The builds are atomic (temporary file, then rename), so the lock only
    keeps two processes from compiling the same file at the same time; where
    ``fcntl`` does not exist the build runs unlocked, still correct.
    """
    lock_path.parent.mkdir(parents=True, exist_ok=True)
    if fcntl is None:
        yield
        return
    with open(lock_path, "a") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def build_once(target: Path, build: Callable[[Path], None]) -> Path:
    """Return the cache entry `target`, made by ``build(target)`` under its lock when missing.

    Parameters
    ----------
    target : Path
        A file named by its inputs' hash (any change of them is a new name), written
        by `build` with :func:`fmu_ctrl.files.replace_file`.
    build : callable
        Writes `target`.

    Returns
    -------
    Path
    """
    if target.is_file():
        return target
    target.parent.mkdir(parents=True, exist_ok=True)
    with exclusive(target.with_name(f".{target.name}.lock")):
        # Another process (a pytest-xdist worker, a second fmu-ctrl) may have built
        # it while this one waited for the lock.
        if not target.is_file():
            build(target)
    return target
