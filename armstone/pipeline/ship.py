"""Artifacts in transit: cut into chunks where they are, verified and committed where they arrive.

A sweep in ship mode moves artifacts between the driver's store and node-local stores on the
workers, with no file system in common. An artifact travels as its manifest and a sequence of
chunks; a chunk is a list of pieces ``(file name, offset, bytes)`` of at most ``CHUNK_BYTES`` in
all (small files share a chunk, a large file spans many), so neither side ever holds more than
a chunk of it in memory.

The receiving side writes the pieces into a staging directory of its store, hashes them as they
come, and commits with the store's one rename only when every file has the size and checksum its
manifest gives. A transfer cut short, a piece out of order, a name the manifest does not list or
one damaged byte raises :class:`ShipError` and leaves nothing in the store.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Mapping
from pathlib import Path
from typing import Any, BinaryIO

from armstone.pipeline.artifact import Artifact
from armstone.pipeline.errors import StoreError
from armstone.pipeline.fsutil import new_hasher, record_hash, sha256_file
from armstone.pipeline.store import MANIFEST_SCHEMA, Staging, Store

CHUNK_BYTES = 8 << 20  # chosen here: large enough that per-object costs vanish, small enough to stream

Piece = tuple[str, int, bytes]
Chunk = list[Piece]

#: Manifest entries the store writes itself on commit; everything else is the artifact's record.
_STORE_FIELDS = ("schema", "key", "armstone_version", "files")


class ShipError(StoreError):
    """An artifact arrived incomplete or damaged; nothing of it was committed."""


def chunks(directory: Path, files: Mapping[str, Mapping[str, Any]], chunk_bytes: int = CHUNK_BYTES) -> Iterator[Chunk]:
    """The files of an artifact (``name -> {size, <hash>}``, read under ``directory``) as chunks.

    Every file yields at least one piece, so an empty file arrives too.
    """
    chunk: Chunk = []
    filled = 0
    for name in sorted(files):
        with (directory / name).open("rb") as f:
            offset = 0
            while True:
                data = f.read(max(chunk_bytes - filled, 1))
                if data or offset == 0:
                    chunk.append((name, offset, data))
                    filled += len(data)
                    offset += len(data)
                if filled >= chunk_bytes:
                    yield chunk
                    chunk, filled = [], 0
                if not data or offset >= files[name]["size"]:
                    break
    if chunk:
        yield chunk


class _Receiver:
    """One artifact being received into a staging directory of ``store``."""

    def __init__(self, store: Store, manifest: Mapping[str, Any]) -> None:
        self.manifest = manifest
        self.files: Mapping[str, Mapping[str, Any]] = manifest["files"]
        self.staging: Staging = store.begin(manifest["key"])
        self.got: dict[str, int] = {}
        self.hashes: dict[str, Any] = {}
        self.handles: dict[str, BinaryIO] = {}

    def add(self, chunk: Chunk) -> None:
        for name, offset, data in chunk:
            meta = self.files.get(name)
            if meta is None:
                raise ShipError(f"{self._what()}: a piece of {name!r}, which its manifest does not list")
            if offset != self.got.get(name, 0):
                raise ShipError(f"{self._what()}: {name} piece at byte {offset}, expected byte {self.got.get(name, 0)}")
            if offset + len(data) > meta["size"]:
                raise ShipError(f"{self._what()}: {name} grew past the {meta['size']} bytes of its manifest")
            f = self.handles.get(name)
            if f is None:
                try:
                    target = self.staging.writer.path(name)
                except ValueError as exc:  # a name that leaves the artifact, or one the engine reserves
                    raise ShipError(f"{self._what()}: {exc}") from exc
                known = record_hash(meta)
                if known is None:
                    raise ShipError(f"{self._what()}: {name} has no known checksum in its manifest")
                f = self.handles[name] = target.open("wb")
                self.hashes[name] = new_hasher(known[0])
            f.write(data)
            self.hashes[name].update(data)
            self.got[name] = offset + len(data)

    def commit(self, store: Store) -> Artifact:
        self._close()
        for name, meta in self.files.items():
            if self.got.get(name) != meta["size"] or name not in self.hashes:
                raise ShipError(f"{self._what()}: {name} arrived with {self.got.get(name, 0)} of {meta['size']} bytes")
            algorithm, want = record_hash(meta)
            if self.hashes[name].hexdigest() != want:
                raise ShipError(f"{self._what()}: {name} fails its {algorithm} checksum")
        fields = {k: v for k, v in self.manifest.items() if k not in _STORE_FIELDS}
        return store.commit(self.staging, None, fields)

    def abort(self) -> None:
        self._close()
        self.staging.abort()

    def _close(self) -> None:
        for f in self.handles.values():
            f.close()
        self.handles.clear()

    def _what(self) -> str:
        return f"artifact {self.manifest['key'][:12]} ({self.manifest.get('name', '?')})"


def receive(store: Store, manifest: Mapping[str, Any], incoming: Iterable[Chunk]) -> Artifact:
    """Commit the artifact ``manifest`` describes from ``incoming`` chunks, atomically.

    Under the key's lock: if the store already holds the artifact (verified), ``incoming`` is not
    read at all. Raises :class:`ShipError` (and commits nothing) on anything incomplete or damaged.
    """
    key = manifest["key"]
    if manifest.get("schema") != MANIFEST_SCHEMA or not isinstance(manifest.get("files"), Mapping):
        raise ShipError(f"artifact {str(key)[:12]}: its manifest is not one this armstone writes")
    with store.lock(key):
        art = store.lookup(key)
        if art is not None:
            return art
        rx = _Receiver(store, manifest)
        try:
            for chunk in incoming:
                rx.add(chunk)
            return rx.commit(store)
        except BaseException:
            rx.abort()
            raise


def file_manifest(path: Path, sha256: str | None = None) -> dict[str, Any]:
    """A one-file artifact holding ``path``: how an input file a config names travels.

    Its key is ``file-<sha256>``, so a node keeps one copy of each content, under the file's own
    name (loaders that go by the extension still see ``part.stl``).
    """
    digest = sha256 or sha256_file(path)
    return {"schema": MANIFEST_SCHEMA, "key": f"file-{digest}", "stage": "file", "name": path.name, "config": {},
            "inputs": {}, "metrics": {}, "files": {path.name: {"size": path.stat().st_size, "sha256": digest}}}
