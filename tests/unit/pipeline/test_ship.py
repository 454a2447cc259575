"""Artifacts in transit (armstone.pipeline.ship): chunks out, verified commit in, nothing half-shipped."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from armstone.pipeline.ship import ShipError, chunks, file_manifest, receive
from armstone.pipeline.store import MANIFEST_SCHEMA, Store


def _artifact(store: Store, rng: np.random.Generator) -> tuple[dict, Path]:
    """A committed artifact with a large file, small ones, an empty one and a nested one."""
    staging = store.begin("k" * 64)
    staging.writer.save_bytes("big.bin", rng.bytes(10_000))
    staging.writer.save_bytes("small.json", b'{"a": 1}\n')
    staging.writer.save_bytes("empty.txt", b"")
    staging.writer.save_bytes("layer0/trace.bin", rng.bytes(3_001))
    art = store.commit(staging, None, {"stage": "demo", "name": "demo", "config": {"x": 1}, "inputs": {},
                                       "metrics": {"m": 2.0}, "duration_s": 1.5})
    return art.manifest, art.dir


@pytest.mark.parametrize("chunk_bytes", [1, 700, 4096, 1 << 20])
def test_an_artifact_arrives_whole_whatever_the_chunk_size(tmp_path: Path, chunk_bytes: int) -> None:
    src, dst = Store(tmp_path / "a"), Store(tmp_path / "b")
    manifest, directory = _artifact(src, np.random.default_rng(chunk_bytes))
    sent = list(chunks(directory, manifest["files"], chunk_bytes))
    assert all(sum(len(d) for _, _, d in c) <= max(chunk_bytes, 1) for c in sent)
    assert sum(len(d) for c in sent for _, _, d in c) == sum(m["size"] for m in manifest["files"].values())
    art = receive(dst, manifest, iter(sent))
    assert art.key == manifest["key"] and dst.lookup(art.key) is not None
    assert art.manifest["files"] == manifest["files"]
    assert {k: v for k, v in art.manifest.items() if k not in ("started",)} == manifest
    for name in manifest["files"]:
        assert (art.dir / name).read_bytes() == (directory / name).read_bytes()
    assert not any((tmp_path / "b" / "tmp").iterdir())


def _corrupt(sent: list, which: str) -> list:
    sent = [list(c) for c in sent]
    if which == "cut short":
        return sent[:-1]
    if which == "damaged byte":
        name, off, data = sent[0][0]
        sent[0][0] = (name, off, bytes([data[0] ^ 1]) + data[1:])
    elif which == "out of order":
        sent[0], sent[1] = sent[1], sent[0]
    elif which == "unlisted file":
        sent[-1].append(("extra.bin", 0, b"x"))
    elif which == "escaping name":
        sent[-1].append(("../outside.bin", 0, b"x"))
    elif which == "too long":
        name, off, data = sent[-1][-1]
        sent[-1][-1] = (name, off, data + b"!")
    return sent


@pytest.mark.parametrize("which", ["cut short", "damaged byte", "out of order", "unlisted file", "escaping name",
                                   "too long"])
def test_nothing_half_shipped_is_ever_committed(tmp_path: Path, which: str) -> None:
    src, dst = Store(tmp_path / "a"), Store(tmp_path / "b")
    manifest, directory = _artifact(src, np.random.default_rng(3))
    sent = _corrupt(list(chunks(directory, manifest["files"], 4096)), which)
    with pytest.raises(ShipError):
        receive(dst, manifest, iter(sent))
    assert dst.lookup(manifest["key"]) is None and not dst.has(manifest["key"])
    assert not any((tmp_path / "b" / "tmp").iterdir()) and not (tmp_path / "outside.bin").exists()
    assert receive(dst, manifest, chunks(directory, manifest["files"], 4096)).key == manifest["key"]  # a clean resend


def test_a_transfer_interrupted_mid_way_leaves_nothing(tmp_path: Path) -> None:
    src, dst = Store(tmp_path / "a"), Store(tmp_path / "b")
    manifest, directory = _artifact(src, np.random.default_rng(4))

    def dying():
        for i, c in enumerate(chunks(directory, manifest["files"], 1000)):
            if i == 3:
                raise ConnectionError("the node went away")
            yield c

    with pytest.raises(ConnectionError):
        receive(dst, manifest, dying())
    assert not dst.has(manifest["key"]) and not any((tmp_path / "b" / "tmp").iterdir())


def test_an_artifact_already_in_the_store_is_not_received_again(tmp_path: Path) -> None:
    src = Store(tmp_path / "a")
    manifest, directory = _artifact(src, np.random.default_rng(5))

    def never():
        raise AssertionError("read the incoming chunks")
        yield

    assert receive(src, manifest, never()).key == manifest["key"]


def test_a_manifest_naming_a_file_outside_the_artifact_is_refused(tmp_path: Path) -> None:
    dst = Store(tmp_path / "b")
    files = {"../../outside.bin": {"size": 1, "sha256": "0" * 64}}
    man = {"schema": MANIFEST_SCHEMA, "key": "e" * 64, "stage": "x", "name": "x", "config": {}, "inputs": {}, "files": files}
    with pytest.raises(ShipError, match="without '..'"):
        receive(dst, man, iter([[("../../outside.bin", 0, b"x")]]))
    assert not (tmp_path / "outside.bin").exists() and not dst.has("e" * 64)


def test_a_manifest_of_another_schema_is_refused(tmp_path: Path) -> None:
    src, dst = Store(tmp_path / "a"), Store(tmp_path / "b")
    manifest, directory = _artifact(src, np.random.default_rng(6))
    with pytest.raises(ShipError, match="manifest"):
        receive(dst, {**manifest, "schema": 99}, chunks(directory, manifest["files"]))


def test_a_config_file_travels_as_a_one_file_artifact_under_its_own_name(tmp_path: Path) -> None:
    part = tmp_path / "part.stl"
    part.write_bytes(b"solid part\nendsolid part\n")
    man = file_manifest(part)
    art = receive(Store(tmp_path / "node"), man, chunks(part.parent, man["files"]))
    assert art.key.startswith("file-") and art.path("part.stl").read_bytes() == part.read_bytes()
