"""Everything measured on one printed layer, as flat metrics plus the arrays the figures need.

The inputs are plain arrays: :class:`ReferencePath` is the task's layer (the design), and
:class:`ExecutedLayer` is what a simulation (or a robot's log) recorded at its own rate. The
executed path is paired with the design by arc length: the simulator records, at each instant,
the arc length ``s`` its reference had reached, so "the executed position when the reference was
at design sample ``k``" is an interpolation at ``s_k``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from armstone.evaluate.base import base_metrics, base_tracking, path_deviation
from armstone.evaluate.icp import IcpAlignment, align_path_icp
from armstone.evaluate.orientation import roll_pitch_errors, tilt_error
from armstone.evaluate.print_quality import LineSpacing, line_spacing
from armstone.evaluate.timematch import best_time_shift, monotone_support, resample_at, stats_mm, translation_errors


@dataclass(frozen=True)
class ReferencePath:
    """The designed nozzle path of one layer.

    Attributes
    ----------
    xyz_m : ndarray, shape (m, 3)
    s_m : ndarray, shape (m,)
        Arc length, non-decreasing, m.
    extruding : ndarray of bool, shape (m,)
        Material flows on the stretch from sample ``i`` to ``i + 1`` (``armstone.task.Layer``).
    """

    xyz_m: np.ndarray
    s_m: np.ndarray
    extruding: np.ndarray

    def printed_samples(self) -> np.ndarray:
        """Indices of samples that start or end an extruding stretch. Shape (k,)."""
        seg = np.asarray(self.extruding[:-1], dtype=bool)
        on = np.zeros(len(self.s_m), dtype=bool)
        on[:-1] |= seg
        on[1:] |= seg
        return np.flatnonzero(on)


@dataclass(frozen=True)
class ExecutedLayer:
    """What was recorded while one layer ran, at the recorder's rate (n samples).

    Attributes
    ----------
    t_s, s_m : ndarray, shape (n,)
        Time from the layer's start, s; arc length the reference had reached, m.
    ee_ref, ee_true : ndarray, shape (n, 7)
        Reference and true nozzle poses ``(x, y, z, qw, qx, qy, qz)`` in the world.
    extruding : ndarray of bool, shape (n,)
    base_true, base_ref, base_est : ndarray, shape (n, 3)
        Base poses ``(x, y, yaw)``.
    region_r_minus, region_r_plus : ndarray, shape (n, 3)
        Region bounds below and above ``base_ref`` per axis ``(x, y, yaw)`` (``inf``: unknown).
    solve_time_s : ndarray, shape (n,)
        Wall time of the controller solve made at a sample, NaN elsewhere.
    iterations : ndarray of int, shape (n,)
    mpc_update : ndarray of bool, shape (n,)
    base_path_xy : ndarray, shape (k, 2), optional
        The planned base path (the planner's nodes); default: ``base_ref`` itself.
    """

    t_s: np.ndarray
    s_m: np.ndarray
    ee_ref: np.ndarray
    ee_true: np.ndarray
    extruding: np.ndarray
    base_true: np.ndarray
    base_ref: np.ndarray
    base_est: np.ndarray
    region_r_minus: np.ndarray
    region_r_plus: np.ndarray
    solve_time_s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    iterations: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    mpc_update: np.ndarray = field(default_factory=lambda: np.zeros(0, bool))
    base_path_xy: np.ndarray | None = None


@dataclass(frozen=True)
class EvaluationParams:
    """Every tunable of a layer evaluation (the evaluate stage's config documents each)."""

    icp_init: Literal["time_matched", "identity"]
    icp_max_correspondence_m: float
    icp_max_iterations: int
    icp_relative_fitness: float
    icp_relative_rmse: float
    icp_target_spacing_m: float
    base_path_spacing_m: float
    min_step_m: float
    base_min_speed_mps: float
    base_turn_quantile: float
    region_frame: Literal["world", "reference"]
    bead_width_m: float
    spacing_min_ds_m: float
    spacing_search_radius_m: float
    spacing_nominal_tolerance: float
    spacing_window: int
    time_shift_max_s: float
    time_shift_step_s: float
    icp_threads: int = 1


@dataclass(frozen=True)
class PairedPath:
    """Design samples and the executed positions paired with them.

    Attributes
    ----------
    index : ndarray of int, shape (k,)
        Design samples reached by the executed layer.
    ref_xyz, exec_xyz, ref_pose_xyz : ndarray, shape (k, 3)
        Design position, executed position and the recorder's own reference position at the
        instant the reference reached each sample, m.
    t_s : ndarray, shape (k,)
        That instant, s.
    """

    index: np.ndarray
    ref_xyz: np.ndarray
    exec_xyz: np.ndarray
    ref_pose_xyz: np.ndarray
    t_s: np.ndarray


def pair_with_design(ref: ReferencePath, exe: ExecutedLayer) -> PairedPath:
    """Executed positions at the instants the reference reached each printed design sample."""
    on = np.asarray(exe.extruding, dtype=bool)
    s_on = np.asarray(exe.s_m, dtype=np.float64)[on]
    sup = monotone_support(s_on)
    printed = ref.printed_samples()
    if sup.size < 2 or printed.size == 0:
        z = np.zeros((0, 3))
        return PairedPath(np.zeros(0, np.int64), z, z, z, np.zeros(0))
    s_sup = s_on[sup]
    s_design = ref.s_m[printed]
    covered = (s_design >= s_sup[0]) & (s_design <= s_sup[-1])
    idx = printed[covered]
    sq = ref.s_m[idx]
    ee_true = np.asarray(exe.ee_true, dtype=np.float64)[on][sup]
    ee_ref = np.asarray(exe.ee_ref, dtype=np.float64)[on][sup]
    return PairedPath(
        index=idx,
        ref_xyz=np.asarray(ref.xyz_m, dtype=np.float64)[idx],
        exec_xyz=resample_at(sq, s_sup, ee_true[:, :3]),
        ref_pose_xyz=resample_at(sq, s_sup, ee_ref[:, :3]),
        t_s=resample_at(sq, s_sup, np.asarray(exe.t_s, dtype=np.float64)[on][sup]),
    )


@dataclass
class LayerEvaluation:
    """Result of :func:`evaluate_layer`: flat metrics and the arrays behind them."""

    metrics: dict[str, float]
    paired: PairedPath
    icp: IcpAlignment | None
    spacing: LineSpacing
    series: dict[str, np.ndarray]
    """Per-sample series while extruding, float32: ``ee_t_s``, ``ee_err_m``, ``roll_rad``,
    ``pitch_rad`` (what Fig. 9 draws; a 29-minute layer at 100 Hz is 2.8 MB)."""


#: Metrics of :func:`evaluate_layer` (and of the run summary) that are wall-clock figures.
WALL_CLOCK_METRICS = ("solve_time_median_ms", "solve_time_p95_ms", "solve_time_max_ms")


def _solve_metrics(exe: ExecutedLayer) -> dict[str, float]:
    upd = np.asarray(exe.mpc_update, dtype=bool)
    st = np.asarray(exe.solve_time_s, dtype=np.float64)
    if upd.size == 0 or not upd.any():
        return {}
    st = st[upd]
    st = st[np.isfinite(st)]
    it = np.asarray(exe.iterations)[upd]
    dur = float(exe.t_s[-1] - exe.t_s[0]) if len(exe.t_s) > 1 else float("nan")
    out = {"solves": float(upd.sum()), "solve_rate_hz": float(upd.sum() / dur) if dur > 0 else float("nan"),
           "iterations_mean": float(it.mean())}
    if st.size:
        out |= {"solve_time_median_ms": float(1e3 * np.median(st)),
                "solve_time_p95_ms": float(1e3 * np.percentile(st, 95)),
                "solve_time_max_ms": float(1e3 * st.max())}
    return out


def evaluate_layer(ref: ReferencePath, exe: ExecutedLayer, params: EvaluationParams) -> LayerEvaluation:
    """Table I errors, orientation, base tracking and print quality of one layer.

    Time-matched errors use every recorded sample while extruding (the recorder's rate); the ICP
    error and the print-quality measures use the design samples paired with the executed path.

    Returns
    -------
    LayerEvaluation
        ``metrics`` keys carry their unit (``ee_mean_mm``, ``icp_mm``, ``roll_mean_rad``...).
    """
    on = np.asarray(exe.extruding, dtype=bool)
    ee_ref = np.asarray(exe.ee_ref, dtype=np.float64)
    ee_true = np.asarray(exe.ee_true, dtype=np.float64)
    m: dict[str, float] = {"samples": float(on.sum()), "duration_s": float(exe.t_s[-1] - exe.t_s[0])}
    nan = float("nan")

    err = translation_errors(ee_ref[on, :3], ee_true[on, :3], params.min_step_m)
    m |= stats_mm(err.norm, "ee")
    m |= {
        "ee_along_mean_mm": float(1e3 * np.nanmean(err.along)) if np.isfinite(err.along).any() else float("nan"),
        "ee_cross_mean_mm": float(1e3 * np.nanmean(err.cross)) if np.isfinite(err.cross).any() else float("nan"),
        "ee_vertical_mean_mm": float(1e3 * err.vertical.mean()) if err.vertical.size else float("nan"),
    }
    shift = best_time_shift(exe.t_s, ee_ref[:, :3], ee_true[:, :3], on,
                            params.time_shift_max_s, params.time_shift_step_s)
    m |= {"ee_shift_mean_mm": float(1e3 * shift.norm.mean()) if shift.norm.size else nan,
          "ee_shift_s": shift.shift_s}
    roll, pitch = roll_pitch_errors(ee_ref[on, 3:], ee_true[on, 3:]) if on.any() else (np.zeros(0), np.zeros(0))
    tilt = tilt_error(ee_ref[on, 3:], ee_true[on, 3:]) if on.any() else np.zeros(0)
    m |= {
        "roll_mean_rad": float(np.abs(roll).mean()) if roll.size else nan,
        "pitch_mean_rad": float(np.abs(pitch).mean()) if pitch.size else nan,
        "tilt_mean_rad": float(tilt.mean()) if tilt.size else nan,
        "tilt_max_rad": float(tilt.max()) if tilt.size else nan,
    }

    bt = base_tracking(exe.t_s, exe.base_true, exe.base_ref, exe.region_r_minus, exe.region_r_plus,
                       min_speed_mps=params.base_min_speed_mps, turn_quantile=params.base_turn_quantile,
                       region_frame=params.region_frame)
    m |= base_metrics(bt)
    path = exe.base_path_xy if exe.base_path_xy is not None else np.asarray(exe.base_ref)[:, :2]
    pdev = path_deviation(np.asarray(exe.base_true)[:, :2], path, params.base_path_spacing_m)
    m |= {"base_path_dev_mean_m": float(pdev.mean()) if pdev.size else nan,
          "base_path_dev_max_m": float(pdev.max()) if pdev.size else nan}
    loc = np.asarray(exe.base_est, dtype=np.float64) - np.asarray(exe.base_true, dtype=np.float64)
    loc_xy = np.hypot(loc[:, 0], loc[:, 1])
    m |= {"loc_err_mean_m": float(loc_xy.mean()), "loc_err_max_m": float(loc_xy.max())}

    paired = pair_with_design(ref, exe)
    design_len = float(np.ptp(ref.s_m[ref.printed_samples()])) if ref.printed_samples().size else 0.0
    reached = float(np.ptp(ref.s_m[paired.index])) if paired.index.size else 0.0
    m["s_covered_share"] = reached / design_len if design_len > 0 else nan
    m["ref_mismatch_max_mm"] = (float(1e3 * np.linalg.norm(paired.ref_pose_xyz - paired.ref_xyz, axis=1).max())
                                if paired.index.size else nan)

    icp = None
    if paired.index.size >= 3:
        keep = np.asarray(ref.extruding[paired.index[:-1]], dtype=bool) & (np.diff(paired.index) == 1)
        icp = align_path_icp(
            paired.exec_xyz, paired.ref_xyz,
            init=params.icp_init,
            max_correspondence_m=params.icp_max_correspondence_m,
            max_iterations=params.icp_max_iterations,
            relative_fitness=params.icp_relative_fitness,
            relative_rmse=params.icp_relative_rmse,
            target_spacing_m=params.icp_target_spacing_m,
            ref_keep_segment=keep,
            threads=params.icp_threads,
        )
        aligned_err = np.linalg.norm(icp.apply(paired.exec_xyz) - paired.ref_xyz, axis=1)
        tr = icp.shift_m
        m |= {
            "icp_mm": 1e3 * icp.mean_m,
            "icp_max_mm": float(1e3 * icp.distances_m.max()),
            "icp_fitness": icp.fitness,
            "icp_shift_mm": float(1e3 * np.linalg.norm(tr)),
            "icp_shift_x_mm": float(1e3 * tr[0]), "icp_shift_y_mm": float(1e3 * tr[1]),
            "icp_shift_z_mm": float(1e3 * tr[2]),
            "icp_rotation_rad": icp.rotation_rad,
            "icp_yaw_rad": icp.yaw_rad,
            "ee_aligned_mean_mm": float(1e3 * aligned_err.mean()),
        }
    spacing = line_spacing(
        paired.ref_xyz, paired.exec_xyz, ref.s_m[paired.index],
        bead_width_m=params.bead_width_m, min_ds_m=params.spacing_min_ds_m,
        search_radius_m=params.spacing_search_radius_m,
        nominal_tolerance=params.spacing_nominal_tolerance, window=params.spacing_window,
    )
    m |= spacing.metrics()
    m |= _solve_metrics(exe)

    series = {
        "ee_t_s": np.asarray(exe.t_s, dtype=np.float64)[on].astype(np.float32),
        "ee_err_m": err.norm.astype(np.float32),
        "roll_rad": roll.astype(np.float32),
        "pitch_rad": pitch.astype(np.float32),
    }
    return LayerEvaluation(metrics=m, paired=paired, icp=icp, spacing=spacing, series=series)
