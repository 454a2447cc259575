"""The local executor's map: item order kept, results handed over as they finish."""

from __future__ import annotations

import time
from pathlib import Path

from armstone.pipeline.executor import LocalExecutor


def _square_last_waits(job: tuple[int, str]) -> int:
    """The last item waits until the caller has seen the first result (or gives up with -1)."""
    x, flag = job
    if x == 3:
        deadline = time.monotonic() + 30.0
        while not Path(flag).exists():
            if time.monotonic() > deadline:
                return -1
            time.sleep(0.01)
    return x * x


def test_pool_map_keeps_order_and_yields_before_the_last_item_is_done(tmp_path: Path) -> None:
    flag = tmp_path / "first-seen"
    ex = LocalExecutor(2)
    try:
        it = ex.map(_square_last_waits, [(x, str(flag)) for x in range(4)])
        first = next(it)
        flag.touch()  # only now may item 3 finish: an eager map would have waited it out
        assert [first, *it] == [0, 1, 4, 9]
    finally:
        ex.close()


def test_one_worker_runs_in_process_and_lazily() -> None:
    seen: list[int] = []

    def record(x: int) -> int:
        seen.append(x)
        return -x

    it = LocalExecutor(1).map(record, [1, 2, 3])
    assert next(it) == -1 and seen == [1]  # progress can be counted per item
    assert list(it) == [-2, -3] and seen == [1, 2, 3]


def test_a_worker_freezes_what_it_holds_when_it_exits() -> None:
    """After the exit functions (the interpreter runs them before its last collections), what the
    process held is frozen out of the collector's sight; not before."""
    import subprocess
    import sys

    code = ("import atexit, gc\n"
            "from armstone.pipeline.executor import freeze_at_exit\n"
            "freeze_at_exit()\n"
            "before = gc.get_freeze_count()\n"
            "atexit._run_exitfuncs()\n"
            "print(before, gc.get_freeze_count() > 1000)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert out == ["0", "True"]
