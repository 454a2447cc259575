"""Where a stage's parallel work runs: in-process, or a local process pool."""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import ProcessPoolExecutor
from typing import Any


def default_workers() -> int:
    """``$ARMSTONE_WORKERS`` or the number of cores this process may use."""
    env = os.environ.get("ARMSTONE_WORKERS")
    if env:
        return max(1, int(env))
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


class LocalExecutor:
    """``map(fn, items)`` over a pool of ``workers`` processes (spawned: no inherited threads).

    One item, or one worker, runs in-process. Results keep the order of the items and come as
    they finish (all items are submitted at once), so a caller can count progress.
    """

    def __init__(self, workers: int | None = None) -> None:
        self.workers = workers or default_workers()
        self._pool: ProcessPoolExecutor | None = None

    def map(self, fn: Callable[[Any], Any], items: Iterable[Any]) -> Iterator[Any]:
        items = list(items)
        if self.workers <= 1 or len(items) <= 1:
            return map(fn, items)
        if self._pool is None:
            ctx = multiprocessing.get_context("spawn")
            self._pool = ProcessPoolExecutor(max_workers=self.workers, mp_context=ctx)
        return self._pool.map(fn, items)

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None
