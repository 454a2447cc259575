"""The store on a temporary directory: a failed commit leaves nothing half-done, gc respects
locks and live processes, damage is found however it is made."""

from __future__ import annotations

import errno
import os
import subprocess
import sys
from pathlib import Path

import pytest

from armstone.pipeline import store as store_mod
from armstone.pipeline.errors import DamagedArtifact, StoreError
from armstone.pipeline.store import Store
from armstone.pipeline.store_gc import collect

KEY = "ab" * 32


def _fields() -> dict:
    return {"stage": "demo", "config": {}, "inputs": {}, "metrics": {}}


def _with_unit(store: Store):
    units = store.units(KEY)
    u = units["u0"]
    u.save_json("a.json", {"a": 1})
    u.commit(metrics={"m": 1.0}, timings={"wall_s": 0.5})
    staging = store.begin(KEY)
    staging.writer.save_json("b.json", {"b": 2})
    return units, staging


def test_a_commit_that_fails_on_a_full_disk_removes_its_staging_and_keeps_the_units(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    store = Store(tmp_path / "s")
    units, staging = _with_unit(store)

    def full(path, obj):
        raise OSError(errno.ENOSPC, "No space left on device", str(path))

    monkeypatch.setattr(store_mod, "write_json_atomic", full)
    with pytest.raises(StoreError, match="no space left while writing artifact"):
        store.commit(staging, units, _fields())
    monkeypatch.undo()
    assert not staging.dir.exists() and not list((store.root / "tmp").iterdir())
    assert not store.has(KEY)
    again = store.units(KEY)
    assert again["u0"].done and again["u0"].metrics == {"m": 1.0} and again["u0"].timings == {"wall_s": 0.5}
    art = store.commit(store.begin(KEY), again, _fields())
    assert art.files() == ["u0/a.json"] and not (art.dir / "u0" / "unit.json").exists()
    assert store.check(KEY) == []


def test_read_time_check_finds_bytes_changed_after_the_lookup(tmp_path: Path) -> None:
    store = Store(tmp_path / "s")
    units, staging = _with_unit(store)
    store.commit(staging, units, _fields())
    art = store.lookup(KEY)
    p = art.dir / "b.json"
    st = p.stat()
    p.write_text(p.read_text().replace("2", "3"))
    os.utime(p, ns=(st.st_atime_ns, st.st_mtime_ns))
    assert art.load_json("u0/a.json") == {"a": 1}
    with pytest.raises(DamagedArtifact, match="b.json fails its xxh3_128 checksum"):
        art.load_json("b.json")
    assert store.lookup(KEY) is None and not store.has(KEY)


def test_old_sha256_manifests_are_still_checked(tmp_path: Path) -> None:
    import hashlib
    import json

    store = Store(tmp_path / "s")
    d = store.artifact_dir(KEY)
    d.mkdir(parents=True)
    (d / "x.txt").write_text("hello")
    (d / "manifest.json").write_text(json.dumps({"schema": 1, "key": KEY, **_fields(), "files": {
        "x.txt": {"size": 5, "sha256": hashlib.sha256(b"hello").hexdigest()}}}))
    assert store.check(KEY) == []
    (d / "x.txt").write_text("hellO")
    assert store.check(KEY) == ["x.txt fails its sha256 checksum"]


def test_gc_keeps_what_a_held_lock_or_a_live_pid_owns(tmp_path: Path) -> None:
    store = Store(tmp_path / "s")
    units, staging = _with_unit(store)
    other = "cd" * 32
    sleeper = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        live = store.root / "tmp" / f"{other}.{sleeper.pid}.0"
        live.mkdir()
        dead = store.root / "tmp" / f"{other}.999999999.0"
        dead.mkdir()
        with store.lock(KEY):
            items = {it.path: it for it in collect(store, keep=set())}
        assert not items[f"units/{KEY}"].removed and "holds its lock" in items[f"units/{KEY}"].why
        assert not items[f"tmp/{staging.dir.name}"].removed
        assert not items[f"tmp/{live.name}"].removed and f"process {sleeper.pid} is alive" in items[f"tmp/{live.name}"].why
        assert items[f"tmp/{dead.name}"].removed and not dead.exists()
        assert (store.root / "units" / KEY / "u0" / "unit.json").exists() and staging.dir.exists() and live.exists()
    finally:
        sleeper.kill()
        sleeper.wait()
    items = {it.path: it for it in collect(store, keep=set())}
    assert items[f"units/{KEY}"].removed and items[f"tmp/{live.name}"].removed


def test_a_store_that_is_a_file_or_unreadable_is_a_store_error(tmp_path: Path) -> None:
    (tmp_path / "f").write_text("")
    with pytest.raises(StoreError, match="is not a directory"):
        Store(tmp_path / "f")
    with pytest.raises(StoreError, match="not a directory"):
        Store(tmp_path / "f" / "below")


def test_units_a_killed_commit_had_folded_in_are_put_back_by_the_next_writer(tmp_path: Path) -> None:
    store = Store(tmp_path / "s")
    units, staging = _with_unit(store)
    hold = staging.dir.with_name(staging.dir.name + ".units")  # what commit() does before it hashes
    hold.mkdir()
    os.rename(units.root / "u0", staging.dir / "u0")
    os.rename(staging.dir / "u0" / "unit.json", hold / "u0.json")
    assert not store.units(KEY)["u0"].done
    with store.lock(KEY):
        gone = store.clean_staging(KEY)
    assert gone == [f"tmp/{staging.dir.name}"] and not list((store.root / "tmp").iterdir())
    again = store.units(KEY)["u0"]
    assert again.done and again.load_json("a.json") == {"a": 1}
