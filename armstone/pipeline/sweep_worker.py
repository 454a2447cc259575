"""What a sweep's workers run: one stage of one point, against the driver's store or shipped.

``shared`` (:func:`run_stage_task`): the worker loads the point's pipeline from its files and runs
the stage against the store at the driver's path, which it must see (one machine, or a shared
file system).

``ship`` (:func:`run_shipped_stage`): the worker sees none of the driver's files. It receives the
resolved stage (its config, the files that config names, and its input artifacts as chunks in
Ray's object store), checks that it makes the key the driver planned, runs the stage against a
store local to its node, and keeps the artifact there for the driver to fetch in chunks
(:func:`read_artifact`). The node-local store also caches what arrived, so a map shipped to a
node once serves every later stage on that node; parallel work inside a shipped stage
(``ctx.map``) stays on its node, whose store holds the files its items name. It lives in ``$ARMSTONE_SHIP_DIR`` (set it on
``ray start``) or in the node's temporary directory; anything in it may be deleted at any time.
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from armstone.errors import ArmstoneError
from armstone.pipeline.artifact import Artifact
from armstone.pipeline.executor import LocalExecutor
from armstone.pipeline.files import file_fields
from armstone.pipeline.keys import key_material, stage_key
from armstone.pipeline.progress import Reporter
from armstone.pipeline.runner import Decision, Runner, pipeline_keys
from armstone.pipeline.ship import Chunk, chunks, receive
from armstone.pipeline.spec import Pipeline, ResolvedStage, load_pipeline
from armstone.pipeline.stage import StageDef
from armstone.pipeline.store import Store
from armstone.pipeline.yamlsrc import Loc


def ship_cache_root() -> Path:
    """This node's store for shipped artifacts."""
    env = os.environ.get("ARMSTONE_SHIP_DIR")
    return Path(env) if env else Path(tempfile.gettempdir()) / f"armstone-ship-{os.getuid()}"


def node_id() -> str | None:
    """The Ray node this process runs on (None outside Ray; a local pool worker never imports Ray)."""
    ray = sys.modules.get("ray")
    return ray.get_runtime_context().get_node_id() if ray is not None and ray.is_initialized() else None


def _setup(req: dict[str, Any], same_node: bool = False) -> Any:
    """Apply the driver's environment; the executor for parallel work inside the stage.

    On Ray that work goes to the same cluster; with ``same_node``, to this node only.
    """
    for k, v in req.get("env", {}).items():
        os.environ.setdefault(k, v)
    if req.get("executor") == "ray":
        from armstone.pipeline.ray_executor import RayExecutor

        return RayExecutor(workers=req.get("workers", 1), node=node_id() if same_node else None)
    return LocalExecutor(req.get("workers", 1))


def run_stage_task(req: dict[str, Any]) -> dict[str, Any]:
    """Worker side of the local pool and of Ray's shared mode: one stage against the driver's store."""
    inner = _setup(req)
    root = Path(req["store"])
    if not (root / "artifacts").is_dir():
        where = f"node {node_id()[:12]}" if node_id() else "this worker"
        raise ArmstoneError(f"{req['stage']}: {where} does not see the store {root}; run the sweep with "
                            "--store-mode ship (or auto) on a cluster without a shared file system")
    p = load_pipeline(Path(req["pipeline"]), req["registry"], req["overrides"])
    key = pipeline_keys(p)[0][req["stage"]]
    if key != req["stage_key"]:  # a config or pipeline file was edited after the sweep planned this run
        raise ArmstoneError(
            f"{req['stage']}: its files changed since the sweep started (key {req['stage_key'][:12]} planned, "
            f"{key[:12]} now); run the sweep again to plan with the new files"
        )
    runner = Runner(Store(root), Reporter(quiet=True, plain=True), inner)
    art = runner.run_stage(p, req["stage"])
    return {"key": art.key, "metrics": art.metrics, "node": node_id()}


