"""The irm stage as the main job runs it, CPU beside wall: this checkout against another revision, paired
(issue 16: the cold bowtie job under 4 min on 2 cores; irm was 82 s of it on idle cores).

    .venv/bin/armstone pipeline run bowtie --until robot        # once: the robot, in ./.armstone
    .venv/bin/python benchmarks/bench_irm_stage.py --vs integ [--pipeline bowtie] [--repeat 3] [--workers 2]

Each repeat runs ``armstone pipeline run PIPELINE --only irm --force irm --workers WORKERS`` with this
checkout's code and, with ``--vs REV``, with that revision's ``armstone`` package (``git archive`` into
a temporary folder put first on the path: benchmarks/other_revision.py), one after the other,
so a drift of the shared machine's speed touches both alike; both on copies of the store. Per run:
wall (the run's own), CPU (user + sys of the run and its pool workers, ``RUSAGE_CHILDREN``), the
stage's ``build_time_s`` (the map alone, wall) and its agreement figure. It prints their medians, the
median of the paired ratios (this / REV), and whether the two revisions' ``rm.npz`` RI grids are equal.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

from other_revision import armstone_command, extract_revision  # beside this file: run as a script

ROOT = Path(__file__).resolve().parents[1]


def _run(pipeline: str, workers: int, store: Path, runs: Path, code: Path | None) -> dict[str, float]:
    argv = ["armstone", "pipeline", "run", pipeline, "--only", "irm", "--force", "irm", "--workers", str(workers),
            "--quiet", "--store", str(store), "--runs-dir", str(runs)]
    cmd = armstone_command(argv, code)
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if r.returncode != 0:
        raise SystemExit(f"irm failed ({r.returncode}):\n{r.stderr[-3000:]}")
    newest = max(runs.rglob("metrics.json"), key=lambda p: p.stat().st_mtime)
    irm = json.loads(newest.read_text())["irm"]
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return {"wall_s": wall, "cpu_s": cpu, "build_time_s": float(irm["build_time_s"]),
            "agreement": float(irm.get("agreement", float("nan")))}


def _ri_grids(store: Path) -> dict[str, np.ndarray]:
    """The RI grids of the newest rm.npz in the store."""
    newest = max(store.rglob("rm.npz"), key=lambda p: p.stat().st_mtime)
    with np.load(newest) as z:
        return {k: z[k] for k in z.files if k.startswith("ri_")}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pipeline", default="bowtie")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--vs", default=None, help="git revision to compare against (its armstone package)")
    ap.add_argument("--store", type=Path, default=ROOT / ".armstone", help="store holding the robot")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        code = None
        if args.vs is not None:
            code = extract_revision(args.vs, d / "vs")
        labels = {"this": None} if code is None else {"this": None, args.vs: code}
        stores = {}
        for label in labels:
            stores[label] = d / f"store-{label}"
            shutil.copytree(args.store, stores[label], ignore=shutil.ignore_patterns("memo", "tmp", "trash", "locks"))
        rows: dict[str, list[dict[str, float]]] = {k: [] for k in labels}
        for _ in range(args.repeat):
            for label, c in labels.items():
                rows[label].append(_run(args.pipeline, args.workers, stores[label], d / "runs" / label, c))
        print(f"{args.pipeline} irm, {args.workers} workers, {args.repeat} run(s) each, medians "
              f"(shared machine; load average now {', '.join(f'{x:.1f}' for x in os.getloadavg())})")
        for label, ms in rows.items():
            med = {k: statistics.median(m[k] for m in ms) for k in ms[0]}
            print(f"  {label:10s} wall {med['wall_s']:6.1f} s  cpu {med['cpu_s']:6.1f} s  map build_time_s "
                  f"{med['build_time_s']:6.1f} s  agreement {med['agreement']:.3f}  "
                  f"(wall min {min(m['wall_s'] for m in ms):.1f}, cpu min {min(m['cpu_s'] for m in ms):.1f})")
        if code is not None:
            for k in ("wall_s", "cpu_s"):
                ratio = statistics.median(a[k] / b[k] for a, b in zip(rows["this"], rows[args.vs]))
                print(f"  {k} this / {args.vs}: {ratio:.3f} (median of the paired ratios)")
            a, b = _ri_grids(stores["this"]), _ri_grids(stores[args.vs])
            same = a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)
            print(f"  rm.npz RI grids ({len(a)}) equal to {args.vs}'s: {'yes' if same else 'NO'}")


if __name__ == "__main__":
    main()
