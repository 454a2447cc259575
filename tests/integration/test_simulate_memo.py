"""A fault in one layer leaves every other layer's simulation alone (issue 18): the simulate stage
finds a layer whose closed loop is handed the same as an earlier run's in the store's memo and does
not simulate it again; what depends on the other layers (its log, its contact metrics) is made again
from the stored result, file for file as a run without the memo makes it.

The real stage (pybullet, the whole-body MPC, the MCAP writer) on test_simulate_stage's two-layer
band task; the reuse is what the stage reports (the artifact's manifest lists each memo entry it
used and whether it was reused), not a timing.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import pytest
from stage_runner import run_stage
from test_simulate_stage import _config, _inputs

from armstone.pipeline.artifact import is_timing_file
from armstone.pipeline.store import Store
from armstone.pipeline.store_gc import collect

pytestmark = pytest.mark.slow

#: An e-stop in layer 0 with recovery off: layer 0 stops there (no re-plan, so no irm input needed).
FAULT0 = {"events": [{"kind": "estop", "layer": 0, "t_s": 5.0, "duration_s": 1.0}], "recovery": {"enabled": False}}


def _stage():
    from armstone.stages.simulate import STAGE

    return STAGE


def _reused(art) -> dict[str, bool]:
    return {u["unit"]: u["reused"] for u in art.manifest["memo"]}


def _files(art, layer: int | None = None) -> dict[str, str]:
    """sha256 of each data file (every file but the timing sidecars), of one layer or all."""
    return {f: hashlib.sha256((art.dir / f).read_bytes()).hexdigest() for f in art.files()
            if not is_timing_file(f) and (layer is None or f.startswith(f"layer{layer}/"))}


def _results(art) -> dict[str, float]:
    return {k: v for k, v in art.metrics.items() if k not in art.timings}


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """The clean run, then the same config with a fault in layer 0, on one store."""
    tmp = tmp_path_factory.mktemp("memo")
    warnings: list[str] = []
    store = Store(tmp / "store", warn=warnings.append)
    inputs = _inputs(store)
    clean = run_stage(_stage(), _config(), inputs, tmp, store=store)
    faulted = run_stage(_stage(), _config(faults=FAULT0), inputs, tmp, store=store)
    return tmp, store, inputs, clean, faulted, warnings


def test_a_fault_in_layer_0_does_not_simulate_layer_1_again(runs):
    _, _, _, clean, faulted, warnings = runs
    assert _reused(clean) == {"layer0": False, "layer1": False}
    assert _reused(faulted) == {"layer0": False, "layer1": True}
    assert faulted.metrics["layer0.stopped"] == 1.0 and "layer0.stopped" not in clean.metrics
    c1, f1 = _files(clean, 1), _files(faulted, 1)
    for name in ("trace.npz", "bead.npz", "commands.csv"):
        assert c1[f"layer1/{name}"] == f1[f"layer1/{name}"]
    assert _files(clean, 0)["layer0/trace.npz"] != _files(faulted, 0)["layer0/trace.npz"]
    # the log draws layer 0's (shorter) bead and starts where layer 0 stopped: made again, not copied
    assert c1["layer1/log.mcap"] != f1["layer1/log.mcap"]
    assert not warnings


def test_the_reused_layer_gives_the_files_and_metrics_of_a_run_without_the_memo(runs, tmp_path):
    _, _, _, _, faulted, _ = runs
    store = Store(tmp_path / "fresh")
    fresh = run_stage(_stage(), _config(faults=FAULT0), _inputs(store), tmp_path, store=store)
    assert fresh.key == faulted.key and _reused(fresh) == {"layer0": False, "layer1": False}
    assert _files(fresh) == _files(faulted)
    assert _results(fresh) == _results(faulted)
    assert set(faulted.timings) == set(fresh.timings) - {"layer1.write_memo_s"}  # the reused layer wrote none


def test_a_reused_faulted_layer_gives_the_same_files(runs):
    tmp, store, inputs, _, faulted, _ = runs
    before, results = _files(faulted), _results(faulted)
    store.discard(faulted.key)
    again = run_stage(_stage(), _config(faults=FAULT0), inputs, tmp, store=store)
    assert again.key == faulted.key and _reused(again) == {"layer0": True, "layer1": True}
    assert _files(again) == before and _results(again) == results  # the faults' records in the log too


@pytest.mark.parametrize("change", [{"seed": 4}, {"mpc": {"mode": "hybrid", "ee_position_weight": 300.0}}],
                         ids=["seed", "mpc"])
def test_a_seed_or_mpc_change_simulates_every_layer_again(runs, change):
    tmp, store, inputs, clean, _, _ = runs
    art = run_stage(_stage(), _config(**change), inputs, tmp, store=store)
    assert _reused(art) == {"layer0": False, "layer1": False}
    assert {u["key"] for u in art.manifest["memo"]}.isdisjoint(u["key"] for u in clean.manifest["memo"])


def test_a_damaged_memo_entry_is_simulated_again_with_a_warning(runs):
    tmp, store, inputs, clean, _, warnings = runs
    (entry,) = [u["key"] for u in clean.manifest["memo"] if u["unit"] == "layer1"]
    path = store.root / "memo" / "simulate" / entry / "result.npz"
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0xFF
    path.write_bytes(bytes(data))
    fault2 = {**FAULT0, "events": [{**FAULT0["events"][0], "t_s": 6.0}]}
    art = run_stage(_stage(), _config(faults=fault2), inputs, tmp, store=store)
    assert _reused(art) == {"layer0": False, "layer1": False}
    assert any("memo entry layer1" in w and "damaged" in w for w in warnings)
    assert _files(art, 1)["layer1/trace.npz"] == _files(clean, 1)["layer1/trace.npz"]
    assert store.check_memo() == []


def test_gc_removes_the_memo_entries_no_kept_artifact_lists(runs):
    _, store, _, clean, faulted, _ = runs
    memo = store.root / "memo" / "simulate"
    listed = {u["key"] for u in faulted.manifest["memo"]}
    only_clean = {u["key"] for u in clean.manifest["memo"]} - listed
    assert only_clean  # clean's layer 0
    items = collect(store, {faulted.key} | {a.key for a in runs[2].values()})
    removed = {Path(i.path).name for i in items if i.removed and i.path.startswith("memo/")}
    assert only_clean <= removed and not removed & listed
    assert listed <= {p.name for p in memo.iterdir()}
