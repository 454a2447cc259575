"""Re-planning the rest of a smoke layer from a displaced base pose (issue 18's recovery).

    python benchmarks/bench_replan.py                 # smoke layers 0 and 1, resuming at 25/50/75 % of s
    python benchmarks/bench_replan.py --repeats 5 --offset-m 0.05

Target (issue 18): the re-plan of the rest of a smoke layer (TCPP's RRT* from the robot's pose,
shortcut, relax, Eq. 7's regions) under 2 s. The upstream artifacts come from running
``armstone pipeline run smoke --until regions`` here (cached after the first time). The robot is
put ``--offset-m`` beside the planned base pose at the resume point (a slip or a stall), the
layer printed up to 1 cm beyond it (the overlap). Each case is re-planned ``--repeats`` times with
different seeds; the medians of wall and CPU time are printed (wall-clock figures: this file only).
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TARGET_S = 2.0


def _artifacts(store: Path) -> dict[str, Path]:
    """The smoke pipeline's artifact folders by stage name, from its newest run."""
    runs = ROOT / "runs" / "smoke"
    subprocess.run([sys.executable, "-m", "armstone", "pipeline", "run", "smoke", "--until", "regions", "--quiet"],
                   cwd=ROOT, check=True)
    newest = max(runs.glob("*/status.json"), key=lambda p: p.stat().st_mtime)
    decisions = json.loads(newest.read_text())["decisions"]
    return {d["stage"]: store / "artifacts" / d["key"] for d in decisions}


def main() -> None:
    import numpy as np

    from armstone.plan.inputs import load_inputs_cached
    from armstone.plan.problem import ValiditySpec
    from armstone.plan.reference import BaseReference
    from armstone.plan.regions import FeasibleRegions
    from armstone.plan.replan import RegionParams, replan_rest
    from armstone.plan.smooth_settings import SmoothSettings
    from armstone.plan.regions_settings import RegionSettings
    from armstone.sim.fault_settings import RecoverySettings

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--offset-m", type=float, default=0.04)
    ap.add_argument("--store", type=Path, default=ROOT / ".armstone")
    args = ap.parse_args()

    art = _artifacts(args.store)
    spec = ValiditySpec.load_dir(art["smooth"])
    t0, c0 = time.perf_counter(), time.process_time()
    inputs = load_inputs_cached(art["task"], art["irm"], art["robot"], spec)
    print(f"set-up (task, map, footprint of the print): wall {time.perf_counter() - t0:.2f} s, "
          f"CPU {time.process_time() - c0:.2f} s")
    rec = RecoverySettings()
    planner, smooth = rec.planner_settings(), SmoothSettings()
    worst = 0.0
    for L in range(inputs.task.n_layers):
        problem = inputs.problems([L])[L]
        layer = inputs.task.layers[L]
        ref = BaseReference.load_layer(art["smooth"], L)
        reg = FeasibleRegions.load_layer(art["regions"], L)
        rs = RegionSettings()
        params = RegionParams(reg.epsilon[0], reg.epsilon[1], reg.cap[0], reg.cap[1], rs.extra_spacing_m, reg.shape)
        for share in (0.25, 0.5, 0.75):
            s_from = share * float(layer.s_m[-1])
            k = int(np.searchsorted(ref.s_m, s_from))
            pose = ref.xyyaw[k].copy()
            pose[0] += args.offset_m * math.cos(pose[2] + math.pi / 2)
            pose[1] += args.offset_m * math.sin(pose[2] + math.pi / 2)
            walls, cpus, info = [], [], None
            for seed in range(args.repeats):
                w0, p0 = time.perf_counter(), time.process_time()
                out = replan_rest(problem, spec.resolution_m, spec.resolution_rad, s_from, s_from + rec.overlap_m,
                                  pose, layer.s_m, layer.t_s, planner, smooth, params, seed)
                walls.append(time.perf_counter() - w0)
                cpus.append(time.process_time() - p0)
                info = out
            wm = statistics.median(walls)
            worst = max(worst, wm)
            print(f"layer {L} from s = {s_from:5.2f} m of {layer.s_m[-1]:.2f} m: wall median {wm:.3f} s "
                  f"(max {max(walls):.3f}), CPU median {statistics.median(cpus):.3f} s; plan "
                  f"{info.timings['plan_s']:.3f} s, smooth {info.timings['smooth_s']:.3f} s, regions "
                  f"{info.timings['regions_s']:.3f} s; start moved {info.stats['start_moved_m']:.3f} m, "
                  f"{int(info.stats['nodes'])} nodes")
    print(f"slowest median {worst:.3f} s; target < {TARGET_S} s: {'met' if worst < TARGET_S else 'MISSED'}")


if __name__ == "__main__":
    main()
