"""Retiming a layer's reference (issue 17, armstone/plan/retime.py): the curvature, the speed profile's
forward and backward passes and the new clock, on the smoke task's layers.

    python benchmarks/bench_retime.py                  # smoke's two layers, 21 repeats
    python benchmarks/bench_retime.py --repeats 5

The task is built here from tasks/smoke.yaml (a parametric source, no store). Printed per layer: its
samples, the time retiming adds to it at the default limits, and the medians of wall and CPU time of
``--repeats`` calls of :func:`armstone.plan.retime.retime_layer`.
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=21)
    args = ap.parse_args()

    import yaml

    from armstone.plan.retime import retime_layer
    from armstone.plan.retime_settings import RetimeSettings
    from armstone.stages.slice import SliceConfig, build_task

    cfg = yaml.safe_load((ROOT / "tasks" / "smoke.yaml").read_text())
    cfg.pop("name", None)
    task = build_task(SliceConfig.model_validate(cfg))
    s = RetimeSettings(enabled=True)
    print(f"smoke: lateral {s.lateral_accel_mps2} m/s^2, along the path {s.tangential_accel_mps2} m/s^2, "
          f"window {s.curvature_window_m} m; {args.repeats} repeats, medians")
    for layer in task.layers:
        wall, cpu = [], []
        for _ in range(args.repeats):
            w0, c0 = time.perf_counter(), time.process_time()
            r = retime_layer(layer.xyz_m, layer.s_m, layer.t_s, s)
            wall.append(time.perf_counter() - w0)
            cpu.append(time.process_time() - c0)
        print(f"layer {layer.index}: {len(layer.s_m)} samples, {layer.t_s[-1]:.1f} s -> "
              f"{layer.t_s[-1] + r.added_s:.1f} s; retime_layer wall {statistics.median(wall) * 1e3:.2f} ms, "
              f"CPU {statistics.median(cpu) * 1e3:.2f} ms")


if __name__ == "__main__":
    main()
