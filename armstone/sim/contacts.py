"""Contacts of the base's footprint with material already printed.

The base box sits on the floor, so any bead under its footprint is a collision: with the beads of
earlier layers (the obstacle a layer must avoid, paper Sec. VI-A) and with the part of the current
layer printed before the moment checked. "Printed before" is the printed-volume model's print
order, ``layer * ORDER_STRIDE + s``. The query is 2-D and exact up to the sampling of the beads:
each extruded segment is represented by its ends and its midpoint, and a point counts when it lies
within the footprint rectangle grown by half the bead width.
"""

from __future__ import annotations

import numpy as np

from armstone.task.footprint import FootprintMap
from armstone.task.volume import PrintedVolume

#: Cells and yaw bins of the conservative prefilter (coarse: it only decides which poses to count).
_MAP_RESOLUTION_M = 0.02
_MAP_YAW_BINS = 45


def footprint_contacts(
    volume: PrintedVolume,
    base_xyyaw: np.ndarray,
    order_now: np.ndarray,
    size_xy_m: tuple[float, float],
) -> np.ndarray:
    """How many printed sample points lie under the base footprint at each checked pose.

    Parameters
    ----------
    volume : PrintedVolume
        Everything printed (earlier layers and the current one), with its print order.
    base_xyyaw : ndarray, shape (m, 3)
        True base poses at the checked times.
    order_now : ndarray, shape (m,)
        Print order at each checked time: material printed strictly before it counts.
    size_xy_m : (float, float)
        Footprint length (base x) and width (base y), m.

    Returns
    -------
    counts : ndarray of int, shape (m,)
    """
    from scipy.spatial import cKDTree

    base = np.asarray(base_xyyaw, dtype=np.float64)
    now = np.asarray(order_now, dtype=np.float64)
    counts = np.zeros(len(base), dtype=np.int64)
    seg = volume.segments()
    if len(seg) == 0 or len(base) == 0:
        return counts
    # The footprint map is conservative (it never calls a touching pose free), so only the poses it
    # flags need the exact count; the rest are free. This keeps memory flat: a ball query of every
    # pose against a whole layer stack of 100 Hz beads would hold millions of indices at once.
    fmap = FootprintMap.build(volume, size_xy_m[0], size_xy_m[1], resolution_m=_MAP_RESOLUTION_M, yaw_bins=_MAP_YAW_BINS)
    flagged = np.flatnonzero(fmap.collides(base[:, 0], base[:, 1], base[:, 2], now))
    if len(flagged) == 0:
        return counts
    xy = np.concatenate([seg.p0, 0.5 * (seg.p0 + seg.p1), seg.p1])
    order = np.concatenate([seg.order0, seg.order0, seg.order1])
    hx = 0.5 * size_xy_m[0] + 0.5 * volume.width_m
    hy = 0.5 * size_xy_m[1] + 0.5 * volume.width_m
    tree = cKDTree(xy)
    radius = float(np.hypot(hx, hy))
    for i in flagged:
        idx = np.asarray(tree.query_ball_point(base[i, :2], r=radius), dtype=np.int64)
        idx = idx[order[idx] < now[i]]
        if len(idx) == 0:
            continue
        c, s = np.cos(base[i, 2]), np.sin(base[i, 2])
        d = xy[idx] - base[i, :2]
        lx = c * d[:, 0] + s * d[:, 1]
        ly = -s * d[:, 0] + c * d[:, 1]
        counts[i] = int(np.count_nonzero((np.abs(lx) <= hx) & (np.abs(ly) <= hy)))
    return counts
