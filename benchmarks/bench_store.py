"""What re-hashing artifacts costs in a warm run, per hash function.

A warm run (every stage cached) re-hashes every file of every artifact it reports as cached, so
the hash's share of a warm run decides which hash the store uses (issue 15: a fast hash if sha256
costs more than a few percent).

    python benchmarks/bench_store.py                 # pipelines/smoke.yaml, run in ./ beforehand
    python benchmarks/bench_store.py bowtie.yaml     # any pipeline already run in ./

Prints, as medians of several repeats: the warm run's wall and CPU time (a subprocess, as a user
types it), and for sha256, BLAKE3 (one thread) and xxh3-128 (the store's) the time to hash
exactly the files that warm run verifies (page cache warm, as in the warm run), with its share of
the warm run.
"""

from __future__ import annotations

import hashlib
import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
REPEATS = 5


def _hashers() -> dict[str, object]:
    import xxhash

    out: dict[str, object] = {"sha256": hashlib.sha256}
    try:
        import blake3

        out["blake3 (1 thread)"] = lambda: blake3.blake3(max_threads=1)
    except ImportError:
        print("(blake3 is not installed: `pip install blake3` to compare it too)")
    out["xxh3-128 (the store's)"] = xxhash.xxh3_128
    return out


def _files(pipeline: str) -> list[Path]:
    from armstone.pipeline.runner import pipeline_keys
    from armstone.pipeline.spec import find_pipeline, load_pipeline
    from armstone.pipeline.store import default_store_root
    from armstone.stages import registry

    p = load_pipeline(find_pipeline(pipeline), registry())
    keys, _ = pipeline_keys(p)
    store = default_store_root()
    files = []
    for key in keys.values():
        d = store / "artifacts" / key
        if not (d / "manifest.json").is_file():
            raise SystemExit(f"stage with key {key[:12]} is not in {store}: run `armstone pipeline run {pipeline}` here first")
        files += [f for f in sorted(d.rglob("*")) if f.is_file() and f.name != "manifest.json"]
    return files


def _hash_all(files: list[Path], make) -> None:
    for f in files:
        h = make()
        with open(f, "rb") as fh:
            while chunk := fh.read(1 << 20):
                h.update(chunk)
        h.hexdigest()


def _warm_run(pipeline: str) -> tuple[float, float]:
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "armstone", "pipeline", "run", pipeline, "--quiet"],
                       capture_output=True, text=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if r.returncode != 0:
        raise SystemExit(f"the warm run failed:\n{r.stderr}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def main() -> None:
    pipeline = sys.argv[1] if len(sys.argv) > 1 else str(ROOT / "pipelines" / "smoke.yaml")
    files = _files(pipeline)
    size = sum(f.stat().st_size for f in files)
    _hash_all(files, hashlib.sha256)  # warm the page cache
    runs = [_warm_run(pipeline) for _ in range(REPEATS)]
    wall = statistics.median(w for w, _ in runs)
    cpu = statistics.median(c for _, c in runs)
    print(f"{Path(pipeline).name}: {len(files)} files, {size / 1e6:.1f} MB in its artifacts; "
          f"{os.cpu_count()} cores; medians of {REPEATS}")
    print(f"warm run (everything cached, files re-hashed with the store's hash): wall {wall:.3f} s, "
          f"cpu {cpu:.3f} s (min wall {min(w for w, _ in runs):.3f}, max {max(w for w, _ in runs):.3f})")
    for name, make in _hashers().items():
        walls, cpus = [], []
        for _ in range(REPEATS):
            t0, c0 = time.perf_counter(), time.thread_time()
            _hash_all(files, make)
            walls.append(time.perf_counter() - t0)
            cpus.append(time.thread_time() - c0)
        w, c = statistics.median(walls), statistics.median(cpus)
        print(f"  {name:<24} wall {w:.4f} s ({size / 1e6 / w:7.0f} MB/s), cpu {c:.4f} s: "
              f"{100 * w / wall:5.1f} % of the warm run's wall, {100 * c / cpu:5.1f} % of its cpu")


if __name__ == "__main__":
    main()
