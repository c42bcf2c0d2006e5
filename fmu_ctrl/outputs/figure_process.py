"""The figure worker process: load matplotlib, rehearse, draw what the parent sends.

Run as ``python -m fmu_ctrl.outputs.figure_process`` by
:func:`fmu_ctrl.outputs.figure_worker.start_figure_worker`, which describes
the protocol.  The parent's pickled messages are read by a thread
(:class:`Inbox`), so the parent never blocks on a full pipe; the figures are
drawn here and in one forked helper, which take them from a shared queue
(:func:`render`).
"""

import fcntl
import os
import pickle
import signal
import stat
import sys
import threading
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any

from fmu_ctrl.outputs.directory import atomic_write_bytes, os_reason

#: Where a process lists its open file descriptors (Linux); without it, no helper is forked.
PROC_FDS = "/proc/self/fd"
#: Longest failure reason a report carries (keeps every line below PIPE_BUF).
REASON_CHARS = 300


class Inbox:
    """The parent's messages, read by a thread so the parent never blocks on a full pipe."""

    def __init__(self, stream: IO[bytes]) -> None:
        self.messages: list[tuple[str, dict[str, Any]]] = []
        self.closed = False
        self._arrived = threading.Condition()
        self._thread = threading.Thread(target=self._read, args=(stream,), daemon=True)
        self._thread.start()

    def _read(self, stream: IO[bytes]) -> None:
        while True:
            try:
                message = pickle.load(stream)
            except (EOFError, OSError, pickle.UnpicklingError):
                message = None
            with self._arrived:
                if message is None:
                    self.closed = True
                else:
                    self.messages.append(message)
                self._arrived.notify_all()
            if message is None:
                return

    def has(self, kind: str) -> bool:
        """Whether a message of `kind` waits, or the parent has closed (nothing more will come)."""
        with self._arrived:
            return self.closed or any(k == kind for k, _ in self.messages)

    def next(self, kind: str) -> dict[str, Any] | None:
        """Return the next message, which must be of `kind`; None once the parent has closed."""
        with self._arrived:
            self._arrived.wait_for(lambda: self.messages or self.closed)
            if not self.messages:
                return None
            got, body = self.messages.pop(0)
        if got != kind:
            raise RuntimeError(f"expected a {kind!r} message, got {got!r}")
        return body

    def finish(self) -> None:
        """Wait for the reading thread to end (before forking: no thread left behind)."""
        self._thread.join()


def report(line: str) -> None:
    """Write one report line in one ``write`` (atomic on a pipe below PIPE_BUF)."""
    os.write(1, (line.replace("\n", " ") + "\n").encode("utf-8"))


def draw_taken(
    queue: int, stems: list[str], files: dict[str, Callable[[], bytes]], directory: Path
) -> bool:
    """Draw figures taken one by one from `queue` until it is empty; False after a failure.

    Every file is written atomically and reported, a failure too (and it ends the loop).
    """
    while taken := os.read(queue, 1):
        stem = stems[taken[0]]
        for name in [n for n in files if n.rsplit(".", 1)[0] == stem]:
            try:
                atomic_write_bytes(directory / name, files[name]())
            except OSError as exc:
                report(f"fail {name}\t{os_reason(exc)}")
                return False
            except Exception as exc:  # a figure that cannot be drawn: say which and why
                reason = f"the figure could not be drawn ({type(exc).__name__}: {exc})"
                report(f"fail {name}\t{reason[:REASON_CHARS]}")
                return False
            report(f"done {name}")
    return True


def own_open_files() -> None:
    """Give this forked process file offsets of its own for the files it reads.

    A forked process shares its parent's open file descriptions, and with
    them the file offsets.  matplotlib reads glyphs from the font files it
    holds open by a seek then a read, so two processes drawing at once would
    read at each other's offsets (FreeType then fails on garbled glyphs).
    Each read-only regular file is opened again, at the same offset, onto the
    same descriptor number: every object holding it reads on as before.
    """
    for name in os.listdir(PROC_FDS):
        fd = int(name)
        try:
            if fcntl.fcntl(fd, fcntl.F_GETFL) & os.O_ACCMODE != os.O_RDONLY:
                continue
            held = os.fstat(fd)
            if not stat.S_ISREG(held.st_mode):
                continue
            again = os.open(os.readlink(f"{PROC_FDS}/{fd}"), os.O_RDONLY | os.O_CLOEXEC)
        except OSError:  # closed meanwhile (the listing's own descriptor), or not reopenable
            continue
        try:
            same = os.fstat(again)
            if (same.st_dev, same.st_ino) == (held.st_dev, held.st_ino):
                os.lseek(again, os.lseek(fd, 0, os.SEEK_CUR), os.SEEK_SET)
                os.dup2(again, fd, inheritable=os.get_inheritable(fd))
        finally:
            os.close(again)


def render(files: dict[str, Callable[[], bytes]], directory: Path) -> int:
    """Draw and write `files` in this process and a forked helper; return the exit status."""
    stems = list(dict.fromkeys(name.rsplit(".", 1)[0] for name in files))
    queue, fill = os.pipe()
    os.write(fill, bytes(range(len(stems))))  # a few bytes: never blocks
    os.close(fill)  # once the queue is empty a read returns b"": no more work
    # The helper needs descriptors of its own (own_open_files): where they can be listed.
    helper = None
    if len(stems) > 1 and os.path.isdir(PROC_FDS):
        settled, settling = os.pipe()
        helper = os.fork()
        if helper == 0:  # the helper: draw, then leave without running the parent's code
            status = 1
            try:
                own_open_files()
                os.close(settling)  # the parent may read its files again
                status = 0 if draw_taken(queue, stems, files, directory) else 1
            finally:
                os._exit(status)
        os.close(settling)
        os.read(settled, 1)  # b"" once the helper has its own offsets (or has died)
        os.close(settled)
    ok = draw_taken(queue, stems, files, directory)
    if helper:
        os.waitpid(helper, 0)  # it reports its own files and failures
    return 0 if ok else 1


def worker_main() -> int:
    """Run the worker: load matplotlib, rehearse, draw what the parent sends."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))  # unwinds: temporary file removed
    inbox = Inbox(sys.stdin.buffer)
    from fmu_ctrl.outputs.plots import RunLabels, Sheet, figure_file_names, figure_files, rehearse

    sheet = Sheet()
    spec = inbox.next("rehearse")
    if spec is None:
        return 0
    formats, dpi = tuple(spec["formats"]), spec["dpi"]
    report("files " + " ".join(figure_file_names(formats)))
    rehearse(sheet, spec["columns"], spec["stop_time"], RunLabels(**spec["labels"]), formats,
             dpi, stop=lambda: inbox.has("render"))  # fmt: skip
    request = inbox.next("render")
    if request is None:
        return 0
    inbox.finish()
    labels = RunLabels(**request["labels"])
    files = figure_files(request["data"], labels, request["times"], formats, dpi, sheet)
    status = render(files, Path(request["directory"]))
    report("end")
    # Every file is written and closed: skip the interpreter's teardown (matplotlib's
    # caches take a noticeable time to free), which the parent would wait for.
    os._exit(status)


def leave() -> None:
    """Run the worker and leave without the interpreter's teardown, also after a SIGTERM.

    A SIGTERM unwinds the worker (``finally`` blocks remove a temporary file);
    what is left then is freeing matplotlib's caches, which the parent waits for.
    """
    try:
        status = worker_main()
    except SystemExit as exc:
        status = exc.code if isinstance(exc.code, int) else 1
    sys.stdout.flush()
    os._exit(status)


if __name__ == "__main__":
    leave()
