"""Ship mode's overhead on the smoke sweep: the same sweep on a local Ray head, store shared or shipped.

    python benchmarks/bench_ship.py [--pairs N] [--full]

The sweep is the two-point smoke sweep of tests/integration/test_sweep_cluster.py (one layer of a
0.4 m outline, the MPC mode as the axis); ``--full`` takes the whole first layer of the smoke
task instead. Each run starts from a fresh store holding only the task, the robot and the map
(made once, first: the map is the slow part and the same in both modes), so it runs the 9 stages
that ship: every input goes to the node through Ray's object store and every artifact comes back.
Each ship run also gets a fresh node-local store (``ARMSTONE_SHIP_DIR``), which would otherwise
hand back what an earlier run made without computing it.

Runs alternate ship, shared, ship, shared... (a pair each time, so a drift in the machine's speed
touches both). Wall time is the CLI's, start to exit. CPU time is user + sys of every process of
the sweep (the CLI, the Ray head it starts and Ray's workers), read from /proc (psutil) every
0.2 s: Ray's workers are not the CLI's children, so the OS's own accounting of the CLI misses
them. Prints medians, the median of the pairwise ratios ship / shared, and what shipping itself
took (bytes and seconds, from the sweep's stage_runs records).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import psutil

ROOT = Path(__file__).resolve().parents[1]
SMOKE = str(ROOT / "pipelines" / "smoke.yaml")
AXIS = ["--axis", "simulate.mpc.mode=hybrid,quadratic", "--set", "simulate.layers=[0]", "--set", "irm.agreement.n_points=0"]
SMALL = ["--set", "task.source.outline.points_m=[[0.0, -0.2], [0.3, -0.2], [0.3, -0.1]]"]
SEEDED = ("task", "robot", "irm")


def _env(home: Path) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith("RAY_")}
    (home / "mpl").mkdir(parents=True, exist_ok=True)
    env.update(HOME=str(home), MPLCONFIGDIR=str(home / "mpl"), TMPDIR=str(home / "tmp"))
    (home / "tmp").mkdir(exist_ok=True)
    return env


def _tree_cpu(pid: int, seen: dict[int, float]) -> None:
    try:
        procs = [psutil.Process(pid), *psutil.Process(pid).children(recursive=True)]
    except psutil.NoSuchProcess:
        return
    for p in procs:
        try:
            t = p.cpu_times()
            seen[p.pid] = t.user + t.system
        except psutil.Error:
            continue


def _run(args: list[str], cwd: Path, env: dict[str, str]) -> tuple[float, float]:
    """(wall s, CPU s of the whole process tree) of ``armstone ARGS``."""
    seen: dict[int, float] = {}
    t0 = time.perf_counter()
    proc = subprocess.Popen([sys.executable, "-m", "armstone", *args], cwd=cwd, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    while proc.poll() is None:
        _tree_cpu(proc.pid, seen)
        time.sleep(0.2)
    wall = time.perf_counter() - t0
    out = proc.stdout.read() if proc.stdout else ""
    if proc.returncode != 0:
        raise SystemExit(f"armstone {' '.join(args)} failed:\n{out[-4000:]}")
    return wall, sum(seen.values())


def _shipping(proj: Path) -> tuple[float, float]:
    """(MB, seconds) that shipping took, summed over the stage runs of the sweep in ``proj``."""
    mb = s = 0.0
    for f in proj.glob("runs/sweeps/*/stage_runs/*.json"):
        ship = json.loads(f.read_text()).get("ship", {})
        mb += (ship.get("in_bytes", 0) + ship.get("out_bytes", 0)) / 1e6
        s += ship.get("in_s", 0.0) + ship.get("out_s", 0.0)
    return mb, s


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pairs", type=int, default=3)
    ap.add_argument("--full", action="store_true", help="the whole first layer of the smoke task")
    a = ap.parse_args()
    args = [SMOKE, *AXIS, *([] if a.full else SMALL)]
    tmp = Path(tempfile.mkdtemp(prefix="bench-ship-"))
    env = _env(tmp / "user")
    seed = tmp / "seed"
    seed.mkdir()
    print("making the task, robot and map once (local executor)...", flush=True)
    _run(["sweep", *args, "--quiet"], seed, env)
    point = json.loads(next(seed.glob("runs/sweeps/*/points/0000.json")).read_text())
    figures: dict[str, list[tuple[float, float]]] = {"ship": [], "shared": []}
    shipped: list[tuple[float, float]] = []
    for i in range(a.pairs):
        for mode in ("ship", "shared"):
            proj = tmp / f"{mode}-{i}"
            for st in SEEDED:
                key = point["keys"][st]
                shutil.copytree(seed / ".armstone" / "artifacts" / key, proj / ".armstone" / "artifacts" / key)
            run_env = {**env, "ARMSTONE_SHIP_DIR": str(proj / "node-store")}  # fresh: a node's store reuses what it made
            figures[mode].append(_run(["sweep", *args, "--executor", "ray", "--store-mode", mode, "--quiet"], proj, run_env))
            if mode == "ship":
                shipped.append(_shipping(proj))
            w, c = figures[mode][-1]
            print(f"  pair {i + 1}/{a.pairs} {mode:<6}: {w:6.1f} s wall, {c:6.1f} s CPU", flush=True)
            shutil.rmtree(proj, ignore_errors=True)
    med = {m: (statistics.median(w for w, _ in v), statistics.median(c for _, c in v)) for m, v in figures.items()}
    wall_ratio = statistics.median(s[0] / h[0] for s, h in zip(figures["ship"], figures["shared"]))
    cpu_ratio = statistics.median(s[1] / h[1] for s, h in zip(figures["ship"], figures["shared"]))
    print(f"sweep: 2 points, 9 stage runs on a local Ray head; {a.pairs} pair(s); medians (min-max)")
    for m, v in figures.items():
        print(f"  {m:<6}: wall {med[m][0]:6.1f} s ({min(w for w, _ in v):.1f}-{max(w for w, _ in v):.1f}), "
              f"CPU {med[m][1]:6.1f} s ({min(c for _, c in v):.1f}-{max(c for _, c in v):.1f})")
    print(f"  ship / shared, median of pairs: wall {wall_ratio:.3f}, CPU {cpu_ratio:.3f}")
    mb = statistics.median(x for x, _ in shipped)
    secs = statistics.median(y for _, y in shipped)
    print(f"  shipping itself (ship runs, median): {mb:.1f} MB moved, {secs:.2f} s in transfers and verified commits "
          f"(summed over stage runs; some overlap with other stages)")
    shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
