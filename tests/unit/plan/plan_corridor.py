"""A small planning problem for the planner's mechanics: an analytic reach over a real footprint map.

The print path is a zig-zag band along a gentle arc; RI falls off linearly with the distance of
the print point from a sweet spot in front of the base (a stand-in for the reachability map, whose
builder takes minutes); the printed material is the path itself, through the real
:class:`armstone.task.FootprintMap`.
"""

from __future__ import annotations

import math

import numpy as np

from armstone.plan.track import LayerTrack


def zigzag_layer(length_m: float = 6.0, spacing_m: float = 0.0025, band_m: float = 0.06, pitch_m: float = 0.02):
    """xyz (n,3) and s (n,) of a zig-zag band whose centre line is an arc of radius 3 m."""
    n_along = int(length_m / pitch_m)
    pts = []
    for k in range(n_along):
        u = k * pitch_m
        v = band_m / 2 if k % 2 else -band_m / 2
        pts.append((u, v))
        pts.append((u + pitch_m / 2, v))
    pts = np.array(pts)
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    s_knots = np.concatenate([[0.0], np.cumsum(seg)])
    s = np.arange(0.0, s_knots[-1], spacing_m)
    u = np.interp(s, s_knots, pts[:, 0])
    v = np.interp(s, s_knots, pts[:, 1])
    r = 3.0
    ang = u / r
    x = (r + v) * np.sin(ang)
    y = r - (r + v) * np.cos(ang)
    xyz = np.stack([x, y, np.full_like(x, 0.016)], axis=1)
    return xyz, s


class AnnulusReach:
    """RI = 1 at 0.45 m in front of the base origin's arm point, falling to 0 at +-0.3 m."""

    def __init__(self, arm_x: float = 0.4, sweet: float = 0.45, width: float = 0.3) -> None:
        self.arm_x, self.sweet, self.width = arm_x, sweet, width

    def ri_at(self, points_world, base_xyyaw, which="print"):
        p = np.asarray(points_world, float)
        b = np.asarray(base_xyyaw, float)
        c, s = np.cos(b[:, 2]), np.sin(b[:, 2])
        dx, dy = p[:, 0] - b[:, 0], p[:, 1] - b[:, 1]
        lx, ly = c * dx + s * dy - self.arm_x, -s * dx + c * dy
        r = np.hypot(lx, ly)
        ri = 1.0 - np.abs(r - self.sweet) / self.width
        ri[lx < 0.05] = 0.0
        return np.clip(ri, 0.0, 1.0).astype(np.float32)

    def ri_scalar(self, px, py, pz, x, y, yaw):
        c, s = math.cos(yaw), math.sin(yaw)
        dx, dy = px - x, py - y
        lx, ly = c * dx + s * dy - self.arm_x, -s * dx + c * dy
        if lx < 0.05:
            return 0.0
        return max(0.0, 1.0 - abs(math.hypot(lx, ly) - self.sweet) / self.width)


def wall_bead_xyz(centre, radius: float, avoid_xyz: np.ndarray, strip: float, pitch: float = 0.02):
    """Raster rows filling a disc, except within ``strip`` of ``avoid_xyz``: (xyz (n,3), s (n,), extruding (n,))."""
    from scipy.spatial import cKDTree

    tree = cKDTree(np.asarray(avoid_xyz)[:, :2])
    pts, ext = [], []
    for y in np.arange(-radius, radius, pitch):
        xs = np.arange(-radius, radius, 0.005)
        row = np.stack([xs + centre[0], np.full_like(xs, y + centre[1])], axis=1)
        keep = (np.hypot(xs, y) <= radius) & (tree.query(row)[0] > strip)
        run = False
        for p, k in zip(row, keep):
            if k:
                pts.append(p)
                ext.append(True)
                run = True
            elif run:
                ext[-1] = False  # the move to the next run is travel
                run = False
        if run:
            ext[-1] = False
    xy = np.array(pts)
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(xy, axis=0), axis=1))])
    return np.column_stack([xy, np.full(len(xy), 0.01)]), s, np.array(ext)


def corridor_footprint(xyz, s, wall=None, base=(0.8, 0.62)):
    """The real footprint map of the corridor's bead (layer ``1 if wall else 0``) over an optional wall (layer 0)."""
    from armstone.task import Bead, PrintedVolume
    from armstone.task.footprint import FootprintMap

    beads = []
    if wall is not None:
        wxyz, ws, wext = wall
        beads.append(Bead(0, wxyz, ws, wext, z_bottom_m=0.0, height_m=0.006))
    beads.append(Bead(len(beads), xyz, s, np.ones(len(s), bool), z_bottom_m=0.0, height_m=0.006))
    return FootprintMap.build(PrintedVolume(beads, 0.006), base[0], base[1], 0.01, 1.0)


def corridor_problem(length_m: float = 2.0, ri_bound: float = 0.4, resolution_m: float = 0.02,
                     resolution_rad: float = 0.02, reach: AnnulusReach | None = None, wall=None):
    """(LayerProblem, MotionChecker) of the analytic corridor.

    The corridor is layer 0 (layer 1 over a ``wall`` from :func:`wall_bead_xyz`, printed first).
    """
    from armstone.plan.chart import ChartBounds, reach_box
    from armstone.plan.problem import LayerProblem
    from armstone.plan.validity import MotionChecker, TaskValidity
    from armstone.task import order

    xyz, s = zigzag_layer(length_m)
    layer = 0 if wall is None else 1
    track = LayerTrack(xyz, s, step_m=0.0025, smoothing_m=0.1)
    reach = reach or AnnulusReach()
    validity = TaskValidity(track, reach, corridor_footprint(xyz, s, wall), order(layer, 0.0), ri_bound)
    lo, hi = reach_box(reach, xyz[:, 2], ri_bound, 1.5, 0.01, track.max_anchor_offset_m())
    problem = LayerProblem(layer, track, ChartBounds(track.s0, track.s1, lo, hi), validity)
    return problem, MotionChecker(validity, resolution_m, resolution_rad)


class DeadZoneReach(AnnulusReach):
    """The annulus, except that print points with ``x0 <= x <= x1`` are out of reach from anywhere."""

    def __init__(self, x0: float, x1: float) -> None:
        super().__init__()
        self.x0, self.x1 = x0, x1

    def ri_at(self, points_world, base_xyyaw, which="print"):
        ri = super().ri_at(points_world, base_xyyaw, which)
        p = np.asarray(points_world, float)
        ri[(p[:, 0] >= self.x0) & (p[:, 0] <= self.x1)] = 0.0
        return ri

    def ri_scalar(self, px, py, pz, x, y, yaw):
        if self.x0 <= px <= self.x1:
            return 0.0
        return super().ri_scalar(px, py, pz, x, y, yaw)


def plan_in_this_process(length_m: float, seed: int, range_: float = 0.3):
    """Plan the corridor in the calling process; for a spawned worker (module-level, picklable)."""
    from armstone.plan.tcpp import TcppSettings, plan_layer

    problem, checker = corridor_problem(length_m)
    return plan_layer(problem, checker, TcppSettings(range=range_, time_limit_s=60), seed=seed).nodes
