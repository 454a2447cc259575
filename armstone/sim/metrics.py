"""Scalar figures of one simulated layer (the stage prefixes them with ``layer<L>.``)."""

from __future__ import annotations

import numpy as np

from armstone.sim.trace import SimTrace


#: The keys of :func:`layer_metrics` that are wall-clock figures, not results of the simulation.
#: CPU times vary from run to run too, so they are kept with them (timings, not results).
WALL_CLOCK_METRICS = ("solve_time_median_ms", "solve_time_p99_ms", "wall_s", "realtime_factor", "cpu_s",
                      "realtime_factor_cpu")


def layer_metrics(
    trace: SimTrace,
    q_lower: np.ndarray,
    q_upper: np.ndarray,
    contact_counts: np.ndarray | None = None,
) -> dict[str, float]:
    """EE error, region share, solver and timing figures of a layer.

    The end-effector error is taken over the samples that extrude (the printed path; all samples
    when none do), in mm: ``ee_mean_mm``, ``ee_std_mm``, ``ee_max_mm``. ``outside_region_share`` is
    the share of samples whose true base is outside its feasible region on any axis (0 when no
    regions were given). ``solve_time_median_ms`` / ``_p99_ms`` are wall times of the MPC solves;
    ``realtime_factor`` is simulated time over wall time; ``cpu_s`` is the CPU time of the layer's
    simulation (its thread, ``meta["cpu_time_s"]``) and ``realtime_factor_cpu`` simulated time over
    it, which a loaded machine does not change much. ``q_limit_margin_min_rad`` is the closest
    any joint came to a limit (negative: crossed).

    Parameters
    ----------
    trace : SimTrace
    q_lower, q_upper : ndarray, shape (6,)
        Joint limits, rad.
    contact_counts : ndarray of int, shape (m,), optional
        From :func:`armstone.sim.contacts.footprint_contacts` at regularly spaced times.

    Returns
    -------
    dict of str to float
    """
    err = trace.ee_error_m()
    sel = trace.extruding if trace.extruding.any() else np.ones(len(trace), dtype=bool)
    e = err[sel] * 1e3 if len(trace) else np.full(1, np.nan)  # an empty (failed at once) layer: NaN
    solves = trace.solve_time_s[trace.mpc_update & np.isfinite(trace.solve_time_s)]
    wall = float(trace.meta.get("wall_time_s", float("nan")))
    cpu = float(trace.meta.get("cpu_time_s", float("nan")))
    margin = np.minimum(trace.q - q_lower, q_upper - trace.q) if len(trace) else np.full((1, 6), np.nan)
    out = {
        "ee_mean_mm": float(np.mean(e)),
        "ee_std_mm": float(np.std(e)),
        "ee_max_mm": float(np.max(e)),
        "outside_region_share": float(np.mean(trace.outside_region())) if len(trace) else float("nan"),
        "solve_time_median_ms": float(np.median(solves) * 1e3) if len(solves) else float("nan"),
        "solve_time_p99_ms": float(np.percentile(solves, 99) * 1e3) if len(solves) else float("nan"),
        "iterations_mean": float(np.mean(trace.iterations[trace.mpc_update])) if trace.mpc_update.any() else 0.0,
        "simulated_s": trace.duration_s,
        "wall_s": wall,
        "realtime_factor": trace.duration_s / wall if wall > 0 else float("nan"),
        "cpu_s": cpu,
        "realtime_factor_cpu": trace.duration_s / cpu if cpu > 0 else float("nan"),
        "q_limit_margin_min_rad": float(np.min(margin)),
        "joint_limit_hits": float(trace.meta.get("joint_limit_hits", 0)),
        "localisation_error_mean_m": float(np.mean(np.linalg.norm(trace.localisation_error()[:, :2], axis=1)))
        if len(trace) else float("nan"),
    }
    if contact_counts is not None:
        c = np.asarray(contact_counts)
        out["base_contact_share"] = float(np.mean(c > 0)) if len(c) else 0.0
        out["base_contact_max_points"] = float(np.max(c)) if len(c) else 0.0
    return out


def branch_metrics(classes: np.ndarray) -> dict[str, float]:
    """IK branch class of a layer's arm configurations over time (:mod:`armstone.robot.branches`).

    Parameters
    ----------
    classes : ndarray of int, shape (n,)
        Class id of each recorded sample.

    Returns
    -------
    dict
        ``branch_start`` (the first sample's class id), ``branch_share`` (share of samples in that
        class) and ``branch_switches`` (changes of class between consecutive samples).
    """
    c = np.asarray(classes).astype(np.int64)
    if c.size == 0:
        nan = float("nan")
        return {"branch_start": nan, "branch_share": nan, "branch_switches": nan}
    return {"branch_start": float(c[0]), "branch_share": float(np.mean(c == c[0])),
            "branch_switches": float(np.count_nonzero(np.diff(c)))}
