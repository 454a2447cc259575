"""Ray as an executor: ``ctx.map`` inside stages on a local Ray instance or a running cluster.

``address=None`` starts a local Ray instance for this process, listening on loopback only
(stopped on close); otherwise it joins the cluster at ``address`` as :mod:`ray_connect
<armstone.pipeline.ray_connect>` explains (token authentication included). Ray retries a task
whose worker died. Sweeps use :mod:`armstone.pipeline.sweep_ray` on top of the same connection.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable, Iterable, Iterator
from typing import Any

from armstone.pipeline.executor import default_workers

_RETRIES = 3


def driver_env() -> dict[str, str]:
    """Variables a worker needs from the driver's environment (plugins and where they import from)."""
    return {k: v for k, v in os.environ.items() if k in ("ARMSTONE_PLUGINS", "PYTHONPATH")}


def ray_init(address: str | None, workers: int | None, env: dict[str, str] | None = None) -> bool:
    """Connect to (or start) Ray; True if this call started it.

    Ray is imported only after the connection is prepared: some of its settings are read at import.
    """
    ray = sys.modules.get("ray")
    if ray is not None and ray.is_initialized():
        return False
    from armstone.pipeline.ray_connect import join, start_local

    env = driver_env() if env is None else env
    if address:
        join(address, env)
    else:
        start_local(workers or default_workers(), env)
    return True


class RayExecutor:
    """``map(fn, items)`` as Ray tasks, all submitted at once; results in item order as they finish.

    With an ``address``, the cluster is joined here, so a wrong address or a missing token is
    reported before any stage runs; a local instance starts on the first ``map``. ``node`` (a Ray
    node id) keeps every task on that node: a shipped stage's items name files only its node has.
    """

    def __init__(self, address: str | None = None, workers: int | None = None, node: str | None = None) -> None:
        self.address = address
        self.workers = workers or default_workers()
        self.node = node
        self._started: bool | None = ray_init(address, self.workers) if address else None

    def map(self, fn: Callable[[Any], Any], items: Iterable[Any]) -> Iterator[Any]:
        import ray

        if self._started is None:
            self._started = ray_init(self.address, self.workers)
        remote = ray.remote(max_retries=_RETRIES)(fn)
        if self.node is not None:
            from ray.util.scheduling_strategies import NodeAffinitySchedulingStrategy

            remote = remote.options(scheduling_strategy=NodeAffinitySchedulingStrategy(self.node, soft=False))
        refs = [remote.remote(x) for x in items]
        return (ray.get(ref) for ref in refs)

    def close(self) -> None:
        if self._started:
            import ray

            ray.shutdown()
        self._started = None
