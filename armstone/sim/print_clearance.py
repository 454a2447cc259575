"""Clearance of the nozzle and the arm's links to what has been printed, measured in the plant.

The printed structure at a moment is every bead printed strictly before it (the printed-volume
model's print order ``layer * ORDER_STRIDE + s``): the layers below as they were laid, and the part
of the current layer laid so far. Each bead is its path swept by a rectangle of the bead's width
and height (in plan, the path dilated by half the width), cut into pieces at most ``spacing_m``
long (1 mm) so that print order is resolved to a millimetre.

The bodies checked:

- the **nozzle** as its true tip (the plant's pose, sag and jitter included), at every tick;
- the **links** ``link1 .. link6`` as their capsule proxies (:class:`armstone.robot.proxies.CapsuleSet`,
  which enclose the collision hulls), each sampled as balls of the capsule's radius every half
  radius along its axis (inside the capsule by at most 3 % of its radius), on the kinematic pose
  of the true joints and base, at ``link_rate_hz``. The nozzle link's own capsules are left out:
  the one at the tip encloses the cone with a 30 mm ball that reaches 30 mm past the tip, so it
  would report contact where the tip has 10 mm of air.

The signed distance of a point to a piece is the usual one of the swept box (positive outside,
minus the depth inside: the smaller of the depth across the bead and below its top or above its
underside); a ball's is that less its radius. Distances beyond ``cap_m`` are not searched and count as
``cap_m``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armstone.task.layer import ORDER_STRIDE
from armstone.task.volume import PrintedVolume

#: Distances beyond this are not searched (chosen here: five times the paper's 1 cm lift).
CLEARANCE_CAP_M = 0.05
#: Longest piece of a bead (chosen here: resolves print order to 1 mm of path).
CELL_SPACING_M = 0.001


@dataclass(frozen=True)
class BeadCells:
    """The printed structure as short pieces of bead.

    Attributes
    ----------
    xy, xy_end : ndarray, shape (k, 2)
        Each piece's path from ``xy`` to ``xy_end``, world, m.
    z_bottom, z_top : ndarray, shape (k,)
        Heights of each piece's underside and top, m.
    order : ndarray, shape (k,)
        Print order at the piece's start (material with a smaller order is there).
    radius_m : float
        Half the bead width.
    """

    xy: np.ndarray
    xy_end: np.ndarray
    z_bottom: np.ndarray
    z_top: np.ndarray
    order: np.ndarray
    radius_m: float

    def __len__(self) -> int:
        return len(self.order)


def bead_cells(volume: PrintedVolume, spacing_m: float = CELL_SPACING_M) -> BeadCells:
    """The extruded stretches of ``volume`` in pieces at most ``spacing_m`` long."""
    xy, xe, zb, zt, order = [], [], [], [], []
    for bead in volume.beads:
        if len(bead.s_m) < 2:
            continue
        p, o = bead.xyz_m[:, :2], bead.order
        seg = np.flatnonzero(bead.extruding[:-1])
        if len(seg) == 0:
            continue
        length = np.linalg.norm(p[seg + 1] - p[seg], axis=1)
        n = np.maximum(np.ceil(length / spacing_m).astype(np.int64), 1)
        owner = np.repeat(seg, n)
        start = np.repeat(np.cumsum(n) - n, n)
        i = (np.arange(int(n.sum())) - start)[:, None]
        nn = np.repeat(n, n)[:, None]
        d = p[owner + 1] - p[owner]
        xy.append(p[owner] + (i / nn) * d)
        xe.append(p[owner] + ((i + 1) / nn) * d)
        order.append(o[owner] + (i[:, 0] / nn[:, 0]) * (o[owner + 1] - o[owner]))
        zb.append(np.full(len(owner), bead.z_bottom_m))
        zt.append(np.full(len(owner), bead.z_bottom_m + bead.height_m))
    if not xy:
        e = np.zeros(0)
        return BeadCells(np.zeros((0, 2)), np.zeros((0, 2)), e, e, e, 0.5 * volume.width_m)
    return BeadCells(np.concatenate(xy), np.concatenate(xe), np.concatenate(zb), np.concatenate(zt),
                     np.concatenate(order), 0.5 * volume.width_m)


def signed_clearance(cells: BeadCells, points: np.ndarray, radii: np.ndarray, order_now: np.ndarray,
                     cap_m: float = CLEARANCE_CAP_M) -> np.ndarray:
    """Signed distance of balls to the material printed before each one's moment.

    Parameters
    ----------
    cells : BeadCells
    points : ndarray, shape (m, 3)
        Ball centres, world, m.
    radii : ndarray, shape (m,)
        Ball radii, m (0: a point).
    order_now : ndarray, shape (m,)
        Print order at each ball's moment: material with a smaller order counts.
    cap_m : float
        Larger distances are returned as ``cap_m``.

    Returns
    -------
    ndarray, shape (m,)
        Metres; negative: the ball is that deep inside the print.

    The minimum over every piece within ``cap_m``, found without visiting them all: the pieces are
    grouped by their heights (a layer each), and each ball first takes the exact distance of its
    nearest pieces in plan as a bound, then visits only the pieces that could come closer than it
    (in plan within half a width, half a piece and the bound's reach at the layer's vertical gap).
    """
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    r = np.ascontiguousarray(np.broadcast_to(np.asarray(radii, dtype=np.float64), (len(p),)))
    now = np.ascontiguousarray(np.broadcast_to(np.asarray(order_now, dtype=np.float64), (len(p),)))
    out = np.full(len(p), float(cap_m))
    if len(cells) == 0 or len(p) == 0:
        return out
    near = np.flatnonzero(p[:, 2] - r < float(cells.z_top.max()) + cap_m)  # the rest are above it all
    if len(near) == 0:
        return out
    levels = _levels(cells)
    # a few thousand balls at a time: the lists of pieces a ball visits stay small (a whole layer's
    # at once, with every piece within the cap, took 14 GB on smoke's second layer)
    for lo in range(0, len(near), _CHUNK):
        ball = near[lo:lo + _CHUNK]
        for level in levels:  # a bound from each layer's nearest pieces
            _bound(cells, level, p, r, now, ball, out)
        for level in levels:  # then every piece that could be nearer than it
            _visit(cells, level, p, r, now, ball, out)
    return np.minimum(out, cap_m)


#: Balls :func:`signed_clearance` takes at a time (chosen here: bounds the lists of pieces in memory;
#: the result does not depend on it).
_CHUNK = 4096
#: Nearest pieces in plan whose distance bounds a ball's before the search (chosen here: over 1 mm
#: pieces, 4 mm of bead around the ball's plan position).
_K_BOUND = 8


@dataclass(frozen=True)
class _Level:
    """Pieces of one height band: their indices, plan tree, band and longest half piece."""

    idx: np.ndarray
    tree: object
    z_bottom: float
    z_top: float
    half: float


def _levels(cells: BeadCells) -> list[_Level]:
    """The pieces grouped by their heights, each group with a k-d tree of its pieces' plan midpoints."""
    from scipy.spatial import cKDTree

    bands, which = np.unique(np.column_stack([cells.z_bottom, cells.z_top]), axis=0, return_inverse=True)
    which = np.asarray(which).reshape(-1)
    mid = 0.5 * (cells.xy + cells.xy_end)
    length = np.linalg.norm(cells.xy_end - cells.xy, axis=1)
    out = []
    for b, (zb, zt) in enumerate(bands):
        idx = np.flatnonzero(which == b)
        out.append(_Level(idx, cKDTree(mid[idx]), float(zb), float(zt), 0.5 * float(length[idx].max())))
    return out


