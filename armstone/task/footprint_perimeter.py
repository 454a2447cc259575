"""Does the *perimeter* of a rectangular base footprint at pose (x, y, yaw) touch earlier material?

The authors' planner checks the base against the print only at points on the outline of its
box (JuliusSustarevas/TCPPBasic +RRT/AsRobot.m builds ``rcp``, points about 3 cm apart on the
perimeter of the 0.95 x 0.77 m box; +RRT/Scene.m ``isInCollision`` looks each up in an occupancy
map). Material inside the outline, or a bead that slips between two points, does not count: the
base may straddle printed lines. That is only physical while the base's belly clears the print,
so :class:`PerimeterFootprint` refuses a volume taller than the stated clearance.

Same query methods as :class:`armstone.task.footprint.FootprintMap`; each pose costs one grid
lookup per perimeter point (no precomputed table).
"""

from __future__ import annotations

import math

import numpy as np

from armstone.task.raster import Grid, order_grid
from armstone.task.volume import PrintedVolume


def perimeter_points(length_m: float, width_m: float, spacing_m: float) -> np.ndarray:
    """Points on the outline of a ``length_m`` x ``width_m`` rectangle centred on the origin, (k, 2).

    Every corner is a point; each side is split evenly so that neighbours are at most
    ``spacing_m`` apart.
    """
    if min(length_m, width_m, spacing_m) <= 0:
        raise ValueError("footprint sides and perimeter spacing must be positive")
    hl, hw = length_m / 2, width_m / 2
    nl = int(math.ceil(length_m / spacing_m - 1e-9))
    nw = int(math.ceil(width_m / spacing_m - 1e-9))
    xs = np.linspace(-hl, hl, nl + 1)
    ys = np.linspace(-hw, hw, nw + 1)[1:-1]  # the corners belong to the long sides
    return np.concatenate([
        np.stack([xs, np.full_like(xs, -hw)], axis=1),
        np.stack([xs, np.full_like(xs, hw)], axis=1),
        np.stack([np.full_like(ys, -hl), ys], axis=1),
        np.stack([np.full_like(ys, hl), ys], axis=1),
    ])


def print_top(volume: PrintedVolume) -> tuple[float, int]:
    """Height of the highest bead's top above the floor, metres, and that bead's layer (-1: none)."""
    best, layer = 0.0, -1
    for b in volume.beads:
        top = float(b.z_bottom_m + b.height_m)
        if top > best:
            best, layer = top, int(b.layer)
    return best, layer


