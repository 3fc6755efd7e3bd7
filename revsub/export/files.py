"""Atomic files: every output is written into a temporary file in its folder, flushed, fsynced
and renamed over the target (``os.replace``), so an interrupted or failed run leaves the
previous file intact and no partial file behind.

`Staging` prepares several files at once and renames them only when every one of them has
been written, so a run that fails anywhere writes nothing. Temporary files are named
``.revsub-*.part``; ones older than `STALE_SECONDS` (left by a process killed without warning)
are removed the next time revsub writes into their folder.
"""

from __future__ import annotations

import atexit
import contextlib
import os
import time
from collections.abc import Callable

PREFIX, SUFFIX = ".revsub-", ".part"
#: age after which a temporary file of revsub's in a target folder is taken for a leftover
STALE_SECONDS = 3600


def _mode_for(path: str) -> int:
    """The mode a plain open() would give ``path`` (or the mode it has): mkstemp makes 0600."""
    try:
        return os.stat(path).st_mode & 0o7777
    except OSError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


def remove_stale(folder: str, now: float | None = None) -> int:
    """Remove revsub's temporary files older than STALE_SECONDS in ``folder``; returns how many
    (only regular files of revsub's own naming are touched)."""
    now = time.time() if now is None else now
    removed = 0
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return 0
    for e in entries:
        if not (e.name.startswith(PREFIX) and e.name.endswith(SUFFIX)):
            continue
        with contextlib.suppress(OSError):
            st = e.stat(follow_symlinks=False)
            if e.is_file(follow_symlinks=False) and now - st.st_mtime > STALE_SECONDS:
                os.unlink(e.path)
                removed += 1
    return removed


#: every temporary file of this process not yet renamed or removed: removed at exit too, as a
#: last resort for an interrupt that a `Staging` block did not see through
_LIVE: set[str] = set()


@atexit.register
def _remove_live() -> None:
    for tmp in list(_LIVE):
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        _LIVE.discard(tmp)


def _fsync_folder(folder: str) -> None:
    with contextlib.suppress(OSError):  # make the rename itself durable
        dfd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(dfd)
        finally:
            os.close(dfd)


class Staging:
    """Temporary files for several targets, renamed over them together by `commit`.

        with Staging() as stage:
            fill(stage.temporary("a.stl"))      # write each temporary file
            ...
            stage.commit()                      # then rename all of them

    Leaving the block without `commit` (an error, an interrupt) removes every temporary file,
    so the targets stay as they were.
    """

    def __init__(self):
        self._files: list[tuple[str, str]] = []  # (temporary, target)

    def __enter__(self) -> Staging:
        return self

    def temporary(self, path: str) -> str:
        """A new empty temporary file in ``path``'s folder, to be renamed to ``path``."""
        folder = os.path.dirname(os.path.abspath(path))
        remove_stale(folder)
        while True:
            # os.urandom is what secrets.token_hex reads, without hmac's import
            tmp = os.path.join(folder, f"{PREFIX}{os.urandom(8).hex()}{SUFFIX}")
            # recorded before it exists: an interrupt at any moment (a signal may reach any of
            # the process's threads, so it cannot be held back) leaves nothing unrecorded
            self._files.append((tmp, path))
            _LIVE.add(tmp)
            try:
                fd = os.open(tmp, os.O_RDWR | os.O_CREAT | os.O_EXCL, 0o600)
            except FileExistsError:
                self._files.pop()
                _LIVE.discard(tmp)
                continue
            os.close(fd)
            return tmp

    def commit(self) -> None:
        """fsync every temporary file, give it the target's mode, and rename it over its
        target; then fsync the folders."""
        for tmp, path in self._files:
            os.chmod(tmp, _mode_for(path))
            with open(tmp, "rb+") as fh:
                os.fsync(fh.fileno())
        folders = set()
        while self._files:
            tmp, path = self._files[0]
            os.replace(tmp, path)  # an interrupt now finds tmp gone: nothing to remove
            folders.add(os.path.dirname(os.path.abspath(path)))
            self._files.pop(0)
            _LIVE.discard(tmp)
        for folder in folders:
            _fsync_folder(folder)

    def __exit__(self, *exc) -> None:
        while self._files:
            tmp, _ = self._files.pop()
            with contextlib.suppress(OSError):
                os.unlink(tmp)
            _LIVE.discard(tmp)


#: bytes written between two requests to the kernel to start writing them to the disk
WRITEBACK_BYTES = 8 << 20


class _Writeback:
    """A binary file whose written bytes the kernel is asked to start writing to the disk
    every `WRITEBACK_BYTES` (``posix_fadvise(DONTNEED)``, which starts the writeback of dirty
    pages without waiting for it): the final fsync of a large file then waits for its last
    part only, while the writer has gone on making the next blocks (52 MB: ~25 ms less)."""

    def __init__(self, fh):
        self._fh, self._fd = fh, fh.fileno()
        self._done = self._asked = 0

    def write(self, data) -> int:
        n = self._fh.write(data)
        self._done += n
        if self._done - self._asked >= WRITEBACK_BYTES:
            self._fh.flush()
            with contextlib.suppress(OSError):  # advice only: a file system may refuse it
                os.posix_fadvise(self._fd, self._asked, self._done - self._asked,
                                 os.POSIX_FADV_DONTNEED)
            self._asked = self._done
        return n

    def __getattr__(self, name):
        return getattr(self._fh, name)


def early_writeback(fh):
    """``fh`` (an open binary file) whose bytes the kernel starts writing to the disk as they
    come (`_Writeback`), where the system has ``posix_fadvise``; else ``fh`` itself."""
    return _Writeback(fh) if hasattr(os, "posix_fadvise") else fh


def write_atomic(path: str, fill: Callable) -> None:
    """Create ``path`` through ``fill(fh)`` (a binary file) atomically."""
    with Staging() as stage:
        with open(stage.temporary(path), "wb") as fh:
            fill(early_writeback(fh))
        stage.commit()


def write_atomic_file(path: str, produce: Callable[[str], None]) -> None:
    """Like `write_atomic` for writers that take a file name (OCC's STEP writer):
    ``produce(tmp)`` writes the temporary file, which then replaces ``path``."""
    with Staging() as stage:
        produce(stage.temporary(path))
        stage.commit()