def run_shipped_stage(req: dict[str, Any]) -> dict[str, Any]:
    """Worker side of ship mode (see the module docstring); the artifact stays in this node's store."""
    import ray

    inner = _setup(req, same_node=True)  # the stage's items may name its input files, which only this node has
    cache = Store(ship_cache_root())
    pulled = [0]

    def pull(refs: list[Any]) -> Iterator[Chunk]:
        for ref in refs:
            chunk = ray.get(ref)
            pulled[0] += sum(len(data) for _, _, data in chunk)
            yield chunk

    def fetch(shipment: dict[str, Any]) -> Artifact:
        return receive(cache, shipment["manifest"], pull(shipment["chunks"]))

    t0 = time.perf_counter()
    inputs: dict[str, Artifact | list[Artifact]] = {
        slot: [fetch(s) for s in v] if isinstance(v, list) else fetch(v) for slot, v in req["inputs"].items()}
    paths = {rel: fetch(s).path(s["manifest"]["name"]) for rel, s in req["files"].items()}
    t_in = time.perf_counter() - t0
    st, material = _resolved(req, paths, inputs)
    p = Pipeline(req["pipeline"], Path(req["pipeline"]), Path("."), "", {st.name: st})
    decision = Decision(st.name, st.kind, req["stage_key"], "missing", "shipped by the sweep", "run")
    art = Runner(cache, Reporter(quiet=True, plain=True), inner)._stage(p, st, decision, material, inputs)
    return {"key": art.key, "metrics": art.metrics, "manifest": art.manifest, "node": node_id(),
            "ship": {"in_bytes": pulled[0], "in_s": t_in}}


def _resolved(req: dict[str, Any], paths: dict[str, Path],
              inputs: dict[str, Artifact | list[Artifact]]) -> tuple[ResolvedStage, dict[str, Any]]:
    """The stage as the driver resolved it, with this node's copies of its files; its key checked."""
    sd: StageDef = req["stage_def"]
    config_json = req["config"]
    model = sd.config.model_validate(config_json)
    if model.model_dump(mode="json") != config_json:
        raise ArmstoneError(f"{req['stage']}: this node reads the {req['kind']} config differently from the driver; "
                            "install the same armstone on every node")
    for key_path, rel in list(file_fields(model)):
        _set_path(model, key_path, str(paths[rel]))
    input_keys = {slot: ([a.key for a in v] if isinstance(v, list) else v.key) for slot, v in sorted(inputs.items())}
    material = key_material(req["kind"], sd.version, config_json, input_keys, req["file_hashes"])
    if stage_key(material) != req["stage_key"]:
        raise ArmstoneError(f"{req['stage']}: this node makes key {stage_key(material)[:12]} where the driver planned "
                            f"{req['stage_key'][:12]} (version {sd.version} of {req['kind']} here); install the same "
                            "armstone on every node")
    st = ResolvedStage(req["stage"], req["kind"], sd, model, config_json, dict(req["file_hashes"]), {}, Loc("<shipped>"))
    return st, material


def _set_path(model: Any, path: tuple[Any, ...], value: str) -> None:
    obj = model
    for k in path[:-1]:
        obj = obj[k] if isinstance(obj, list | dict) else getattr(obj, k)
    setattr(obj, path[-1], value)


def read_artifact(key: str) -> Iterator[Chunk]:
    """The artifact ``key`` from this node's store, chunk by chunk (a Ray streaming generator)."""
    art = Store(ship_cache_root()).lookup(key)
    if art is None:
        raise ArmstoneError(f"node {(node_id() or '?')[:12]} no longer holds artifact {key[:12]} in {ship_cache_root()}")
    yield from chunks(art.dir, art.manifest["files"])


def sees_store(root: str, probe: str, nonce: str) -> tuple[str | None, bool]:
    """(this node, whether it sees the driver's store): the file ``probe`` under ``root`` holds ``nonce``."""
    path = Path(root) / probe
    try:
        ok = path.read_text() == nonce
    except OSError:
        ok = False
    return node_id(), ok