def _gap(level: _Level, z: np.ndarray) -> np.ndarray:
    """Vertical gap from heights ``z`` to the level's band (0 within it)."""
    return np.maximum(np.maximum(level.z_bottom - z, z - level.z_top), 0.0)


def _bound(cells: BeadCells, level: _Level, p, r, now, ball: np.ndarray, out: np.ndarray) -> None:
    """Lower ``out[ball]`` to the exact distance of each ball's nearest pieces in plan of ``level``."""
    k = min(_K_BOUND, len(level.idx))
    _, j = level.tree.query(p[ball, :2], k=k)
    j = np.asarray(j, dtype=np.int64).reshape(len(ball), k)
    _distances_into(cells, level.idx[j.reshape(-1)], np.repeat(ball, k), p, r, now, out)


def _visit(cells: BeadCells, level: _Level, p, r, now, ball: np.ndarray, out: np.ndarray) -> None:
    """Lower ``out[ball]`` over the pieces of ``level`` that could be nearer than it.

    A piece whose midpoint is ``rho`` from a ball's centre in plan is at least
    ``hypot(max(rho - half - radius, 0), gap) - r`` from the ball, so only ``rho`` below
    ``half + radius + sqrt((out + r)^2 - gap^2)`` can lower ``out``; a level with ``gap >= out + r`` cannot,
    unless the ball's centre is within its band (``gap`` 0), where a piece within ``half + radius`` in plan
    may hold the centre and be nearer than any bound (a negative distance, minus a depth).
    """
    reach = np.maximum(out[ball] + r[ball], 0.0)
    gap = _gap(level, p[ball, 2])
    live = (gap < reach) | (gap == 0.0)  # within the band a piece may hold the centre, deeper than any bound
    if not live.any():
        return
    ball, reach, gap = ball[live], reach[live], gap[live]
    rho = level.half + cells.radius_m + np.sqrt(np.maximum(reach * reach - gap * gap, 0.0)) + 1e-9
    lists = level.tree.query_ball_point(p[ball, :2], r=rho)
    lens = np.fromiter((len(x) for x in lists), dtype=np.int64, count=len(lists))
    if lens.sum() == 0:
        return
    j = np.concatenate([np.asarray(x, dtype=np.int64) for x in lists if x])
    _distances_into(cells, level.idx[j], np.repeat(ball, lens), p, r, now, out)


