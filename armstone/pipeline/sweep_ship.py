"""The driver's side of ship mode: input artifacts out to the workers, finished artifacts home.

Each input artifact (and each file a config names) is put into Ray's object store once per sweep,
as chunks the driver owns, and stays there while a task still to finish needs it. A worker pulls
the chunks its node lacks (:func:`armstone.pipeline.sweep_worker.run_shipped_stage`). When a
stage has run, the driver streams its artifact back from a task pinned to the node that holds
it (:func:`~armstone.pipeline.sweep_worker.read_artifact`) and commits it through
:func:`armstone.pipeline.ship.receive`: verified file by file, committed with one rename, or not
at all. :func:`choose_store_mode` decides ``auto``.
"""

from __future__ import annotations

import os
import secrets
import shutil
import time
from collections import Counter
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from armstone.errors import ArmstoneError
from armstone.pipeline.artifact import Artifact
from armstone.pipeline.errors import StoreError
from armstone.pipeline.ship import Chunk, chunks, file_manifest, receive
from armstone.pipeline.store import Store
from armstone.pipeline.sweep_worker import read_artifact, sees_store

_PROBE_TIMEOUT_S = 120.0


def _on_node(node_id: str) -> Any:
    from ray.util.scheduling_strategies import NodeAffinitySchedulingStrategy

    return NodeAffinitySchedulingStrategy(node_id, soft=False)


class Shipper:
    """Shipments of one sweep: ``request`` turns a stage request into a shipped one; ``bring_home``."""

    def __init__(self, store: Store) -> None:
        import ray

        self.store = store
        self._sent: dict[str, dict[str, Any]] = {}
        self._users: Counter[str] = Counter()
        self._read = ray.remote(num_cpus=0, max_retries=0)(read_artifact)

    def _ship(self, manifest: dict[str, Any], directory: Path) -> dict[str, Any]:
        import ray

        return {"manifest": manifest, "chunks": [ray.put(c) for c in chunks(directory, manifest["files"])]}

    def _artifact(self, key: str) -> str:
        if key not in self._sent:
            art = self.store.lookup(key)
            if art is None:
                raise StoreError(f"input artifact {key[:12]} is not in the store {self.store.root}")
            self._sent[key] = self._ship(art.manifest, art.dir)
        return key

    def _file(self, path: Path, planned_sha256: str) -> str:
        man = file_manifest(path)
        if man["key"] != f"file-{planned_sha256}":
            raise ArmstoneError(f"{path} changed since the sweep planned it; run the sweep again to plan with the new file")
        if man["key"] not in self._sent:
            self._sent[man["key"]] = self._ship(man, path.parent)
        return man["key"]

    def request(self, req: dict[str, Any]) -> tuple[dict[str, Any], list[str]]:
        """What a worker with no access to the driver's files needs to run the stage of ``req``, and
        the shipments it uses (to :meth:`release` when the stage is finished)."""
        r = req["resolved"]
        inputs = {slot: [self._artifact(k) for k in v] if isinstance(v, list) else self._artifact(v)
                  for slot, v in r["input_keys"].items()}
        files = {rel: self._file(Path(path), r["file_hashes"][rel]) for rel, path in r["file_paths"].items()}
        used = [k for v in inputs.values() for k in (v if isinstance(v, list) else [v])] + list(files.values())
        self._users.update(used)
        return {
            **{k: req[k] for k in ("pipeline", "stage", "stage_key", "env", "workers", "executor")},
            **{k: r[k] for k in ("kind", "stage_def", "config", "file_hashes")},
            "inputs": {slot: [self._sent[k] for k in v] if isinstance(v, list) else self._sent[v]
                       for slot, v in inputs.items()},
            "files": {rel: self._sent[k] for rel, k in files.items()},
        }, used

    def release(self, used: list[str]) -> None:
        """A stage that used these shipments is finished (or given up): drop those no other task needs."""
        for k in used:
            self._users[k] -= 1
            if self._users[k] <= 0:
                del self._users[k]
                self._sent.pop(k, None)

    def bring_home(self, result: dict[str, Any]) -> Artifact:
        """Fetch the artifact a worker reported from its node, verify it, commit it to the store."""
        import ray

        got = [0]

        def incoming() -> Iterator[Chunk]:
            for ref in self._read.options(scheduling_strategy=_on_node(result["node"])).remote(result["key"]):
                chunk = ray.get(ref)
                got[0] += sum(len(data) for _, _, data in chunk)
                yield chunk

        t0 = time.perf_counter()
        art = receive(self.store, result["manifest"], incoming())
        result.setdefault("ship", {}).update(out_bytes=got[0], out_s=time.perf_counter() - t0)
        return art


def choose_store_mode(store: Store, label: Callable[[str], str]) -> tuple[str, str]:
    """``auto``: (``shared`` or ``ship``, why), from whether every node with CPUs sees the store."""
    import ray

    nonce = secrets.token_hex(16)
    probe = store.root / "tmp" / f"ship-probe.{os.getpid()}.{nonce[:8]}"  # a name `artifacts gc` clears
    probe.mkdir(parents=True)
    try:
        (probe / "nonce").write_text(nonce)
        task = ray.remote(num_cpus=0, max_retries=0)(sees_store)
        nodes = [n["NodeID"] for n in ray.nodes() if n.get("Alive") and n.get("Resources", {}).get("CPU", 0) > 0]
        rel = str((probe / "nonce").relative_to(store.root))
        refs = [task.options(scheduling_strategy=_on_node(n)).remote(str(store.root), rel, nonce) for n in nodes]
        try:
            seen = ray.get(refs, timeout=_PROBE_TIMEOUT_S)
        except Exception as exc:
            raise ArmstoneError(f"--store-mode auto: the nodes did not answer whether they see {store.root} "
                                f"({type(exc).__name__}); give --store-mode ship or shared") from exc
    finally:
        shutil.rmtree(probe, ignore_errors=True)
    blind = sorted(label(n) for n, ok in seen if not ok)  # in one order: Ray lists its nodes in any
    if blind:
        return "ship", f"{', '.join(blind)} cannot see {store.root}"
    return "shared", f"all {len(seen)} node(s) see {store.root}"
