"""Safe file creation: the one place that writes under a temporary name.

Guarantees (README, "After a crash"):

* a result appears under its final name only when it is complete (write to
  ``.NAME.tmp-PID`` in the same folder, then an atomic rename);
* SIGINT and SIGTERM that arrive while a file is being written are held back
  until the write has finished or failed, then the temporary file is removed
  and the signal acts: the previous file under the final name is untouched;
* temporary files left by a killed process (its PID no longer runs) are
  removed by the next write to the same folder;
* an output path is checked before any work (:func:`check_output`).
"""

from __future__ import annotations

import contextlib
import errno
import os
import re
import resource
import signal
import threading
from pathlib import Path

from .errors import UserError

_TMP = re.compile(r"^\.(?P<name>.+)\.tmp-(?P<pid>\d+)$")


class Interrupted(Exception):
    """A signal arrived during a guarded write; ``signum`` tells which."""

    def __init__(self, signum: int):
        self.signum = signum
        super().__init__(signal.Signals(signum).name)


def interrupt_cause(exc: BaseException) -> BaseException | None:
    """The KeyboardInterrupt or :class:`Interrupted` behind ``exc``, if a signal caused it.

    A signal handler that raises while the interpreter is inside numba's dispatcher (loading a kernel
    from the cache, or between compiled calls) surfaces as ``SystemError: ... returned a result with an
    exception set``, with the handler's exception as its cause: it is the signal, not a failure."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, (KeyboardInterrupt, Interrupted)):
            return exc
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return None


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def remove_stale(folder: str | Path, name: str | None = None) -> list[Path]:
    """Remove temporary files of dead processes in ``folder`` (for ``name`` only, if given)."""
    removed = []
    folder = Path(folder)
    if not folder.is_dir():
        return removed
    for entry in folder.iterdir():
        m = _TMP.match(entry.name)
        if m and (name is None or m["name"] == name) and not _alive(int(m["pid"])):
            with contextlib.suppress(OSError):
                entry.unlink()
                removed.append(entry)
    return removed


@contextlib.contextmanager
def deferred_signals():
    """Hold SIGINT and SIGTERM back while the block runs (main thread only).

    On leaving the block, a held signal raises :class:`Interrupted` (after the
    block's own clean-up), so that a write is never left half done by a signal.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list[int] = []
    previous = {}

    def hold(signum, frame):
        caught.append(signum)

    for sig in (signal.SIGINT, signal.SIGTERM):
        previous[sig] = signal.signal(sig, hold)
    try:
        yield caught
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    if caught:
        raise Interrupted(caught[0])


METADATA_MARGIN = 4 * 2**20  # bytes kept free beyond a write's data, for the HDF5 metadata written with it


def _shown(path: Path) -> str:
    """The file the user asked for, not its temporary name."""
    m = _TMP.match(path.name)
    return str(path.parent / m["name"]) if m else str(path)


def _check_size_limit(path: Path, need: float, shown: str) -> None:
    size = path.stat().st_size if path.exists() else 0
    limit = resource.getrlimit(resource.RLIMIT_FSIZE)[0]
    if limit != resource.RLIM_INFINITY and size + need > limit:
        raise OSError(errno.EFBIG, f"{os.strerror(errno.EFBIG)} (the file-size limit, ulimit -f, is {limit} bytes)",
                      shown)


def _check_free_space(folder: Path, need: float, shown: str) -> None:
    st = os.statvfs(folder)
    if need > st.f_bavail * st.f_frsize:
        raise OSError(errno.ENOSPC, f"{os.strerror(errno.ENOSPC)} ({st.f_bavail * st.f_frsize / 1e6:.3g} MB free, "
                      f"about {need / 1e6:.3g} MB needed)", shown)


def ensure_room(path: str | Path, nbytes: float, margin: float = METADATA_MARGIN) -> None:
    """Raise ``OSError`` (``ENOSPC``, or ``EFBIG`` for the process's file-size limit) before ``nbytes`` more
    are written to ``path`` where they would not fit.

    HDF5 does not survive a failed write (ENOSPC or EFBIG in the middle of a chunk or of its metadata):
    the file is left inconsistent and closing it can crash the process. Writers of result files therefore
    check before each block they hand to h5py (the data's uncompressed size, plus ``margin``:
    :data:`METADATA_MARGIN` for HDF5, 0 for a file written in one piece), so that a full disk stops the
    write cleanly: the caller removes its temporary file and reports the error.
    """
    path = Path(path)
    shown = _shown(path)
    need = float(nbytes) + margin
    _check_size_limit(path, need, shown)
    _check_free_space(path.parent, need, shown)


def write_files(contents: dict[str | Path, bytes | str]) -> list[Path]:
    """Write each ``path: content`` (bytes, or text as UTF-8) atomically (:func:`atomic_path`), all or none
    of them where the room is short: the room for every file (the file-size limit) and for all together
    (the free space) is checked before the first is written. Any ``OSError`` names the file it concerns
    (the final name), so that a command reports one message naming it; a previous file under a name
    that was not written stays as it was."""
    data = {Path(p): c.encode("utf-8") if isinstance(c, str) else bytes(c) for p, c in contents.items()}
    for path, blob in data.items():
        path.parent.mkdir(parents=True, exist_ok=True)
        _check_size_limit(temporary_path(path), len(blob), str(path))
    folders: dict[Path, int] = {}
    for path, blob in data.items():
        folders[path.parent] = folders.get(path.parent, 0) + len(blob)
    for folder, need in folders.items():
        _check_free_space(folder, need, str(next(p for p in data if p.parent == folder)))
    for path, blob in data.items():
        try:
            with atomic_path(path) as tmp:
                tmp.write_bytes(blob)
        except OSError as exc:
            if exc.filename is None or exc.filename != str(path):
                raise OSError(exc.errno, exc.strerror or str(exc), str(path)) from None
            raise
    return list(data)


def temporary_path(path: str | Path) -> Path:
    """The temporary name of this process's write to ``path`` (``.NAME.tmp-PID`` beside it)."""
    path = Path(path)
    return path.parent / f".{path.name}.tmp-{os.getpid()}"


@contextlib.contextmanager
def atomic_path(path: str | Path):
    """Yield a temporary path beside ``path``; rename it to ``path`` when the block succeeds.

    A crash, a signal or an exception inside the block never leaves a
    truncated file under the final name, and the temporary file is removed.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    remove_stale(path.parent, path.name)
    tmp = temporary_path(path)
    try:
        with deferred_signals() as caught:
            yield tmp
            if not caught:
                os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def check_output(path: str | Path, suffixes: tuple[str, ...], inputs: tuple = (), what: str = "-o") -> Path:
    """Refuse an output path that cannot be written, before any work (:class:`UserError`).

    Checks the suffix, that it is not a directory nor one of ``inputs``, that
    its folder exists or can be made (no regular file on the way), and that a
    file can be created there.
    """
    path = Path(path)
    if path.suffix.lower() not in suffixes:
        names = ", ".join(suffixes[:-1]) + " or " + suffixes[-1] if len(suffixes) > 1 else suffixes[0]
        raise UserError(f"{what} {path}: expected a {names} file name")
    if path.is_dir():
        raise UserError(f"{what} {path}: is a directory, expected a file name")
    for item in inputs:
        if item is not None and Path(item).exists() and path.exists() and path.resolve() == Path(item).resolve():
            raise UserError(f"{what} {path}: is also an input of this command; choose another output name")
    folder = path.parent
    for parent in [folder, *folder.parents]:
        if parent.exists():
            if not parent.is_dir():
                raise UserError(f"{what} {path}: {parent} is a file, not a folder")
            break
    try:
        folder.mkdir(parents=True, exist_ok=True)
        probe = temporary_path(path)
        with open(probe, "wb"):
            pass
        probe.unlink()
    except OSError as exc:
        raise UserError(f"{what} {path}: cannot write there ({exc.strerror or exc})") from None
    return path
