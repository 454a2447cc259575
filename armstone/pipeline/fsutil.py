"""Durable file operations: content hashes, fsync, atomic JSON writes, and what an OSError means.

Content hashes check that an artifact's files are the bytes that were written. They use xxh3-128
(xxHash): a warm run re-hashes every file it reports as cached, and ``benchmarks/bench_store.py``
measured sha256 at 7.4 % of a warm smoke run's CPU, BLAKE3 at 4.1 % and xxh3-128 at 2.3 %, a
share that grows with the store. It detects corruption, not tampering (whoever can rewrite a file
can rewrite its manifest). Files recorded with sha256 by older versions are still checked with it.
"""

from __future__ import annotations

import contextlib
import errno
import hashlib
import json
import os
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

_CHUNK = 1 << 20

#: The hash new manifests record for every file.
CONTENT_HASH = "xxh3_128"


def _xxh3_128() -> Any:
    import xxhash

    return xxhash.xxh3_128()


_HASHES: dict[str, Callable[[], Any]] = {"xxh3_128": _xxh3_128, "sha256": hashlib.sha256}


def record_hash(record: Mapping[str, Any]) -> tuple[str, str] | None:
    """The ``(algorithm, hex digest)`` a manifest's file record holds, or None."""
    algorithm = next((a for a in _HASHES if a in record), None)
    return None if algorithm is None else (algorithm, str(record[algorithm]))


def new_hasher(algorithm: str) -> Any:
    """A fresh incremental hasher (``update``, ``hexdigest``) of ``algorithm``."""
    return _HASHES[algorithm]()


def hash_file(path: Path, algorithm: str = CONTENT_HASH) -> str:
    """Hex digest of a file's bytes with ``algorithm`` (``"xxh3_128"`` or ``"sha256"``)."""
    h = _HASHES[algorithm]()
    with open(path, "rb") as f:
        while chunk := f.read(_CHUNK):
            h.update(chunk)
    return h.hexdigest()


def sha256_file(path: Path) -> str:
    """Hex sha256 of a file's bytes (artifact keys hash input files with it)."""
    return hash_file(path, "sha256")


def file_record(path: Path) -> dict[str, Any]:
    """What a manifest records of a file: its size and content hash."""
    return {"size": path.stat().st_size, CONTENT_HASH: hash_file(path)}


def check_file(path: Path, record: dict[str, Any], shown: str | None = None) -> str | None:
    """Why ``path`` is not the file ``record`` describes (missing, resized, other bytes), or None.

    The reason names the file as ``shown`` (default: the path).
    """
    name = shown or str(path)
    try:
        size = path.stat().st_size
    except FileNotFoundError:
        return f"{name} is missing"
    if not path.is_file():
        return f"{name} is not a file"
    if size != record.get("size"):
        return f"{name} has {size} bytes, the manifest says {record.get('size')}"
    known = record_hash(record)
    if known is None:
        return f"{name} has no known checksum in its manifest"
    algorithm, want = known
    try:
        digest = hash_file(path, algorithm)
    except OSError as exc:
        return f"{name} cannot be read: {exc.strerror}"
    if digest != want:
        return f"{name} fails its {algorithm} checksum"
    return None


def fsync_tree(root: Path, files: bool = True) -> None:
    """fsync every file under ``root`` (when ``files``) and every directory, ``root`` included."""
    dirs = [root]
    for dirpath, dirnames, filenames in os.walk(root):
        base = Path(dirpath)
        dirs.extend(base / d for d in dirnames)
        if files:
            for name in filenames:
                fd = os.open(base / name, os.O_RDONLY)
                try:
                    os.fsync(fd)
                finally:
                    os.close(fd)
    for d in dirs:
        fd = os.open(d, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def write_json_atomic(path: Path, obj: Any) -> None:
    """Write JSON to ``path`` through a temporary file and a rename: readers see old or new.

    A failed write (a full disk) removes its temporary file.
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        with tmp.open("w") as f:
            json.dump(obj, f, indent=2, sort_keys=True)
            f.write("\n")
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise


#: errno values that mean "the disk (or quota, or file size limit) is full".
NO_SPACE = frozenset({errno.ENOSPC, errno.EDQUOT, errno.EFBIG})
#: errno values that mean "not allowed to write here".
NO_WRITE = frozenset({errno.EACCES, errno.EPERM, errno.EROFS})


def is_storage_problem(exc: BaseException) -> bool:
    """An OSError that no code change fixes: the disk is full or the place is not writable."""
    return isinstance(exc, OSError) and exc.errno in NO_SPACE | NO_WRITE


def describe_os_error(exc: OSError, doing: str) -> str:
    """One sentence for an OSError met while ``doing`` something, with what to do about it."""
    where = f" ({exc.filename})" if exc.filename else ""
    if exc.errno in NO_SPACE:
        return (f"no space left while {doing}{where}: {exc.strerror}; free some space, or put the store "
                "elsewhere with --store or ARMSTONE_STORE")
    if exc.errno in NO_WRITE:
        return (f"not allowed to write while {doing}{where}: {exc.strerror}; fix the permissions, or use "
                "another store with --store or ARMSTONE_STORE")
    if exc.errno == errno.ENOTDIR:
        return f"a path is not a directory while {doing}{where}: {exc.strerror}"
    return f"{doing} failed{where}: {exc.strerror or exc}"
