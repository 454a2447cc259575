"""Ray as an executor: ``ctx.map`` inside stages, and the unique stage runs of a sweep.

``address=None`` starts a local Ray instance for this process (stopped on close); otherwise it
joins the cluster at ``address``. Every worker must see the same store path (a shared file
system on a real cluster). Ray retries a task whose worker died; the store's atomic commits mean
a lost worker's partial artifact is never trusted, and its finished checkpoint units are reused.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable, Iterator
from typing import Any

from armstone.pipeline.executor import default_workers

_RETRIES = 3


def _init(address: str | None, workers: int | None, env: dict[str, str] | None = None) -> bool:
    """Connect to (or start) Ray; True if this call started it."""
    import ray

    if ray.is_initialized():
        return False
    env = env if env is not None else {k: v for k, v in os.environ.items() if k in ("ARMSTONE_PLUGINS", "PYTHONPATH")}
    kwargs: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False, "logging_level": "ERROR"}
    if env:
        kwargs["runtime_env"] = {"env_vars": env}
    if address:
        ray.init(address=address, **kwargs)
    else:
        ray.init(num_cpus=workers or default_workers(), **kwargs)
    return True


class RayExecutor:
    """``map(fn, items)`` as Ray tasks, all submitted at once; results in item order as they finish."""

    def __init__(self, address: str | None = None, workers: int | None = None) -> None:
        self.address = address
        self.workers = workers or default_workers()
        self._started: bool | None = None

    def map(self, fn: Callable[[Any], Any], items: Iterable[Any]) -> Iterator[Any]:
        import ray

        if self._started is None:
            self._started = _init(self.address, self.workers)
        remote = ray.remote(max_retries=_RETRIES)(fn)
        refs = [remote.remote(x) for x in items]
        return (ray.get(ref) for ref in refs)

    def close(self) -> None:
        if self._started:
            import ray

            ray.shutdown()
        self._started = None


class RaySweepBackend:
    """Submits :func:`armstone.pipeline.sweep_run.run_stage_task` requests to Ray."""

    def __init__(self, address: str | None, workers: int | None, env: dict[str, str]) -> None:
        import ray

        from armstone.pipeline.sweep_run import run_stage_task

        self._started = _init(address, workers, env)
        self._task = ray.remote(max_retries=_RETRIES, retry_exceptions=False)(run_stage_task)
        self._refs: dict[str, Any] = {}

    def submit(self, req: dict[str, Any]) -> str:
        self._refs[req["stage_key"]] = self._task.remote(req)
        return req["stage_key"]

    def wait(self, handles: list[str]) -> tuple[list[tuple[str, BaseException | None]], list[str]]:
        import ray

        by_ref = {self._refs[h]: h for h in handles}
        ready, rest = ray.wait(list(by_ref), num_returns=1)
        out: list[tuple[str, BaseException | None]] = []
        for ref in ready:
            try:
                ray.get(ref)
                out.append((by_ref[ref], None))
            except Exception as exc:  # the task raised, or its worker died more often than retried
                out.append((by_ref[ref], exc))
        return out, [by_ref[r] for r in rest]

    def close(self) -> None:
        if self._started:
            import ray

            ray.shutdown()
