"""A layer's simulation result written without loss (armstone/sim/trace_exact.py): read back, it is the
trace the loop made, field for field and bit for bit, with ``meta`` in its own key order."""

from __future__ import annotations

import json

import numpy as np

from armstone.sim.trace import _ARRAYS, SimTrace
from armstone.sim.trace_exact import load_result, save_result


def _trace(n: int = 5) -> SimTrace:
    rng = np.random.default_rng(0)
    arrays = {}
    for name, tail in _ARRAYS.items():
        shape = (n,) + tuple(2 if t is None else t for t in tail)
        arrays[name] = rng.normal(size=shape)
    arrays["extruding"] = np.array([True, False, True, True, False])
    arrays["mpc_update"] = np.array([True, False, False, True, False])
    arrays["iterations"] = np.array([3, 0, 0, 2, 0])
    meta = {"status": "stopped", "seed": 3, "faults": [{"index": 0, "kind": "estop", "t_s": 5.0}],
            "recoveries": [{"t_detect_s": 5.0, "reason": "e-stop pressed", "detected_after_s": float("nan")}],
            "wall_time_s": 1.25, "cpu_time_s": 1.0}
    return SimTrace(layer=1, barrier_names=["a", "b"], meta=meta, **arrays)


def test_the_result_reads_back_bit_for_bit(tmp_path):
    tr = _trace()
    save_result(tmp_path, tr, (4.5, "stopped"))
    back, diverged = load_result(tmp_path)
    assert diverged == (4.5, "stopped")
    for name in _ARRAYS:
        a, b = np.asarray(getattr(tr, name)), np.asarray(getattr(back, name))
        assert a.dtype == b.dtype and a.tobytes() == b.tobytes(), name
    assert back.layer == 1 and back.barrier_names == ["a", "b"]
    # the same meta in the same order, wall-clock entries included (from the timings file)
    assert json.dumps(back.meta) == json.dumps(tr.meta)
    assert [list(f) for f in back.meta["faults"]] == [["index", "kind", "t_s"]]
    assert back.to_arrays().keys() == tr.to_arrays().keys()
    assert all(np.array_equal(v, back.to_arrays()[k]) for k, v in tr.to_arrays().items() if v.dtype != object)


def test_a_result_that_did_not_diverge(tmp_path):
    save_result(tmp_path, _trace(), None)
    assert load_result(tmp_path)[1] is None
