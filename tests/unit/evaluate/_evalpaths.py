"""Real-looking print paths for the evaluation tests, made without armstone.task.

A step-function ("cross-hatch") infill band following a closed polygon, as in the paper's Fig. 7:
rungs across a band of ``band_m`` every ``spacing_m`` along the centre line, joined by short steps
along alternating band edges, resampled every ``sample_m`` and timed at ``speed_mps``.
"""

from __future__ import annotations

import numpy as np

#: The bowtie outline of the paper (2 m x 1 m, Sec. VI), as a closed polygon.
BOWTIE = np.array([[-1.0, -0.5], [-1.0, 0.5], [0.0, 0.15], [1.0, 0.5], [1.0, -0.5], [0.0, -0.15]])


def resample_polyline(pts: np.ndarray, step: float) -> tuple[np.ndarray, np.ndarray]:
    """Points every ``step`` along a polyline (n, d) and their arc length."""
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    s_new = np.arange(0.0, s[-1], step)
    out = np.column_stack([np.interp(s_new, s, pts[:, k]) for k in range(pts.shape[1])])
    return out, s_new


def infill_band(
    outline: np.ndarray = BOWTIE,
    band_m: float = 0.06,
    spacing_m: float = 0.01,
    tilt_rad: float = 0.0,
    sample_m: float = 0.0025,
    speed_mps: float = 0.03,
    z_m: float = 0.016,
    closed: bool = True,
) -> dict[str, np.ndarray]:
    """An infill band path along ``outline``: xyz (n, 3), s (n,), t (n,)."""
    line = np.vstack([outline, outline[:1]]) if closed else np.asarray(outline, dtype=float)
    centre, _ = resample_polyline(line, spacing_m)
    tangent = np.gradient(centre, axis=0)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    c, s_ = np.cos(tilt_rad), np.sin(tilt_rad)
    across = np.column_stack([-tangent[:, 1] * c - tangent[:, 0] * s_, tangent[:, 0] * c - tangent[:, 1] * s_])
    half = 0.5 * band_m / c
    pts = []
    for k, (p, a) in enumerate(zip(centre, across, strict=True)):
        sign = 1.0 if k % 2 == 0 else -1.0
        pts.append(p - sign * half * a)
        pts.append(p + sign * half * a)
    xy, s = resample_polyline(np.asarray(pts), sample_m)
    xyz = np.column_stack([xy, np.full(len(xy), z_m)])
    return {"xyz": xyz, "s": s, "t": s / speed_mps}


NOZZLE_DOWN = np.array([0.0, 1.0, 0.0, 0.0])


def executed_layer(
    path: dict[str, np.ndarray],
    *,
    rate_hz: float = 100.0,
    lag_s: float = 0.0,
    offset_m: tuple[float, float, float] = (0.0, 0.0, 0.0),
    yaw_rad: float = 0.0,
    noise_m: float = 0.0,
    base_offset_m: float = 0.4,
    region_m: float = 0.05,
    rng: np.random.Generator | None = None,
):
    """A recorder's view of a layer printed with a lag, a rigid error and white noise.

    Returns the arrays of :class:`armstone.evaluate.ExecutedLayer` as a dict, and the true
    rigid transform ``exec2ref`` (4, 4) applied to the lagged path.
    """
    rng = rng or np.random.default_rng(0)
    t = np.arange(0.0, path["t"][-1], 1.0 / rate_hz)
    s = np.interp(t, path["t"], path["s"])
    xyz = path["xyz"]
    ref = np.column_stack([np.interp(s, path["s"], xyz[:, k]) for k in range(3)])
    s_lag = np.interp(np.clip(t - lag_s, 0.0, None), path["t"], path["s"])
    lagged = np.column_stack([np.interp(s_lag, path["s"], xyz[:, k]) for k in range(3)])
    c, sn = np.cos(yaw_rad), np.sin(yaw_rad)
    R = np.array([[c, -sn, 0.0], [sn, c, 0.0], [0.0, 0.0, 1.0]])
    centre = lagged.mean(axis=0)
    true = (lagged - centre) @ R.T + centre + np.asarray(offset_m) + rng.normal(0.0, noise_m, lagged.shape)
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = centre - R @ centre + np.asarray(offset_m)
    n = len(t)
    quat = np.tile(NOZZLE_DOWN, (n, 1))
    heading = np.unwrap(np.arctan2(np.gradient(ref[:, 1]), np.gradient(ref[:, 0])))
    base_ref = np.column_stack([ref[:, 0] - base_offset_m * np.cos(heading),
                                ref[:, 1] - base_offset_m * np.sin(heading), heading])
    arrays = {
        "t_s": t, "s_m": s,
        "ee_ref": np.column_stack([ref, quat]), "ee_true": np.column_stack([true, quat]),
        "extruding": np.ones(n, dtype=bool),
        "base_true": base_ref.copy(), "base_ref": base_ref, "base_est": base_ref.copy(),
        "region_r_minus": np.tile([region_m, region_m, 0.2], (n, 1)),
        "region_r_plus": np.tile([region_m, region_m, 0.2], (n, 1)),
    }
    return arrays, T
