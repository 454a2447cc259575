"""One layer's closed loop, CPU per simulated second: this checkout against another revision, paired
(issue 16's target: realtime_factor_cpu >= 80 on every layer).

    .venv/bin/armstone pipeline run smoke --until regions      # once: the inputs, in ./.armstone
    .venv/bin/python benchmarks/bench_layer_cpu.py --vs integ [--pipeline smoke] [--layer 0] [--repeat 5]

Each repeat runs ``armstone pipeline run PIPELINE --only simulate --force simulate --set
simulate.layers=[LAYER] --workers 1`` (the layer in this process) with this checkout's code and, with
``--vs REV``, with that revision's ``armstone`` package (``git archive`` into a temporary folder put
first on the path, ahead of the editable install; the pipeline and config files are this checkout's), one after the other, so
a drift of the shared machine's speed touches both alike. Both run on a copy of the store's artifacts
without its memo (a memo hit would skip the simulation). Per run it reads the stage's own figures for
the layer: ``cpu_s`` (the loop thread's CPU time), ``wall_s`` and ``realtime_factor_cpu``; it prints
their medians and the median of the paired ratios (this / REV). The revision's first run also compiles
its numba kernels into its folder's cache: a warm-up pair is run and not counted.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import tempfile
from pathlib import Path

from other_revision import armstone_command, extract_revision  # beside this file: run as a script

ROOT = Path(__file__).resolve().parents[1]


def _run(pipeline: str, layer: int, store: Path, runs: Path, code: Path | None) -> dict[str, float]:
    shutil.rmtree(store / "memo", ignore_errors=True)
    argv = ["armstone", "pipeline", "run", pipeline, "--only", "simulate", "--force", "simulate", "--set",
            f"simulate.layers=[{layer}]", "--workers", "1", "--quiet", "--store", str(store), "--runs-dir", str(runs)]
    cmd = armstone_command(argv, code)
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit(f"simulate failed ({r.returncode}):\n{r.stderr[-3000:]}")
    newest = max(runs.rglob("metrics.json"), key=lambda p: p.stat().st_mtime)
    sim = json.loads(newest.read_text())["simulate"]
    return {k: float(sim[f"layer{layer}.{k}"]) for k in ("cpu_s", "wall_s", "realtime_factor_cpu", "simulated_s")}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pipeline", default="smoke")
    ap.add_argument("--layer", type=int, default=0)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--vs", default=None, help="git revision to compare against (its armstone package)")
    ap.add_argument("--store", type=Path, default=ROOT / ".armstone", help="store holding the inputs")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        store = d / "store"
        shutil.copytree(args.store, store, ignore=shutil.ignore_patterns("memo", "tmp", "trash", "locks"))
        code = None
        if args.vs is not None:
            code = extract_revision(args.vs, d / "vs")
        labels = {"this": None} if code is None else {"this": None, args.vs: code}
        rows: dict[str, list[dict[str, float]]] = {k: [] for k in labels}
        for i in range(args.repeat + (1 if code is not None else 0)):
            for label, c in labels.items():
                m = _run(args.pipeline, args.layer, store, d / "runs" / label, c)
                if code is None or i > 0:
                    rows[label].append(m)
        sim_s = rows["this"][0]["simulated_s"]
        print(f"{args.pipeline} layer {args.layer} ({sim_s:.1f} s simulated), {args.repeat} run(s) each, medians "
              f"(shared machine; load average now {', '.join(f'{x:.1f}' for x in os.getloadavg())})")
        for label, ms in rows.items():
            med = {k: statistics.median(m[k] for m in ms) for k in ms[0]}
            print(f"  {label:10s} loop cpu {med['cpu_s']:6.2f} s  wall {med['wall_s']:6.2f} s  "
                  f"realtime_factor_cpu {med['realtime_factor_cpu']:6.1f}  "
                  f"(cpu min {min(m['cpu_s'] for m in ms):.2f}, max {max(m['cpu_s'] for m in ms):.2f})")
        if code is not None:
            ratio = statistics.median(a["cpu_s"] / b["cpu_s"] for a, b in zip(rows["this"], rows[args.vs]))
            print(f"  loop cpu this / {args.vs}: {ratio:.3f} (median of the paired ratios)")


if __name__ == "__main__":
    main()
