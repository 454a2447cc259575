"""Warm no-op re-run of a pipeline: the time from `armstone pipeline run` to exit when every
stage is cached (issue 16's target: under 0.5 s CPU).

    python benchmarks/bench_engine.py                # the engine's demo pipeline
    python benchmarks/bench_engine.py smoke          # a real pipeline (run it once first)
    python benchmarks/bench_engine.py smoke --repeat 15 --vs /other/checkout/.venv/bin/armstone

Prints the median and the spread of several warm runs (subprocesses, as a user types them): wall
seconds and CPU seconds (user + sys of the child and what it waited for, from ``getrusage``), so
figures survive a loaded machine. ``--vs ARMSTONE`` runs another armstone command (another
checkout's, say) on the same store and runs dir in turn with this one, A B A B ..., and prints its
medians and the median of the paired CPU ratios. Bytecode is written and read as a user's runs do
(``PYTHONDONTWRITEBYTECODE`` is dropped).
"""

from __future__ import annotations

import argparse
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


def _time(command: list[str], args: list[str], cwd: Path, env: dict[str, str]) -> tuple[float, float]:
    """Wall and CPU seconds of one ``COMMAND ARGS`` subprocess."""
    c0, t0 = _cpu_children(), time.perf_counter()
    r = subprocess.run([*command, *args], cwd=cwd, env=env, capture_output=True, text=True)
    dt, cpu = time.perf_counter() - t0, _cpu_children() - c0
    if r.returncode != 0:
        raise SystemExit(f"{' '.join(command)} {' '.join(args)} failed:\n{r.stderr}")
    if "  run " in r.stdout:  # the runner's line for a stage it runs ("  cached  ..." otherwise)
        raise SystemExit(f"not warm: a stage ran\n{r.stdout}")
    return dt, cpu


def _summary(label: str, runs: list[tuple[float, float]]) -> str:
    walls, cpus = [w for w, _ in runs], [c for _, c in runs]
    return (f"{label}: CPU median {statistics.median(cpus):.3f} s (min {min(cpus):.3f}, max {max(cpus):.3f}), "
            f"wall median {statistics.median(walls):.3f} s (min {min(walls):.3f}, max {max(walls):.3f})")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("pipeline", nargs="?", help="a pipeline whose stages are all in the store (default: the engine's demo)")
    ap.add_argument("--repeat", type=int, default=7, help="counted runs of each command (one warm-up run first)")
    ap.add_argument("--vs", metavar="ARMSTONE", help="another armstone command, run in turn on the same store")
    ap.add_argument("--store", type=Path, help="the artifact store (default: armstone's)")
    opts = ap.parse_args()
    env = dict(os.environ)
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    script = Path(sys.executable).with_name("armstone")  # as a user types it (and as --vs is likely given)
    this = [str(script)] if script.is_file() else [sys.executable, "-m", "armstone"]
    if opts.pipeline:
        cwd, args, label = Path.cwd(), ["pipeline", "run", opts.pipeline], opts.pipeline
    else:
        from helpers import make_project

        tmp = Path(tempfile.mkdtemp())
        cwd = make_project(tmp)
        env["ARMSTONE_PLUGINS"] = "demo_stages"
        env["PYTHONPATH"] = str(ROOT / "tests" / "engine")
        args, label = ["pipeline", "run", "demo"], "engine demo pipeline"
        subprocess.run([*this, *args], cwd=cwd, env=env, check=True, capture_output=True)
    if opts.store is not None:
        args += ["--store", str(opts.store.resolve())]
    commands = [this] + ([opts.vs.split()] if opts.vs else [])
    for command in commands:  # warm-up: bytecode written, files in the page cache
        _time(command, args, cwd, env)
    runs: list[list[tuple[float, float]]] = [[] for _ in commands]
    for _ in range(opts.repeat):
        for i, command in enumerate(commands):
            runs[i].append(_time(command, args, cwd, env))
    print(f"warm no-op re-run of {label}, n={opts.repeat} each, load {os.getloadavg()[0]:.1f} (2 shared cores: "
          "quote medians)")
    print(_summary(f"  this checkout ({' '.join(this)})", runs[0]))
    if opts.vs:
        print(_summary(f"  --vs ({opts.vs})", runs[1]))
        ratios = [a[1] / b[1] for a, b in zip(runs[0], runs[1])]
        print(f"  CPU this / --vs, paired: median {statistics.median(ratios):.3f} "
              f"(min {min(ratios):.3f}, max {max(ratios):.3f})")
    helps = [_time(this, ["--help"], cwd, env) for _ in range(3)]
    print(_summary("  `armstone --help`", helps))


if __name__ == "__main__":
    main()