class PerimeterFootprint:
    """Earliest print order under the points of a rectangle's outline.

    Build with :meth:`build`.

    Attributes
    ----------
    length_m, width_m : float
        The rectangle, centred on the base origin, metres.
    spacing_m : float
        Largest distance between neighbouring perimeter points, metres.
    points_m : ndarray, shape (k, 2)
        The perimeter points in the base frame.
    resolution_m : float
        Cell side of the order grid each point is looked up in.
    """

    def __init__(self, grid_values: np.ndarray, grid: Grid, points: np.ndarray, length_m: float, width_m: float,
                 spacing_m: float, volume: PrintedVolume) -> None:
        self._g = grid_values
        self._flat = grid_values.ravel()
        self._nx, self._ny = grid.shape
        self._org = np.asarray(grid.origin_m, dtype=float)
        self.resolution_m = float(grid.resolution_m)
        self._inv_res = 1.0 / self.resolution_m
        self.points_m = points
        self._px, self._py = points[:, 0].copy(), points[:, 1].copy()
        self.length_m = float(length_m)
        self.width_m = float(width_m)
        self.spacing_m = float(spacing_m)
        self._volume = volume
        self.clearance_cache: dict = {}

    @classmethod
    def build(
        cls,
        volume: PrintedVolume,
        length_m: float,
        width_m: float,
        spacing_m: float,
        clearance_m: float,
        resolution_m: float = 0.01,
    ) -> PerimeterFootprint:
        """Rasterise ``volume`` into an order grid and place the perimeter points.

        Parameters
        ----------
        volume : PrintedVolume
        length_m, width_m : float
            Footprint rectangle (base x, base y), metres.
        spacing_m : float
            Largest spacing of the perimeter points, metres.
        clearance_m : float
            Height of the base's belly above the floor, metres: material under the base must stay
            below it.
        resolution_m : float
            Cell side of the order grid, metres.

        Raises
        ------
        ValueError
            If the print's top is higher than ``clearance_m`` (the base could not straddle it).
        """
        if resolution_m <= 0 or clearance_m <= 0:
            raise ValueError("resolution and base clearance must be positive")
        top, layer = print_top(volume)
        if top > clearance_m:
            raise ValueError(
                f"the print's top is {top:.4f} m above the floor (layer {layer}), higher than the base's "
                f"belly clearance {clearance_m:.4f} m: a perimeter footprint check would let the base "
                f"straddle material it cannot clear; use footprint_check: rectangle")
        points = perimeter_points(length_m, width_m, spacing_m)
        r = float(resolution_m)
        segments = volume.segments()
        if len(segments) == 0:
            grid = Grid((0.0, 0.0), r, (1, 1))
            return cls(np.full((1, 1), np.inf), grid, points, length_m, width_m, spacing_m, volume)
        lo, hi = volume.bounds_xy()
        grid = Grid.covering(lo - r, hi + r, r)
        g = order_grid(segments, volume.width_m / 2, grid)
        return cls(g, grid, points, length_m, width_m, spacing_m, volume)

    def _lookup(self, wx: np.ndarray, wy: np.ndarray) -> np.ndarray:
        """Order grid value of the cell holding each world point (+inf off the grid)."""
        i = np.floor((wx - self._org[0]) * self._inv_res).astype(np.int64)
        j = np.floor((wy - self._org[1]) * self._inv_res).astype(np.int64)
        ok = (i >= 0) & (i < self._nx) & (j >= 0) & (j < self._ny)
        out = np.full(wx.shape, np.inf)
        out[ok] = self._flat[i[ok] * self._ny + j[ok]]
        return out

    def first_order(self, x: np.ndarray, y: np.ndarray, yaw: np.ndarray) -> np.ndarray:
        """Print order of the earliest material under any perimeter point at each pose (+inf: none), (n,)."""
        x, y, yaw = np.broadcast_arrays(np.asarray(x, float), np.asarray(y, float), np.asarray(yaw, float))
        shape = x.shape
        x, y, yaw = x.ravel(), y.ravel(), yaw.ravel()
        c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
        wx = x[:, None] + c * self._px[None, :] - s * self._py[None, :]
        wy = y[:, None] + s * self._px[None, :] + c * self._py[None, :]
        vals = self._lookup(wx, wy)
        return vals.min(axis=1).reshape(shape) if len(self._px) else np.full(shape, np.inf)

    def collides(self, x: np.ndarray, y: np.ndarray, yaw: np.ndarray, order: np.ndarray | float) -> np.ndarray:
        """True where a perimeter point lies on material printed before ``order``; shape (n,) bool."""
        return self.first_order(x, y, yaw) < np.asarray(order, dtype=float)

    def first_order_scalar(self, x: float, y: float, yaw: float) -> float:
        """:meth:`first_order` for one pose."""
        c, s = math.cos(yaw), math.sin(yaw)
        wx = x + c * self._px - s * self._py
        wy = y + s * self._px + c * self._py
        return float(self._lookup(wx, wy).min())

    def clearance(
        self, x: np.ndarray, y: np.ndarray, yaw: np.ndarray, order: np.ndarray | float, max_m: float = 1.0
    ) -> np.ndarray:
        """Distance from the rectangle's outline (its four edges, not only the points) to material
        printed before ``order``, capped at ``max_m``; 0 where a bead crosses the outline (even
        between two points). Material wholly inside the outline does not count."""
        from armstone.task.clearance import rectangle_clearance

        x, y, yaw = (np.atleast_1d(np.asarray(a, float)) for a in (x, y, yaw))
        out = np.full(np.broadcast(x, y, yaw).shape, float(max_m))
        c, s = np.cos(yaw), np.sin(yaw)
        hl, hw = self.length_m / 2, self.width_m / 2
        # each edge as a rectangle of zero width, centred on the edge's midpoint
        for dx, dy, along_x in ((0.0, -hw, True), (0.0, hw, True), (-hl, 0.0, False), (hl, 0.0, False)):
            ex, ey = x + c * dx - s * dy, y + s * dx + c * dy
            length, width = (self.length_m, 0.0) if along_x else (0.0, self.width_m)
            d = rectangle_clearance(self._volume, length, width, ex, ey, yaw, order, max_m, cache=self)
            out = np.minimum(out, d)
        return out
