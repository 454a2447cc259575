"""ICP evaluation of one bowtie layer (about 20,800 points): time and accuracy.

Target (issue 7): under 1 s per layer. Prints medians over repeats; the first call (which
imports open3d) is timed apart. The executed path is the paper's layer 1 with a known error:
a 0.25 s lag, a rigid offset of a few mm and 0.1 deg, and 0.5 mm white noise, so the recovered
alignment can be checked too.

    .venv/bin/python benchmarks/bench_icp.py [--repeats 7] [--init time_matched|identity]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np


def executed_path(layer, rng: np.random.Generator, lag_s: float, yaw_rad: float, offset_m, noise_m: float):
    """The layer's design at the reference times, lagged, moved rigidly and noisy; and exec2ref."""
    xyz = layer.xyz_m
    s_lag = np.interp(np.clip(layer.t_s - lag_s, 0.0, None), layer.t_s, layer.s_m)
    lagged = np.column_stack([np.interp(s_lag, layer.s_m, xyz[:, k]) for k in range(3)])
    c, s = np.cos(yaw_rad), np.sin(yaw_rad)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    centre = xyz.mean(axis=0)
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = centre - R @ centre + np.asarray(offset_m)
    return lagged @ R.T + T[:3, 3] + rng.normal(0.0, noise_m, xyz.shape), T


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--init", choices=["time_matched", "identity"], default="time_matched")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()

    from armstone.evaluate.icp import align_path_icp
    from armstone.task import bowtie_task

    layer = bowtie_task(1).layers[0]
    rng = np.random.default_rng(args.seed)
    exe, exec2ref = executed_path(layer, rng, lag_s=0.25, yaw_rad=np.deg2rad(0.1), offset_m=(0.004, -0.003, -0.002),
                                  noise_m=0.0005)
    print(f"layer 1 of the bowtie: {layer.n} points, {layer.length_m:.2f} m; init={args.init}")
    t0 = time.perf_counter()
    res = align_path_icp(exe, layer.xyz_m, init=args.init)
    print(f"first call (imports open3d): {time.perf_counter() - t0:.3f} s")
    times = []
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        res = align_path_icp(exe, layer.xyz_m, init=args.init)
        times.append(time.perf_counter() - t0)
    resid = res.ref2exec @ exec2ref
    print(f"ICP evaluation: median {statistics.median(times):.3f} s over {args.repeats} "
          f"(min {min(times):.3f}, max {max(times):.3f}); target < 1 s")
    print(f"time-matched mean error {1e3 * np.linalg.norm(exe - layer.xyz_m, axis=1).mean():.2f} mm, "
          f"ICP error {1e3 * res.mean_m:.3f} mm (noise across the path alone: "
          f"{1e3 * 0.0005 * np.sqrt(np.pi / 2):.3f} mm)")
    print(f"alignment residual: {1e3 * np.linalg.norm(resid[:3, 3]):.3f} mm, "
          f"{np.degrees(np.arccos(np.clip((np.trace(resid[:3, :3]) - 1) / 2, -1, 1))):.4f} deg; "
          f"fitness {res.fitness:.3f}; {res.n_target} target points")
    bench_layer(layer, max(1, args.repeats // 2))


def bench_layer(layer, repeats: int) -> None:
    """The whole layer evaluation (Table I errors, ICP, base, line spacing) on a 100 Hz record."""
    from armstone.evaluate import EvaluationParams, ExecutedLayer, ReferencePath, evaluate_layer

    t = np.arange(0.0, layer.t_s[-1], 0.01)
    s = np.interp(t, layer.t_s, layer.s_m)
    ref = np.column_stack([np.interp(s, layer.s_m, layer.xyz_m[:, k]) for k in range(3)])
    s_lag = np.interp(np.clip(t - 0.25, 0, None), layer.t_s, layer.s_m)
    true = np.column_stack([np.interp(s_lag, layer.s_m, layer.xyz_m[:, k]) for k in range(3)]) + [0.003, 0.0, -0.002]
    q = np.tile([0.0, 1.0, 0.0, 0.0], (len(t), 1))
    base = np.column_stack([ref[:, 0], ref[:, 1] - 0.4, np.zeros(len(t))])
    exe = ExecutedLayer(t_s=t, s_m=s, ee_ref=np.column_stack([ref, q]), ee_true=np.column_stack([true, q]),
                        extruding=np.ones(len(t), bool), base_true=base, base_ref=base, base_est=base,
                        region_r_minus=np.full((len(t), 3), 0.05), region_r_plus=np.full((len(t), 3), 0.05))
    params = EvaluationParams(
        icp_init="time_matched", icp_max_correspondence_m=0.01, icp_max_iterations=50, icp_relative_fitness=1e-7,
        icp_relative_rmse=1e-7, icp_target_spacing_m=5e-4, base_path_spacing_m=0.005, min_step_m=1e-6,
        base_min_speed_mps=1e-4, base_turn_quantile=0.9, region_frame="world", bead_width_m=0.006,
        spacing_min_ds_m=0.03, spacing_search_radius_m=0.02, spacing_nominal_tolerance=0.2, spacing_window=8,
        time_shift_max_s=0.5, time_shift_step_s=0.01)
    design = ReferencePath(layer.xyz_m, layer.s_m, layer.extruding)
    evaluate_layer(design, exe, params)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        evaluate_layer(design, exe, params)
        times.append(time.perf_counter() - t0)
    print(f"whole layer evaluation ({len(t)} samples at 100 Hz): median {statistics.median(times):.3f} s "
          f"over {repeats} (min {min(times):.3f}, max {max(times):.3f})")


if __name__ == "__main__":
    main()
