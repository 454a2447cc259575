"""A memo entry simulate cannot write is warned about and left out; the stage goes on
(armstone.stages.simulate_memo.memo_store, and memo_commit for a copy a worker made)."""

from __future__ import annotations

import logging

import numpy as np

from armstone.pipeline.memo import Memo
from armstone.sim.trace import _ARRAYS, SimTrace
from armstone.stages.simulate_memo import memo_commit, memo_store


def _trace(n: int = 4) -> SimTrace:
    rng = np.random.default_rng(0)
    arrays = {name: rng.normal(size=(n,) + tuple(2 if t is None else t for t in tail)) for name, tail in _ARRAYS.items()}
    arrays.update(extruding=np.ones(n, bool), mpc_update=np.ones(n, bool), iterations=np.ones(n, np.int64))
    return SimTrace(layer=0, barrier_names=["a", "b"], meta={"status": "complete"}, **arrays)


def test_an_entry_that_cannot_be_written_is_warned_about_and_not_committed(tmp_path, caplog):
    memo = Memo(tmp_path / "memo" / "simulate", tmp_path / "memo.lock")
    entry = memo.get("k" * 64, label="layer0")
    entry.dir.parent.mkdir(parents=True, exist_ok=True)
    entry.dir.write_text("not a folder")  # its staging folder cannot be made: what the write meets
    with caplog.at_level(logging.WARNING):
        memo_store(entry, _trace(), None, logging.getLogger("test"))
    memo.close()
    assert not entry.done and memo.used() == []
    assert "layer0: its memo entry could not be stored" in caplog.text
    assert not (tmp_path / "memo" / "simulate" / ("k" * 64)).exists()


def test_a_written_entry_is_committed(tmp_path):
    memo = Memo(tmp_path / "memo" / "simulate", tmp_path / "memo.lock")
    entry = memo.get("k" * 64, label="layer0")
    memo_store(entry, _trace(), None, logging.getLogger("test"))
    memo.close()
    assert entry.done and [u["unit"] for u in memo.used()] == ["layer0"]


def test_a_copy_made_on_a_worker_is_committed_as_written_here(tmp_path):
    from armstone.sim.trace_exact import load_result, save_result

    made = tmp_path / "made"
    save_result(made, _trace(), (1.5, "why"))
    memo = Memo(tmp_path / "memo" / "simulate", tmp_path / "memo.lock")
    entry = memo.get("k" * 64, label="layer0")
    memo_commit(entry, {p.name: p.read_bytes() for p in made.iterdir()}, logging.getLogger("test"))
    memo.close()
    assert entry.done and [u["unit"] for u in memo.used()] == ["layer0"]
    trace, diverged = load_result(entry.dir)
    assert diverged == (1.5, "why") and np.array_equal(trace.q, _trace().q)


def test_a_copy_that_cannot_be_written_is_warned_about_and_not_committed(tmp_path, caplog):
    memo = Memo(tmp_path / "memo" / "simulate", tmp_path / "memo.lock")
    entry = memo.get("k" * 64, label="layer1")
    entry.dir.parent.mkdir(parents=True, exist_ok=True)
    entry.dir.write_text("not a folder")
    with caplog.at_level(logging.WARNING):
        memo_commit(entry, {"result.npz": b"x"}, logging.getLogger("test"))
    memo.close()
    assert not entry.done and memo.used() == []
    assert "layer1: its memo entry could not be stored" in caplog.text
