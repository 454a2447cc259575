"""The simulate stage, layers in parallel against one after the other, and each layer's real-time
factor on CPU (issue 16's targets: smoke's simulate wall time at most 0.6x its serial CPU time on 2
cores; realtime_factor_cpu >= 80 on every layer).

    .venv/bin/armstone pipeline run smoke --until regions      # once: the inputs, in ./.armstone
    .venv/bin/python benchmarks/bench_simulate.py [smoke] [--repeat 1]

Each repeat runs ``armstone pipeline run PIPELINE --only simulate --force simulate`` twice, with
``--workers 1`` (serial) and ``--workers 2`` (parallel), as a user types it. Wall time is the
command's; CPU time is user + sys of the command and every process it started (``RUSAGE_CHILDREN``:
the pool's workers included). Per layer it prints the stage's own ``cpu_s`` (the simulation loop's
thread) and ``realtime_factor_cpu``. The machine is shared: wall figures are loaded, and the
ratio parallel wall / serial CPU is what the target is about; medians over the repeats.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _run(pipeline: str, workers: int, runs_dir: Path) -> tuple[float, float, dict[str, float]]:
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "armstone", "pipeline", "run", pipeline, "--only", "simulate",
                        "--force", "simulate", "--workers", str(workers), "--quiet", "--runs-dir", str(runs_dir)],
                       cwd=ROOT, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if r.returncode != 0:
        raise SystemExit(f"simulate failed ({r.returncode}):\n{r.stderr[-3000:]}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    newest = max(runs_dir.rglob("metrics.json"), key=lambda p: p.stat().st_mtime)
    metrics = json.loads(newest.read_text())
    return wall, cpu, metrics.get("simulate", {})


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("pipeline", nargs="?", default="smoke")
    ap.add_argument("--repeat", type=int, default=1)
    args = ap.parse_args()
    rows: dict[str, list] = {"serial": [], "parallel": []}
    layers: dict[str, list[tuple[float, float]]] = {}
    with tempfile.TemporaryDirectory() as d:
        for _ in range(args.repeat):
            for label, workers in (("serial", 1), ("parallel", 2)):
                wall, cpu, sim = _run(args.pipeline, workers, Path(d) / label)
                rows[label].append((wall, cpu))
                for key, value in sim.items():
                    if key.endswith(".cpu_s"):
                        L = key.split(".")[0]
                        layers.setdefault(f"{label} {L}", []).append((value, sim[f"{L}.realtime_factor_cpu"]))
    med = {k: (statistics.median(w for w, _ in v), statistics.median(c for _, c in v)) for k, v in rows.items()}
    print(f"simulate of {args.pipeline}, {args.repeat} repeat(s), medians (machine shared: wall is loaded)")
    for k, (w, c) in med.items():
        print(f"  {k:9s} wall {w:7.1f} s   cpu (user+sys, all processes) {c:7.1f} s")
    print(f"  parallel wall / serial cpu: {med['parallel'][0] / med['serial'][1]:.2f}   "
          f"(target <= 0.6; parallel wall / serial wall {med['parallel'][0] / med['serial'][0]:.2f})")
    for k, v in sorted(layers.items()):
        print(f"  {k:18s} loop cpu {statistics.median(c for c, _ in v):7.2f} s   "
              f"realtime_factor_cpu {statistics.median(f for _, f in v):6.1f}")
    print(f"  load average now: {', '.join(f'{x:.1f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
