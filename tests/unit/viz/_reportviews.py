"""Report views built from synthetic recordings with known errors (no simulation needed)."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "evaluate"))
from _evalpaths import executed_layer, infill_band  # noqa: E402

from armstone.evaluate import EvaluationParams, ExecutedLayer, ReferencePath, evaluate_layer  # noqa: E402
from armstone.evaluate.layer import WALL_CLOCK_METRICS  # noqa: E402
from armstone.viz.report_data import LayerView, RunView, TaskView  # noqa: E402

PARAMS = EvaluationParams(
    icp_init="time_matched", icp_max_correspondence_m=0.01, icp_max_iterations=50, icp_relative_fitness=1e-7,
    icp_relative_rmse=1e-7, icp_target_spacing_m=5e-4, base_path_spacing_m=0.005, min_step_m=1e-6, base_min_speed_mps=1e-4,
    base_turn_quantile=0.9, region_frame="world", bead_width_m=0.006, spacing_min_ds_m=0.03,
    spacing_search_radius_m=0.02, spacing_nominal_tolerance=0.2, spacing_window=8,
    time_shift_max_s=0.5, time_shift_step_s=0.01,
)
OUTLINE = 0.3 * np.array([[-1.0, -0.5], [-1.0, 0.5], [0.0, 0.15], [1.0, 0.5], [1.0, -0.5], [0.0, -0.15]])


def task_paths(n_layers: int = 2) -> list[dict[str, np.ndarray]]:
    return [infill_band(outline=OUTLINE, tilt_rad=0.3 * (-1) ** L, z_m=0.016 + 0.006 * L) for L in range(n_layers)]


def run_view(mode: str, localisation: str, paths, *, lag_s: float, noise_m: float, seed: int, colour: str,
             solve_scale: float = 1.0) -> RunView:
    """A run of ``paths``; ``solve_scale`` scales its (random) solve wall times, nothing else."""
    rng = np.random.default_rng(seed)
    layers = {}
    for L, p in enumerate(paths):
        arrays, _ = executed_layer(p, lag_s=lag_s, noise_m=noise_m, offset_m=(0.001, 0.0, -0.002), rng=rng,
                                   rate_hz=20.0)
        arrays["base_true"] = arrays["base_ref"] + rng.normal(0.0, 0.01, arrays["base_ref"].shape)
        exe = ExecutedLayer(**arrays, solve_time_s=solve_scale * rng.uniform(0.005, 0.02, len(arrays["t_s"])),
                            iterations=rng.integers(1, 4, len(arrays["t_s"])),
                            mpc_update=np.ones(len(arrays["t_s"]), bool))
        ev = evaluate_layer(ReferencePath(p["xyz"], p["s"], np.ones(len(p["s"]), bool)), exe, PARAMS)
        step = 10
        walls = {k: ev.metrics.pop(k) for k in WALL_CLOCK_METRICS if k in ev.metrics}
        layers[L] = LayerView(
            index=L, metrics=ev.metrics, timings=walls, eval_key=f"{'e' * 8}{seed:056d}", sim_key=f"{'s' * 8}{seed:056d}",
            status={"status": "complete"}, ee_t_s=ev.series["ee_t_s"], ee_err_m=ev.series["ee_err_m"],
            ref_xyz=ev.paired.ref_xyz, exec_xyz=ev.paired.exec_xyz, spacing_index=ev.spacing.index,
            spacing_exec_m=ev.spacing.exec_m, base_t_s=arrays["t_s"][::step], base_true=arrays["base_true"][::step],
            base_ref=arrays["base_ref"][::step], region_r_minus=arrays["region_r_minus"][::step],
            region_r_plus=arrays["region_r_plus"][::step],
            solve_t_s=arrays["t_s"], solve_time_s=exe.solve_time_s, iterations=exe.iterations,
            bead_xyz=arrays["ee_true"][::step, :3])
    return RunView(label=f"{mode} / {localisation}", mode=mode, localisation=localisation,
                   eval_keys=[layers[0].eval_key], sim_keys=[layers[0].sim_key], task_keys=["t" * 64],
                   error_sources=["arm_sag", "jitter"], region_frame="world", layers=layers,
                   summary={}, sim_configs=[{"mpc": {"mode": mode}}], eval_configs=[{}], colour=colour)


def task_view(paths) -> TaskView:
    return TaskView(name="mini-bowtie", key="t" * 64, layers={L: p["xyz"][:, :2] for L, p in enumerate(paths)},
                    layers_z={L: float(np.median(p["xyz"][:, 2])) for L, p in enumerate(paths)},
                    bead_width_m=0.006, layer_height_m=0.006)
