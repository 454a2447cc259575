"""What the simulate stage's memo saves when a fault is added to one layer (issue 18).

    python benchmarks/bench_simulate_memo.py              # 3 repeats on the tests' two-layer band task
    python benchmarks/bench_simulate_memo.py --repeats 5

The real stage (pybullet, the MPC, the MCAP writer) on test_simulate_stage's band task (two layers
of 11.7 s). A clean run fills the memo; then each repeat adds an e-stop to layer 0 at another time
(a new config: layer 0 is simulated, layer 1 is found in the memo) and runs the same config once
more on an empty store (both layers simulated). Medians of wall and CPU time of the stage run,
the memo's write time per layer and its size on disk (wall-clock figures: this file only).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "integration"))


def _timed(fn):
    w, c = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - w, time.process_time() - c


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()

    from stage_runner import run_stage
    from test_simulate_stage import _config, _inputs

    from armstone.pipeline.store import Store
    from armstone.stages.simulate import STAGE

    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        store = Store(tmp / "memo-store")
        inputs = _inputs(store)
        clean, w0, c0 = _timed(lambda: run_stage(STAGE, _config(), inputs, tmp, store=store))
        print(f"clean run (fills the memo, includes imports): wall {w0:.2f} s, CPU {c0:.2f} s")
        rows = {"with memo": [], "without memo": []}
        memo_write = [clean.timings[f"layer{L}.write_memo_s"] for L in (0, 1)]
        for r in range(args.repeats):
            faults = {"events": [{"kind": "estop", "layer": 0, "t_s": 5.0 + 0.5 * r, "duration_s": 1.0}],
                      "recovery": {"enabled": False}}
            art, w, c = _timed(lambda: run_stage(STAGE, _config(faults=faults), inputs, tmp, store=store))
            assert {u["unit"]: u["reused"] for u in art.manifest["memo"]} == {"layer0": False, "layer1": True}
            rows["with memo"].append((w, c))
            memo_write.append(art.timings["layer0.write_memo_s"])
            fresh_store = Store(tmp / f"fresh{r}")
            fresh_inputs = _inputs(fresh_store)
            _, w, c = _timed(lambda: run_stage(STAGE, _config(faults=faults), fresh_inputs, tmp, store=fresh_store))
            rows["without memo"].append((w, c))
        for name, vals in rows.items():
            print(f"fault added to layer 0, {name:>12}: wall median {statistics.median(v[0] for v in vals):.2f} s, "
                  f"CPU median {statistics.median(v[1] for v in vals):.2f} s ({len(vals)} runs)")
        size = sum(p.stat().st_size for p in (store.root / "memo" / "simulate").rglob("*") if p.is_file())
        n = len([p for p in (store.root / "memo" / "simulate").iterdir() if not p.name.startswith(".")])
        layer1 = sum(p.stat().st_size for p in (clean.dir / "layer1").rglob("*") if p.is_file())
        print(f"memo write per layer: median {statistics.median(memo_write) * 1e3:.0f} ms wall; "
              f"{n} entries, {size / n / 1e6:.2f} MB each on average (layer 1's artifact files: {layer1 / 1e6:.2f} MB)")


if __name__ == "__main__":
    main()
