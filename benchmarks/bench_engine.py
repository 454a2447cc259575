"""Warm no-op re-run of a pipeline: the time from `armstone pipeline run` to exit when every
stage is cached (issue 16's target: under 0.5 s).

    python benchmarks/bench_engine.py                # the engine's demo pipeline
    python benchmarks/bench_engine.py bowtie.yaml    # a real pipeline (run it once first)

Prints the median and the spread of several warm runs (subprocesses, as a user types them): wall
seconds and CPU seconds (user + sys of the child, from ``getrusage``), so figures survive a loaded
machine.
"""

from __future__ import annotations

import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "engine"))


def _cpu_children() -> float:
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def _time(args: list[str], cwd: Path, env: dict[str, str]) -> tuple[float, float]:
    """Wall and CPU seconds of one ``armstone ARGS`` subprocess."""
    c0, t0 = _cpu_children(), time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "armstone", *args], cwd=cwd, env=env, capture_output=True, text=True)
    dt, cpu = time.perf_counter() - t0, _cpu_children() - c0
    if r.returncode != 0:
        raise SystemExit(f"armstone {' '.join(args)} failed:\n{r.stderr}")
    if "  run " in r.stdout:
        raise SystemExit(f"not warm: a stage ran\n{r.stdout}")
    return dt, cpu


def main() -> None:
    env = dict(os.environ)
    repeats = 7
    if len(sys.argv) > 1:
        cwd, args = Path.cwd(), ["pipeline", "run", sys.argv[1], "--quiet"]
        label = sys.argv[1]
    else:
        from helpers import make_project

        tmp = Path(tempfile.mkdtemp())
        cwd = make_project(tmp)
        env["ARMSTONE_PLUGINS"] = "demo_stages"
        env["PYTHONPATH"] = str(ROOT / "tests" / "engine")
        args = ["pipeline", "run", "demo", "--quiet"]
        subprocess.run([sys.executable, "-m", "armstone", *args], cwd=cwd, env=env, check=True, capture_output=True)
        label = "engine demo pipeline"
    runs = [_time(args, cwd, env) for _ in range(repeats)]
    helps = [_time(["--help"], cwd, env) for _ in range(3)]
    walls, cpus = [w for w, _ in runs], [c for _, c in runs]
    print(f"warm no-op re-run of {label}: wall median {statistics.median(walls):.3f} s "
          f"(min {min(walls):.3f}, max {max(walls):.3f}), CPU median {statistics.median(cpus):.3f} s "
          f"(min {min(cpus):.3f}), n={repeats}, load {os.getloadavg()[0]:.1f}")
    print(f"`armstone --help`: wall median {statistics.median([w for w, _ in helps]):.3f} s, "
          f"CPU median {statistics.median([c for _, c in helps]):.3f} s")


if __name__ == "__main__":
    main()
