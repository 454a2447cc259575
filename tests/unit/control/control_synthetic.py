"""Synthetic print segments to exercise the controller without a task, a planner or a plant.

Each is the reference the MPC would get for a short piece of a real layer: nozzle positions
sampled every ``spacing_m`` along the path at constant speed, the nozzle pointing down, a base
reference at the MPC rate that follows the path (the path smoothed by a moving average, the base
``offset_m`` behind the nozzle along its own x axis) and constant feasible regions around it.
"""

from __future__ import annotations

import numpy as np

from armstone.control.reference import MPCReference

#: Nozzle along world -z: a rotation by pi about x, (w, x, y, z).
NOZZLE_DOWN_WXYZ = np.array([0.0, 1.0, 0.0, 0.0])


def polyline_path(
    kind: str, length_m: float, band_m: float = 0.06, pitch_m: float = 0.01, hatch_angle_rad: float = np.pi / 4
) -> np.ndarray:
    """Corner points of a planar path starting at the origin, heading +x.

    Parameters
    ----------
    kind : {"line", "corner", "zigzag"}
        A straight line; a line turning left by 90 degrees half-way; or the paper's cross-hatch
        infill (Fig. 7): a band ``band_m`` wide crossed at ``hatch_angle_rad`` to the band,
        crossings ``pitch_m`` apart along the band, the band running along +x.
    length_m : float
        Length of the line and the corner, or of the band (zigzag).

    Returns
    -------
    corners : ndarray, shape (k, 2)
    """
    if kind == "line":
        return np.array([[0.0, 0.0], [length_m, 0.0]])
    if kind == "corner":
        h = 0.5 * length_m
        return np.array([[0.0, 0.0], [h, 0.0], [h, h]])
    if kind == "zigzag":
        pts, x, side = [[0.0, -0.5 * band_m]], 0.0, 1.0
        while x + band_m / np.tan(hatch_angle_rad) + pitch_m <= length_m:
            x += band_m / np.tan(hatch_angle_rad)
            pts.append([x, side * 0.5 * band_m])
            x += pitch_m
            pts.append([x, side * 0.5 * band_m])
            side = -side
        return np.asarray(pts)
    raise ValueError(f"kind is 'line', 'corner' or 'zigzag', got {kind!r}")


def resample_polyline(corners: np.ndarray, spacing_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Points every ``spacing_m`` along a polyline (its corners kept) and their arc length.

    Returns ``xy (n, 2)`` and ``s (n,)``.
    """
    seg = np.diff(corners, axis=0)
    seg_len = np.linalg.norm(seg, axis=1)
    s_corner = np.concatenate([[0.0], np.cumsum(seg_len)])
    s = np.union1d(np.arange(0.0, s_corner[-1], spacing_m), s_corner)
    xy = np.column_stack([np.interp(s, s_corner, corners[:, 0]), np.interp(s, s_corner, corners[:, 1])])
    return xy, s


def synthetic_reference(
    kind: str = "corner",
    length_m: float = 0.6,
    speed_mps: float = 0.03,
    z_m: float = 0.02,
    spacing_m: float = 0.0025,
    offset_m: float = 0.8,
    smooth_s: float = 4.0,
    yaw_rad: float = 0.0,
    regions_r: tuple[float, float, float] = (0.1, 0.1, 0.1),
    mpc_rate_hz: float = 30.0,
    origin_xy: tuple[float, float] = (0.0, 0.0),
    hatch_angle_rad: float = np.pi / 4,
    regions_r_minus: tuple[float, float, float] | None = None,
    regions_r_plus: tuple[float, float, float] | None = None,
) -> MPCReference:
    """A reference for one synthetic segment (see the module doc).

    Parameters
    ----------
    kind : {"line", "corner", "zigzag"}
    length_m : float
        See :func:`polyline_path`.
    speed_mps : float
        Print speed (paper Sec. VI: 3 cm/s).
    z_m : float
        Nozzle height above the floor, m.
    spacing_m : float
        Sample spacing along the path (paper Sec. VI: 2.5 mm).
    offset_m : float
        Distance from the base origin to the nozzle along the base's x axis, m.
    smooth_s : float
        Window of the moving average the base reference follows the path with, s.
    yaw_rad : float
        Base yaw of the reference (constant), rad.
    regions_r : tuple of 3 float
        Feasible-region half-widths (r_x m, r_y m, r_theta rad), constant and symmetric.
    mpc_rate_hz : float
        Rate of the base reference samples.
    origin_xy : tuple of 2 float
        Where the path starts, m.
    hatch_angle_rad : float
        Crossing angle of the zigzag, rad.
    regions_r_minus, regions_r_plus : tuple of 3 float, optional
        An asymmetric region instead of ``regions_r``: bounds below and above the base reference
        (x m, y m, theta rad), constant, world axes; give both.
    """
    xy, s = resample_polyline(polyline_path(kind, length_m, hatch_angle_rad=hatch_angle_rad), spacing_m)
    xy = xy + np.asarray(origin_xy)
    t = s / speed_mps
    xyz = np.column_stack([xy, np.full(len(t), z_m)])
    quat = np.tile(NOZZLE_DOWN_WXYZ, (len(t), 1))
    tb = np.arange(0.0, t[-1] + 1e-9, 1.0 / mpc_rate_hz)
    p = np.column_stack([np.interp(tb, t, xy[:, 0]), np.interp(tb, t, xy[:, 1])])
    k = max(1, int(round(smooth_s * mpc_rate_hz)))
    pad = np.concatenate([np.repeat(p[:1], k, axis=0), p, np.repeat(p[-1:], k, axis=0)])
    kernel = np.ones(k) / k
    sm = np.column_stack([np.convolve(pad[:, i], kernel, mode="same") for i in range(2)])[k : k + len(tb)]
    c, sn = np.cos(yaw_rad), np.sin(yaw_rad)
    base = np.column_stack([sm[:, 0] - c * offset_m, sm[:, 1] - sn * offset_m, np.full(len(tb), yaw_rad)])
    if (regions_r_minus is None) != (regions_r_plus is None):
        raise ValueError("give both regions_r_minus and regions_r_plus, or neither")
    if regions_r_minus is None:
        r = np.tile(np.asarray(regions_r, dtype=np.float64), (len(tb), 1))
        return MPCReference.from_arrays(t, xyz, quat, tb, base, tb, r)
    lo = np.tile(np.asarray(regions_r_minus, dtype=np.float64), (len(tb), 1))
    hi = np.tile(np.asarray(regions_r_plus, dtype=np.float64), (len(tb), 1))
    return MPCReference.from_arrays(t, xyz, quat, tb, base, tb, regions_r_minus=lo, regions_r_plus=hi)
