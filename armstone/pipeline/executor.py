"""Where a stage's parallel work runs: in-process, or a local process pool.

Pool workers die with the process that made them, even when it is killed with SIGKILL and has
no chance to shut its pool down: each worker asks the kernel for SIGKILL when its parent dies
(Linux ``PR_SET_PDEATHSIG``) and, on every platform, watches its parent's pid. A worker's own end
is quick: what its tasks left is frozen out of the collector's sight first (:func:`freeze_at_exit`).
"""

from __future__ import annotations

import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterable, Iterator
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # the pool's modules load with the first pool: a run whose stages are cached makes none
    from concurrent.futures import ProcessPoolExecutor

_PR_SET_PDEATHSIG = 1
#: How often a worker checks that its parent is alive, s (the fallback to the kernel's signal).
PARENT_POLL_S = 0.5


def default_workers() -> int:
    """``$ARMSTONE_WORKERS`` or the number of cores this process may use."""
    env = os.environ.get("ARMSTONE_WORKERS")
    if env:
        return max(1, int(env))
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def die_with_parent(parent_pid: int) -> None:
    """Pool initializer: end this worker as soon as ``parent_pid`` is gone.

    On Linux the kernel sends SIGKILL when the parent dies. A daemon thread also polls the parent
    pid (other platforms; and a parent that died before the signal was armed).
    """
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
        except (OSError, AttributeError):  # pragma: no cover - no prctl: the watch below still works
            pass
    if os.getppid() != parent_pid:
        os._exit(1)

    def watch() -> None:
        while True:
            time.sleep(PARENT_POLL_S)
            if os.getppid() != parent_pid:
                os._exit(1)

    threading.Thread(target=watch, name="armstone-parent-watch", daemon=True).start()


def freeze_at_exit() -> None:
    """At this process's exit, move every object it still holds out of the cycle collector's sight
    (``gc.freeze``) before the interpreter's last collections walk them all.

    A pool worker's tasks leave their modules' state behind (a simulation's: numba's registries,
    pybullet, placo, scipy); the collections of the interpreter's finalisation walked it for 1.2-1.5 s
    of wall time per worker (smoke's simulate, at a load of about 3-4; 0.1-0.2 s frozen), while the
    pool's shutdown waited for them. Nothing is kept that would have been freed: the process is
    ending, and its memory goes with it.
    """
    import atexit
    import gc

    atexit.register(gc.freeze)  # registered first, it runs after the exit functions registered later


def _init_worker(parent_pid: int) -> None:
    """Pool initializer: :func:`die_with_parent` and :func:`freeze_at_exit`."""
    die_with_parent(parent_pid)
    freeze_at_exit()


def worker_pool(workers: int) -> ProcessPoolExecutor:
    """A spawned process pool whose workers die with this process, and end quickly (:func:`freeze_at_exit`)."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    ctx = multiprocessing.get_context("spawn")
    return ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_init_worker,
                               initargs=(os.getpid(),))


class LocalExecutor:
    """``map(fn, items)`` over a pool of ``workers`` processes (spawned: no inherited threads).

    One item, or one worker, runs in-process. Results keep the order of the items and come as
    they finish (all items are submitted at once), so a caller can count progress. The workers
    die with this process (:func:`die_with_parent`).
    """

    def __init__(self, workers: int | None = None) -> None:
        self.workers = workers or default_workers()
        self._pool: ProcessPoolExecutor | None = None

    def map(self, fn: Callable[[Any], Any], items: Iterable[Any]) -> Iterator[Any]:
        items = list(items)
        if self.workers <= 1 or len(items) <= 1:
            return map(fn, items)
        if self._pool is None:
            self._pool = worker_pool(self.workers)
        return self._pool.map(fn, items)

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None
