"""Benchmark of the reachability map (issue 4 targets). A plain script, not a test:

    .venv/bin/python benchmarks/bench_irm.py [--runs 3] [--workers 2] [--points 2000] [--resolution 0.025]
                                             [--seeds 1,2,3] [--proxies-only]

Prints: build time of the default map (median of --runs, a process pool of --workers), its size
and coverage; the time of one vectorised lookup of 10,000 base poses (median of 50) and of the
scalar lookup; the agreement of "RI >= 0.4" with direct placo IK on --points random print points
for each point-sampler seed of --seeds (the IK settings are the irm stage's defaults,
``AgreementConfig``). Targets: build < 60 s on 2 cores, lookup of 10k poses < 5 ms, agreement
>= 95 %. The machine's load average is printed too: on a shared machine the times are noisy, so
the build's CPU time (the chunks' in the workers plus the parent's) is printed beside its wall.
The whole irm stage as the pipeline runs it, against another revision: benchmarks/bench_irm_stage.py.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
ROBOT = ROOT / "tests" / "data" / "armstone_robot" / "robot.json"


def _timed(task):
    """Worker: ``fn(arg)`` and the CPU time it took in this process."""
    fn, arg = task
    c0 = time.process_time()
    out = fn(arg)
    return out, time.process_time() - c0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--points", type=int, default=2000)
    ap.add_argument("--resolution", type=float, default=0.025)
    ap.add_argument("--seeds", default="1,2,3", help="point-sampler seeds of the agreement check, comma separated")
    ap.add_argument("--proxies-only", action="store_true", help="build without the exact contact check")
    ap.add_argument("--save", type=Path, default=None, help="write the last map here (rm.npz)")
    args = ap.parse_args()

    from armstone.reach.agreement import ik_agreement
    from armstone.reach.build import build_reachability_map
    from armstone.reach.map_settings import MapSettings
    from armstone.robot.model import RobotModel
    from armstone.stages.irm import AgreementConfig

    model = RobotModel.load(ROBOT)
    settings = MapSettings(resolution_m=args.resolution, exact_collisions=not args.proxies_only)
    agree = AgreementConfig()
    ik_kwargs = {"restarts": agree.restarts, "candidate_seeds": agree.candidate_seeds}
    print(f"load average before: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    times, cpu = [], []
    rm = None
    with ProcessPoolExecutor(args.workers) as pool:
        for k in range(args.runs):
            chunk_cpu: list[float] = []

            def map_fn(fn, items):
                for out, c in pool.map(_timed, [(fn, x) for x in items]):
                    chunk_cpu.append(c)
                    yield out

            c0 = time.process_time()
            rm = build_reachability_map(model, settings, map_fn=map_fn)
            times.append(rm.build_time_s)
            parent = time.process_time() - c0
            cpu.append(parent + sum(chunk_cpu))
            print(f"  build {k + 1}: {rm.build_time_s:.1f} s wall, {cpu[-1]:.1f} s CPU (parent {parent:.1f}, "
                  f"{len(chunk_cpu)} chunks {min(chunk_cpu):.1f}-{max(chunk_cpu):.1f} s) (load {os.getloadavg()[0]:.2f})")
        s = rm.stats
        print(f"build time, {args.resolution * 100:g} cm, {args.workers} workers: median {statistics.median(times):.1f} s "
              f"wall (min {min(times):.1f}, max {max(times):.1f}), CPU {statistics.median(cpu):.1f} s "
              f"(the chunks' in the workers plus the parent's)")
        print(f"voxels {s['voxels']:.0f}; orientations a voxel: all {s['all.orientations_per_voxel']:.0f}, "
              f"print {s['print.orientations_per_voxel']:.0f}; fraction RI > 0: all {s['all.fraction_ri_positive']:.3f}, "
              f"print {s['print.fraction_ri_positive']:.3f}; IK problems {s['all.n_ik'] + s['print.n_ik']:.0f}; "
              f"static-body checks {s['all.n_static_checks'] + s['print.n_static_checks']:.0f}; "
              f"coal queries {s['all.n_exact'] + s['print.n_exact']:.0f}")
        if args.save:
            rm.save(args.save)

        rng = np.random.default_rng(0)
        n = 10_000
        b = np.column_stack([rng.uniform(-1, 1, (n, 2)), rng.uniform(-np.pi, np.pi, n)])
        p = np.column_stack([rng.uniform(-1.5, 1.5, (n, 2)), np.full(n, 0.03)])
        rm.ri_at(p, b)
        lookups = []
        for _ in range(50):
            t0 = time.perf_counter()
            rm.ri_at(p, b)
            lookups.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        for pi, bi in zip(p.tolist(), b.tolist()):
            rm.ri_scalar(pi[0], pi[1], pi[2], bi[0], bi[1], bi[2])
        scalar = (time.perf_counter() - t0) / n
        print(f"lookup of {n} base poses (ri_at): median {statistics.median(lookups) * 1e3:.2f} ms; "
              f"ri_scalar {scalar * 1e6:.2f} us a call")

        for seed in [int(x) for x in args.seeds.split(",") if x.strip()] if args.points else []:
            t0 = time.perf_counter()
            res = ik_agreement(ROBOT, rm, n_points=args.points, seed=seed, ri_bound=agree.ri_bound,
                               z_range_m=(agree.z_min_m, agree.z_max_m), ik_kwargs=ik_kwargs,
                               chunks=4 * args.workers, map_fn=pool.map)
            dt = time.perf_counter() - t0
            print(f"agreement (seed {seed}) RI >= {agree.ri_bound} vs placo NozzleIK {ik_kwargs} on {res['n_points']} "
                  f"print points: {res['agreement'] * 100:.2f} % (RI > 0 vs IK: {res['agreement_any'] * 100:.1f} %); "
                  f"IRM yes/IK yes {res['irm_yes_ik_yes']}, IRM yes/IK no {res['irm_yes_ik_no']}, "
                  f"IRM no/IK yes {res['irm_no_ik_yes']}, IRM no/IK no {res['irm_no_ik_no']}; {dt:.1f} s")
    print(f"load average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