def _distances_into(cells: BeadCells, idx: np.ndarray, ball: np.ndarray, p, r, now, out: np.ndarray) -> None:
    """The signed distance of each ball ``ball[i]`` to the piece ``idx[i]``, where printed before the ball's
    moment, into ``out`` (its running minimum)."""
    keep = cells.order[idx] < now[ball]
    idx, ball = idx[keep], ball[keep]
    if len(idx) == 0:
        return
    a, ab = cells.xy[idx], cells.xy_end[idx] - cells.xy[idx]
    q = p[ball, :2] - a
    f = np.clip(np.sum(q * ab, axis=1) / np.maximum(np.sum(ab * ab, axis=1), 1e-300), 0.0, 1.0)
    dxy = np.linalg.norm(q - f[:, None] * ab, axis=1) - cells.radius_m
    dz = np.maximum(cells.z_bottom[idx] - p[ball, 2], p[ball, 2] - cells.z_top[idx])
    inside = (dxy <= 0) & (dz <= 0)
    d = np.where(inside, np.maximum(dxy, dz), np.hypot(np.maximum(dxy, 0.0), np.maximum(dz, 0.0))) - r[ball]
    np.minimum.at(out, ball, d)


def link_balls(capsules, exclude_frames: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Balls standing for the capsules not carried by ``exclude_frames`` (nor the fixed root link).

    Returns the capsule of each ball (b,), its position along the capsule's axis in [0, 1] (b,) and
    its radius (b,).
    """
    cap, frac, rad = [], [], []
    for k in range(len(capsules.link)):
        f = int(capsules.frame[k])
        if f < 0 or f in exclude_frames:
            continue
        r = float(capsules.radius[k])
        n = int(np.ceil(np.linalg.norm(capsules.b[k] - capsules.a[k]) / (0.5 * r))) + 1
        cap += [k] * n
        frac += list(np.linspace(0.0, 1.0, n))
        rad += [r] * n
    return np.array(cap, dtype=np.int64), np.array(frac), np.array(rad)


def _world2arm(base_xyyaw: np.ndarray, base2arm: np.ndarray) -> np.ndarray:
    """``world2base @ base2arm`` for each base pose (m, 3) -> (m, 4, 4)."""
    m = len(base_xyyaw)
    w2b = np.zeros((m, 4, 4))
    c, s = np.cos(base_xyyaw[:, 2]), np.sin(base_xyyaw[:, 2])
    w2b[:, 0, 0], w2b[:, 0, 1], w2b[:, 1, 0], w2b[:, 1, 1] = c, -s, s, c
    w2b[:, 2, 2] = w2b[:, 3, 3] = 1.0
    w2b[:, 0, 3], w2b[:, 1, 3] = base_xyyaw[:, 0], base_xyyaw[:, 1]
    return w2b @ base2arm


def clearance_capsules(model):
    """The capsule proxies of the robot's links that :func:`layer_clearance` measures with
    (:class:`armstone.robot.proxies.CapsuleSet`, no sampled pairs): the same for every layer of a
    robot, and 0.6-0.7 s of CPU to fit (smoke's robot; about half of a smoke layer's metrics), so a
    caller measuring several layers makes them once."""
    from armstone.robot.kinematics import ArmKinematics
    from armstone.robot.proxies import CapsuleSet

    return CapsuleSet.from_model(model, ArmKinematics.from_model(model), n_samples=0)


def layer_clearance(trace, model, volume: PrintedVolume, link_rate_hz: float,
                    cap_m: float = CLEARANCE_CAP_M, capsules=None) -> dict[str, float]:
    """The layer's clearance figures, mm.

    ``print_clearance_min_mm``: the smallest signed distance of the nozzle tip or a link to the
    material printed before (negative: inside); ``print_penetration_max_mm``: the deepest
    penetration (0 when nothing entered the print); ``print_penetration_share``: share of the ticks
    at which the nozzle tip is inside; ``print_clearance_nozzle_min_mm`` and
    ``print_clearance_links_min_mm``: each body group's smallest distance.

    Parameters
    ----------
    trace : armstone.sim.SimTrace
    model : armstone.robot.RobotModel
    volume : PrintedVolume
        The layers below and this layer's own bead, with their print order.
    link_rate_hz : float
        Rate at which the links are checked, Hz.
    capsules : armstone.robot.proxies.CapsuleSet, optional
        The model's :func:`clearance_capsules`, made here when not given.
    """
    from armstone.robot.kinematics import ArmKinematics
    from armstone.sim.timeline import rate_ticks

    if len(trace) == 0:
        nan = float("nan")
        return {k: nan for k in ("print_clearance_min_mm", "print_penetration_max_mm", "print_penetration_share",
                                 "print_clearance_nozzle_min_mm", "print_clearance_links_min_mm")}
    cells = bead_cells(volume)
    now = trace.layer * ORDER_STRIDE + trace.s_m
    kin = ArmKinematics.from_model(model)
    if capsules is None:
        capsules = clearance_capsules(model)
    cap_idx, frac, rad = link_balls(capsules, exclude_frames=(kin.n,))
    idx = np.flatnonzero(rate_ticks(trace.t_s, link_rate_hz))
    points, radii, moments = [trace.ee_true[:, :3]], [np.zeros(len(trace))], [now]
    if len(cap_idx) and len(idx):
        A, B = capsules.endpoints(kin.fk_links(trace.q[idx]))  # arm frame, (m, c, 3)
        centres = A[:, cap_idx] + frac[None, :, None] * (B[:, cap_idx] - A[:, cap_idx])
        w2a = _world2arm(trace.base_true[idx], model.base2arm)
        world = np.einsum("mij,mbj->mbi", w2a[:, :3, :3], centres) + w2a[:, None, :3, 3]
        points.append(world.reshape(-1, 3))
        radii.append(np.tile(rad, len(idx)))
        moments.append(np.repeat(now[idx], len(cap_idx)))
    # the tip and the link balls in one search: the layers' trees are built once
    d = signed_clearance(cells, np.concatenate(points), np.concatenate(radii), np.concatenate(moments), cap_m)
    tip, links = d[:len(trace)], (d[len(trace):] if len(d) > len(trace) else np.full(1, cap_m))
    both = min(float(tip.min()), float(links.min()))
    return {
        "print_clearance_min_mm": both * 1e3,
        "print_penetration_max_mm": max(-both, 0.0) * 1e3,
        "print_penetration_share": float(np.mean(tip < 0)),
        "print_clearance_nozzle_min_mm": float(tip.min()) * 1e3,
        "print_clearance_links_min_mm": float(links.min()) * 1e3,
    }
