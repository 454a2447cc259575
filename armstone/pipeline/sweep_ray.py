"""A sweep's unique stage runs on Ray, with the store shared by every node or shipped to them.

Store modes (``--store-mode``):

- ``shared``: every worker reads and writes the driver's store path (one machine, or a file
  system every node mounts at that path). A node that does not see it says so and fails its stage.
- ``ship``: no file in common (:mod:`armstone.pipeline.sweep_ship`). Input artifacts go out
  through Ray's object store in chunks; the finished artifact comes back in chunks from the node
  that made it; the driver verifies and commits it atomically. A fetch that fails (the node died
  after the stage, a damaged byte) runs the stage again, at most ``_FETCH_RETRIES`` times.
- ``auto``: a tiny task on every node with CPUs looks for a file the driver wrote into its store;
  ``shared`` if every node sees it, ``ship`` otherwise.

Ray retries a stage whose worker died (``_RETRIES``); a lost worker's partial artifact is never
trusted, and finished checkpoint units in the store it wrote to are reused.
"""

from __future__ import annotations

from typing import Any

from armstone.pipeline.store import Store
from armstone.pipeline.sweep_worker import run_shipped_stage, run_stage_task

_RETRIES = 3
_FETCH_RETRIES = 2
STORE_MODES = ("shared", "ship", "auto")


class NodeLabels:
    """Short names of the cluster's nodes: ``ray start --node-name``, else the IP (plus the id if shared)."""

    def __init__(self) -> None:
        self._by_id: dict[str, str] = {}

    def _refresh(self) -> None:
        import ray

        nodes = ray.nodes()
        names = [n.get("NodeName") or n.get("NodeManagerAddress") or "?" for n in nodes]
        self._by_id = {n["NodeID"]: name if names.count(name) == 1 else f"{name}/{n['NodeID'][:6]}"
                       for n, name in zip(nodes, names)}

    def __call__(self, node_id: str | None) -> str:
        if node_id is None:
            return "?"
        if node_id not in self._by_id:
            self._refresh()
        return self._by_id.get(node_id, node_id[:12])

    def count(self) -> int:
        self._refresh()
        return len(self._by_id)


class RaySweepBackend:
    """Submits stage requests to Ray; ``wait`` reports finished ones as (handle, result, error)."""

    def __init__(self, store: Store, started: bool, store_mode: str = "auto") -> None:
        """On a Ray already initialised (:func:`~armstone.pipeline.ray_executor.ray_init`; ``started``:
        by this sweep, so ``close`` stops it)."""
        import ray

        self._started = started
        self.label = NodeLabels()
        self.nodes = self.label.count()
        self.why = "as asked"
        if store_mode == "auto":
            from armstone.pipeline.sweep_ship import choose_store_mode

            store_mode, self.why = choose_store_mode(store, self.label)
        self.mode = store_mode
        self.shipper: Any = None
        if store_mode == "ship":
            from armstone.pipeline.sweep_ship import Shipper

            self.shipper = Shipper(store)
        fn = run_shipped_stage if store_mode == "ship" else run_stage_task
        self._task = ray.remote(max_retries=_RETRIES, retry_exceptions=False)(fn)
        self._refs: dict[str, Any] = {}
        self._requests: dict[str, dict[str, Any]] = {}
        self._uses: dict[str, list[str]] = {}
        self._fetch_tries: dict[str, int] = {}

    def describe(self) -> str:
        return f"{self.nodes} Ray node(s), store mode {self.mode} ({self.why})"

    def submit(self, req: dict[str, Any]) -> str:
        h = req["stage_key"]
        if self.shipper is not None:
            self._requests[h], self._uses[h] = self.shipper.request(req)
        else:
            self._requests[h] = req
        self._refs[h] = self._task.remote(self._requests[h])
        return h

    def wait(self, handles: list[str]) -> tuple[list[tuple[str, dict[str, Any] | None, BaseException | None]], list[str]]:
        import ray

        by_ref = {self._refs[h]: h for h in handles}
        ready, _ = ray.wait(list(by_ref), num_returns=1)
        out: list[tuple[str, dict[str, Any] | None, BaseException | None]] = []
        for ref in ready:
            h = by_ref[ref]
            try:
                result = ray.get(ref)
            except Exception as exc:  # the task raised, or its worker died more often than retried
                out.append((h, None, _cause(exc)))
                self._release(h)
                continue
            result["node_label"] = self.label(result.get("node"))
            if self.shipper is not None:
                try:
                    self.shipper.bring_home(result)
                except Exception as exc:
                    self._fetch_tries[h] = self._fetch_tries.get(h, 0) + 1
                    if self._fetch_tries[h] <= _FETCH_RETRIES:  # the node left, or a chunk was damaged: run it again
                        self._refs[h] = self._task.remote(self._requests[h])
                        continue
                    out.append((h, result, _cause(exc)))
                    self._release(h)
                    continue
            out.append((h, result, None))
            self._release(h)
        return out, [h for h in handles if h not in {o[0] for o in out}]

    def _release(self, h: str) -> None:
        self._requests.pop(h, None)
        if self.shipper is not None:
            self.shipper.release(self._uses.pop(h, []))

    def close(self) -> None:
        if self._started:
            import ray

            ray.shutdown()


def _cause(exc: BaseException) -> BaseException:
    """The worker's own exception rather than Ray's wrapper (whose text carries a traceback)."""
    cause = getattr(exc, "cause", None)
    return cause if isinstance(cause, BaseException) else exc
