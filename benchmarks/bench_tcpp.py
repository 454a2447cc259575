"""TCPP, smoothing and feasible regions on the paper's tasks, over many seeds.

    python benchmarks/bench_tcpp.py                        # bowtie (5 layers) and sine (2), seeds 0-9
    python benchmarks/bench_tcpp.py --rm rm.npz            # reuse a reachability map (else built here)
    python benchmarks/bench_tcpp.py --tasks bowtie --seeds 3

Targets (issue 5): every layer planned on 10 seeds out of 10; a bowtie layer (51.93 m), planning
plus smoothing plus regions, under 30 s median on a 2-core machine; the final path checked densely:
RI >= bound and no contact with printed material anywhere.

Everything runs in this one process, one layer after another, with the stage's default settings
(configs/tcpp/*.yaml). Per layer it prints medians over the seeds; the one-off set-up (the
reachability map, the footprint map of the whole task) is timed separately.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path


ROOT = Path(__file__).resolve().parents[1]
TARGET_S = 30.0


def _reach_map(path: str | None):
    from armstone.reach import MapSettings, ReachabilityMap, build_reachability_map
    from armstone.robot import RobotModel

    if path and Path(path).exists():
        return ReachabilityMap.load(path), 0.0
    model = RobotModel.load(ROOT / "tests" / "data" / "armstone_robot" / "robot.json")
    t0 = time.perf_counter()
    rm = build_reachability_map(model, MapSettings())
    dt = time.perf_counter() - t0
    rm.save(path or Path(tempfile.gettempdir()) / "bench_tcpp_rm.npz")
    return rm, dt


def _settings():
    from armstone.plan.smooth_settings import SmoothSettings
    from armstone.plan.tcpp import TcppSettings
    from armstone.stages.regions import RegionsConfig
    from armstone.stages.smooth import SmoothConfig
    from armstone.stages.tcpp import TcppConfig, validity_spec

    t = TcppConfig()
    planner = t.planner.model_dump()
    planner["distance_weights"] = tuple(planner["distance_weights"])
    s = SmoothConfig()
    smooth = SmoothSettings(s.shortcut_passes, s.relax_radius, s.relax_samples, s.relax_passes, s.rate_hz,
                            tuple(s.distance_weights))
    return validity_spec(t.validity), TcppSettings(**planner), smooth, RegionsConfig(), t.checks


def _one(problem, layer, spec, tcpp, smooth, regions, checks, seed):
    from armstone.plan.diagnose import PlanningStuck
    from armstone.plan.problem import path_checks
    from armstone.plan.regions import feasible_regions
    from armstone.plan.smoothing import smooth_layer, smoothing_rng
    from armstone.plan.tcpp import plan_layer

    checker = problem.checker(spec.resolution_m, spec.resolution_rad)
    t0 = time.perf_counter()
    try:
        path = plan_layer(problem, checker, tcpp, seed)
    except PlanningStuck as exc:
        return {"success": 0.0, "error": exc.message}
    t1 = time.perf_counter()
    ref, _ = smooth_layer(layer.index, path.nodes, layer.s_m, layer.t_s, checker, smooth,
                          smoothing_rng(seed, layer.index))
    t2 = time.perf_counter()
    reg = feasible_regions(layer.index, ref.nodes, ref.t_s, ref.s_m, ref.xyyaw, problem.validity, regions.epsilon_m,
                           regions.epsilon_rad, regions.cap_m, regions.cap_rad, regions.extra_spacing_m,
                           regions.shape)
    t3 = time.perf_counter()
    dense = path_checks(ref.nodes, problem, checker, checks.clearance_step_m, checks.clearance_max_m)
    t4 = time.perf_counter()
    return {
        "success": 1.0,
        "first_s": path.timings["time_to_first_s"],
        "plan_s": t1 - t0,
        "smooth_s": t2 - t1,
        "regions_s": t3 - t2,
        "total_s": t3 - t0,
        "check_s": t4 - t3,
        "vertices": path.stats["graph_vertices"],
        "doubled": path.stats["graph_doubled"],
        "nodes": float(len(ref.nodes)),
        "length": ref.stats["path_length"],
        "speed_max": ref.stats["base_speed_max_mps"],
        "accel_max": ref.stats["base_accel_max_mps2"],
        "min_ri": dense["min_ri"],
        "valid": dense["valid_fraction"],
        "contacts": dense["contact_states"],
        "clearance": dense["min_clearance_m"],
        "rx": reg.stats["region_mean_rx_m"],
        "rtheta": reg.stats["region_mean_rtheta_rad"],
    }


def _med(rows, key):
    vals = [r[key] for r in rows if r.get("success")]
    return statistics.median(vals) if vals else float("nan")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rm", help="reachability map file to load (built and saved here if missing)")
    ap.add_argument("--tasks", nargs="+", default=["bowtie", "sine"], choices=["bowtie", "sine"])
    ap.add_argument("--seeds", type=int, default=10)
    args = ap.parse_args()

    from armstone.plan.problem import build_footprint, task_problems
    from armstone.robot import RobotModel
    from armstone.task import PrintedVolume, bowtie_task, sine_task

    rm, t_rm = _reach_map(args.rm)
    model = RobotModel.load(ROOT / "tests" / "data" / "armstone_robot" / "robot.json")
    spec, tcpp, smooth, regions, checks = _settings()
    print(f"reachability map: {'loaded' if t_rm == 0 else f'built in {t_rm:.1f} s'}; "
          f"ri_bound {spec.ri_bound}, motion resolution {spec.resolution_m} m / {spec.resolution_rad} rad")
    print("machine shared with other jobs: timings are noisy, read the medians\n")
    all_ok = True
    totals: dict[str, list[float]] = {}
    for name in args.tasks:
        task = bowtie_task() if name == "bowtie" else sine_task()
        t0 = time.perf_counter()
        footprint = build_footprint(PrintedVolume.from_task(task), model.base_size_m, spec)
        t_fp = time.perf_counter() - t0
        t0 = time.perf_counter()
        problems = task_problems(task, rm, footprint, spec)
        t_pr = time.perf_counter() - t0
        print(f"{name}: {task.n_layers} layers of {task.layers[0].length_m:.2f} m, {task.layers[0].n} samples; "
              f"footprint map {t_fp:.1f} s, layer problems {t_pr:.1f} s (once per task)")
        print("  layer  ok   first   plan  smooth  regions  total   (max)  | vertices nodes  len   vmax   amax  "
              "minRI  valid contacts clear  r_x   r_th  check")
        for L, layer in enumerate(task.layers):
            rows = [_one(problems[L], layer, spec, tcpp, smooth, regions, checks, seed) for seed in range(args.seeds)]
            ok = sum(r["success"] for r in rows)
            good = [r for r in rows if r["success"]]
            dense_ok = all(r["valid"] == 1.0 and r["contacts"] == 0 and r["min_ri"] >= spec.ri_bound for r in good)
            all_ok &= ok == args.seeds and dense_ok
            totals.setdefault(name, []).extend(r["total_s"] for r in good)
            print(f"  {L + 1:>5} {int(ok):>2}/{args.seeds} {_med(rows, 'first_s'):6.2f} {_med(rows, 'plan_s'):6.2f} "
                  f"{_med(rows, 'smooth_s'):6.2f} {_med(rows, 'regions_s'):7.2f} {_med(rows, 'total_s'):6.2f} "
                  f"({max((r['total_s'] for r in good), default=float('nan')):5.2f}) | "
                  f"{_med(rows, 'vertices'):7.0f} {_med(rows, 'nodes'):5.0f} {_med(rows, 'length'):5.2f} "
                  f"{_med(rows, 'speed_max'):.4f} {_med(rows, 'accel_max'):.3f} "
                  f"{min((r['min_ri'] for r in good), default=float('nan')):.2f}  "
                  f"{min((r['valid'] for r in good), default=float('nan')):.3f} "
                  f"{int(sum(r['contacts'] for r in good)):>5}   "
                  f"{min((r['clearance'] for r in good), default=float('nan')):.3f} {_med(rows, 'rx'):.3f} "
                  f"{_med(rows, 'rtheta'):.3f} {_med(rows, 'check_s'):5.2f}")
            for r in rows:
                if not r["success"]:
                    print(f"        failed: {r['error']}")
    print()
    for name, vals in totals.items():
        med = statistics.median(vals) if vals else float("nan")
        print(f"{name}: planning + smoothing + regions per layer, median {med:.2f} s over {len(vals)} runs "
              f"(target {TARGET_S:.0f} s for a bowtie layer: {med / TARGET_S:.3f} of it)")
    print("all layers planned on every seed, dense checks clean:", "yes" if all_ok else "NO")
    sys.exit(0 if all_ok else 1)


if __name__ == "__main__":
    main()
