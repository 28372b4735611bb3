"""The planners' on-disk caches (VI-tree, roadmaps): stable keys, atomic npz writes, checked loads.

A cache file is an npz holding ``kind``, ``format_version`` and ``key`` besides its arrays; a load that finds
another kind, version or key raises, so a stale or foreign file is rebuilt instead of used.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile

import numpy as np

FORMAT_VERSION = 1


class CacheError(Exception):
    """Base class: a cached VI-tree / roadmap could not be used."""


class StaleCacheError(CacheError):
    """The file is intact but was built for another scene or other options (key mismatch)."""


class CorruptCacheError(CacheError):
    """The file is missing, truncated, not an npz of ours, or internally inconsistent."""


def cache_key(*parts) -> str:
    """A stable hex key from strings / JSON-able parts (sha256, first 24 hex digits)."""
    text = json.dumps([p if isinstance(p, str) else json.dumps(p, sort_keys=True, default=str) for p in parts])
    return hashlib.sha256(text.encode()).hexdigest()[:24]


def move_aside_non_file(path) -> str | None:
    """When something other than a regular file or a symlink occupies ``path`` (a directory, a FIFO, a socket),
    rename it to ``<path>.not-a-cache-<n>`` (nothing is deleted) and return that name; else None. Without this a
    directory in a cache file's place makes ``os.replace`` fail at every save, forever."""
    path = os.fspath(path)
    if not os.path.lexists(path) or os.path.islink(path) or os.path.isfile(path):
        return None
    n = 1
    while os.path.lexists(aside := f"{path}.not-a-cache-{n}"):
        n += 1
    os.rename(path, aside)
    return aside


def save_npz_atomic(path, arrays: dict) -> str | None:
    """Write ``arrays`` to ``path`` (npz, compressed) through a temp file in the same directory + ``os.replace``.
    Returns where a non-file that stood at ``path`` was moved (``move_aside_non_file``), else None."""
    path = os.fspath(path)
    directory = os.path.dirname(os.path.abspath(path))
    os.makedirs(directory, exist_ok=True)
    moved = move_aside_non_file(path)
    fd, tmp = tempfile.mkstemp(prefix=".tmp-", suffix=".npz", dir=directory)
    try:
        with os.fdopen(fd, "wb") as fh:
            np.savez_compressed(fh, **arrays)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o644)  # mkstemp creates 0600
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return moved


def load_npz_checked(path, expected_key: str, kind: str, version: int = FORMAT_VERSION) -> dict:
    """Load every array of an npz written by ``save_npz_atomic``; check ``kind``, format ``version`` and key.

    Raises ``CorruptCacheError`` for unreadable / truncated / foreign files and ``StaleCacheError`` for a key
    mismatch. Reading every member forces zipfile's CRC check, so flipped bytes are detected too.
    """
    path = os.fspath(path)
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {name: data[name] for name in data.files}
    except Exception as exc:  # zipfile.BadZipFile, EOFError, OSError, ValueError, zlib.error, ...
        raise CorruptCacheError(f"{path}: unreadable {kind} cache ({type(exc).__name__}: {exc})") from exc
    for name in ("kind", "format_version", "key"):
        if name not in arrays:
            raise CorruptCacheError(f"{path}: not a {kind} cache (missing '{name}')")
    if str(arrays["kind"]) != kind:
        raise CorruptCacheError(f"{path}: holds a '{arrays['kind']}', expected a '{kind}'")
    if int(arrays["format_version"]) != version:
        raise StaleCacheError(f"{path}: format version {int(arrays['format_version'])}, expected {version}")
    if str(arrays["key"]) != expected_key:
        raise StaleCacheError(f"{path}: key {arrays['key']} does not match {expected_key} (scene/options changed)")
    return arrays


class CacheDirBusy(CacheError):
    """Another process holds the cache directory's lock."""


class CacheDirLock:
    """An exclusive lock on a cache directory (``flock`` on ``<dir>/.lock``, which names the holder's pid), held
    until ``release()`` or the process ends (a killed holder leaves no stale lock: the kernel drops it). Taking it
    removes the ``.tmp-*.npz`` files a killed writer left (no other writer can exist while it is held)."""

    def __init__(self, directory) -> None:
        import fcntl

        self.directory = os.fspath(directory)
        os.makedirs(self.directory, exist_ok=True)
        path = os.path.join(self.directory, ".lock")
        self._fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(self._fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(self._fd, 64, 0).decode(errors="replace").strip() or "unknown"
            os.close(self._fd)
            raise CacheDirBusy(f"cache directory {self.directory} is in use by another process (pid {holder}); "
                               "give each node its own cache_dir") from None
        os.ftruncate(self._fd, 0)
        os.pwrite(self._fd, f"{os.getpid()}\n".encode(), 0)
        self.removed = []
        for name in sorted(os.listdir(self.directory)):
            if name.startswith(".tmp-") and name.endswith(".npz"):
                os.unlink(os.path.join(self.directory, name))
                self.removed.append(name)

    def release(self) -> None:
        if self._fd is not None:
            os.close(self._fd)  # closing the descriptor drops the flock
            self._fd = None
