"""Does a rectangular base footprint at pose (x, y, yaw) cover material printed before some order?

:class:`FootprintMap` answers with one array lookup per pose. It is built from an order grid
(:mod:`armstone.task.raster`) by, for each of ``yaw_bins`` headings over [0, pi) (a rectangle
centred on the base origin looks the same after a half-turn):

1. resampling the grid onto a lattice aligned with that heading, each lattice cell taking the
   minimum over every grid cell its square may overlap;
2. a separable min-filter of that lattice with the footprint rectangle, grown so that any pose
   that rounds to the cell and the heading is covered (half a cell each way, plus the sweep of
   the rectangle over half a yaw bin).

Every step only lowers values, so the map is conservative: ``first_order`` never exceeds the
earliest order of material the exact rectangle overlaps. It may report material up to about
``slack_m`` metres beyond the footprint's edge (:attr:`FootprintMap.slack_m`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from armstone.task.raster import Grid, order_grid
from armstone.task.volume import PrintedVolume


def _round_down_f32(a: np.ndarray) -> np.ndarray:
    """float64 -> float32, never rounding up (a conservative lower bound)."""
    f = a.astype(np.float32)
    up = f.astype(np.float64) > a
    f[up] = np.nextafter(f[up], np.float32(-np.inf))
    return f


def _window_mins(g: np.ndarray) -> np.ndarray:
    """``w[a, b, i, j] = min g[i:i+a+1, j:j+b+1]`` for a, b in 0..2 (+inf past the edge)."""
    nx, ny = g.shape
    pad = np.full((nx + 2, ny + 2), np.inf, dtype=g.dtype)
    pad[:nx, :ny] = g
    rows = [pad, np.minimum(pad, np.roll(pad, -1, 0))]
    rows.append(np.minimum(rows[1], np.roll(pad, -2, 0)))
    out = np.empty((3, 3, nx, ny), dtype=g.dtype)
    for a in range(3):
        r0 = rows[a]
        c1 = np.minimum(r0, np.roll(r0, -1, 1))
        c2 = np.minimum(c1, np.roll(r0, -2, 1))
        for b, m in enumerate((r0, c1, c2)):
            out[a, b] = m[:nx, :ny]
    return out


@dataclass(frozen=True)
class _Bin:
    cos: float
    sin: float
    u0: float
    v0: float
    na: int
    nb: int
    offset: int


class FootprintMap:
    """Earliest print order under a rectangular footprint, per heading bin and lattice cell.

    Build with :meth:`build`.

    Attributes
    ----------
    length_m, width_m : float
        Footprint rectangle along the base's x and y, centred on the base origin, metres.
    resolution_m : float
        Cell side of the order grid and of every heading's lattice, metres.
    yaw_bins : int
        Headings over [0, pi), ``pi / yaw_bins`` apart.
    bounds_m : ndarray, shape (2, 2)
        ``[[xmin, ymin], [xmax, ymax]]``: the material's bounds plus the margin (at least the
        footprint's reach). A footprint centred outside it cannot reach material.
    """

    def __init__(
        self,
        values: np.ndarray,
        bins: list[_Bin],
        length_m: float,
        width_m: float,
        resolution_m: float,
        bounds_m: np.ndarray,
        volume: PrintedVolume,
    ) -> None:
        self._flat = values
        self._bins = bins
        self.length_m = float(length_m)
        self.width_m = float(width_m)
        self.resolution_m = float(resolution_m)
        self.yaw_bins = len(bins)
        self.bounds_m = bounds_m
        self._volume = volume
        self._cos = np.array([b.cos for b in bins])
        self._sin = np.array([b.sin for b in bins])
        self._u0 = np.array([b.u0 for b in bins])
        self._v0 = np.array([b.v0 for b in bins])
        self._na = np.array([b.na for b in bins], dtype=np.int64)
        self._nb = np.array([b.nb for b in bins], dtype=np.int64)
        self._off = np.array([b.offset for b in bins], dtype=np.int64)
        # scalar path: plain Python numbers and a memoryview (indexing yields Python floats)
        self._scalar = [(b.cos, b.sin, b.u0, b.v0, b.na, b.nb, b.offset) for b in bins]
        self._mv = memoryview(values)
        self._inv_res = 1.0 / resolution_m
        self._inv_dyaw = self.yaw_bins / math.pi
        self.clearance_cache: dict = {}

    # ---------------------------------------------------------------- construction
    @classmethod
    def build(
        cls,
        volume: PrintedVolume,
        length_m: float,
        width_m: float,
        resolution_m: float = 0.01,
        margin_m: float = 1.0,
        yaw_bins: int = 90,
    ) -> FootprintMap:
        """Rasterise ``volume`` and min-filter it with the footprint for every heading bin.

        Parameters
        ----------
        volume : PrintedVolume
        length_m, width_m : float
            Footprint rectangle (base x, base y), metres.
        resolution_m : float
            Cell side, metres.
        margin_m : float
            Reported region around the material (:attr:`bounds_m`), at least the footprint's reach.
            It does not change any answer: beyond the footprint's reach of the material every
            pose is free, and the table stops there.
        yaw_bins : int
            Heading bins over [0, pi).
        """
        if min(length_m, width_m, resolution_m) <= 0 or yaw_bins < 1:
            raise ValueError("footprint sides, resolution and yaw_bins must be positive")
        r = float(resolution_m)
        half_bin = math.pi / yaw_bins / 2
        sh = math.sin(half_bin)
        hu = length_m / 2 + width_m / 2 * sh + r / 2
        hv = width_m / 2 + length_m / 2 * sh + r / 2
        reach = math.hypot(hu, hv) + 4 * r  # window (a cell) and lattice resampling (< 2 cells) included
        segments = volume.segments()
        if len(segments) == 0:  # nothing printed yet: every pose is free
            bins = [_Bin(math.cos(k * math.pi / yaw_bins), math.sin(k * math.pi / yaw_bins), 0.0, 0.0, 1, 1, k)
                    for k in range(yaw_bins)]
            return cls(np.full(yaw_bins, np.inf, np.float32), bins, length_m, width_m, r, np.zeros((2, 2)), volume)
        lo, hi = volume.bounds_xy()
        margin = max(float(margin_m), reach)
        region_lo, region_hi = lo - margin, hi + margin
        grid = Grid.covering(lo - r, hi + r, r)
        g = order_grid(segments, volume.width_m / 2, grid)
        wins = _window_mins(_round_down_f32(g))
        # beyond the footprint's reach of the material every answer is +inf: no lattice there
        table_lo, table_hi = lo - reach, hi + reach
        org = np.asarray(grid.origin_m)
        nx, ny = grid.shape
        mu = int(math.floor((hu + r / 2) / r))
        mv = int(math.floor((hv + r / 2) / r))
        from scipy.ndimage import minimum_filter

        corners = np.array(
            [[table_lo[0], table_lo[1]], [table_hi[0], table_lo[1]], [table_lo[0], table_hi[1]], [table_hi[0], table_hi[1]]]
        )
        chunks: list[np.ndarray] = []
        bins: list[_Bin] = []
        offset = 0
        for k in range(yaw_bins):
            th = k * math.pi / yaw_bins
            c, s = math.cos(th), math.sin(th)
            u = corners @ np.array([c, s])
            v = corners @ np.array([-s, c])
            u0, v0 = u.min(), v.min()
            na = int(math.ceil((u.max() - u0) / r)) + 1
            nb = int(math.ceil((v.max() - v0) / r)) + 1
            uc = u0 + r * np.arange(na)
            vc = v0 + r * np.arange(nb)
            qx = c * uc[:, None] - s * vc[None, :]
            qy = s * uc[:, None] + c * vc[None, :]
            # world bbox of each lattice cell's square, in grid cells
            ext = r / 2 * (abs(c) + abs(s))
            i0 = np.floor((qx - ext - org[0]) / r).astype(np.int64)
            i1 = np.floor((qx + ext - org[0]) / r).astype(np.int64)
            j0 = np.floor((qy - ext - org[1]) / r).astype(np.int64)
            j1 = np.floor((qy + ext - org[1]) / r).astype(np.int64)
            # clip to the grid: the part outside it holds no material
            a0, a1 = np.clip(i0, 0, nx - 1), np.clip(i1, 0, nx - 1)
            b0, b1 = np.clip(j0, 0, ny - 1), np.clip(j1, 0, ny - 1)
            inside = (i1 >= 0) & (i0 < nx) & (j1 >= 0) & (j0 < ny)
            lat = wins[np.minimum(a1 - a0, 2), np.minimum(b1 - b0, 2), a0, b0]
            lat = np.where(inside, lat, np.inf)
            filt = minimum_filter(lat, size=(2 * mu + 1, 2 * mv + 1), mode="constant", cval=np.inf)
            # keep only the rows and columns that hold material: a pose off the table is free
            fin = np.isfinite(filt)
            rows, cols = np.flatnonzero(fin.any(axis=1)), np.flatnonzero(fin.any(axis=0))
            if len(rows) == 0:
                filt, ra, cb = np.full((1, 1), np.inf), 0, 0
            else:
                ra, cb = rows[0], cols[0]
                filt = filt[ra : rows[-1] + 1, cb : cols[-1] + 1]
            chunks.append(filt.ravel())
            na, nb = filt.shape
            bins.append(_Bin(c, s, float(u0 + ra * r), float(v0 + cb * r), na, nb, offset))
            offset += na * nb
        values = np.concatenate(chunks)
        bounds = np.stack([region_lo, region_hi])
        return cls(values, bins, length_m, width_m, r, bounds, volume)

    # ---------------------------------------------------------------- properties
    @property
    def nbytes(self) -> int:
        """Memory held by the table, bytes."""
        return int(self._flat.nbytes)

    @property
    def slack_m(self) -> float:
        """Upper bound on how far beyond the exact footprint's edge material can be reported, metres.

        Sum of: the rasteriser's disks (a quarter cell), a lattice cell taking every grid cell its
        square's bounding box meets (``r / sqrt 2 + r sqrt 2 - r / 2``), the window's whole cells
        (a cell), the pose's rounding to a cell (a cell, half of it in the grown rectangle), and
        the rectangle's sweep over half a heading bin.
        """
        r = self.resolution_m
        sweep = max(self.length_m, self.width_m) / 2 * math.sin(math.pi / self.yaw_bins / 2)
        resample = r * math.sqrt(0.5) + r * math.sqrt(2.0) - r / 2
        return r / 4 + resample + r + r + sweep

    # ---------------------------------------------------------------- queries
    def _index(self, x: np.ndarray, y: np.ndarray, yaw: np.ndarray) -> np.ndarray:
        k = np.rint(np.mod(yaw, math.pi) * self._inv_dyaw).astype(np.int64) % self.yaw_bins
        c, s = self._cos[k], self._sin[k]
        a = np.rint((c * x + s * y - self._u0[k]) * self._inv_res).astype(np.int64)
        b = np.rint((-s * x + c * y - self._v0[k]) * self._inv_res).astype(np.int64)
        ok = (a >= 0) & (a < self._na[k]) & (b >= 0) & (b < self._nb[k])
        return np.where(ok, self._off[k] + a * self._nb[k] + b, -1)

    def first_order(self, x: np.ndarray, y: np.ndarray, yaw: np.ndarray) -> np.ndarray:
        """Print order of the earliest material the footprint may cover at each pose (+inf: none).

        Parameters
        ----------
        x, y : array, shape (n,)
            Base origin in the world, metres.
        yaw : array, shape (n,)
            Base heading, radians.

        Returns
        -------
        ndarray, shape (n,), float64
            A lower bound on the exact value (conservative).
        """
        x, y, yaw = np.broadcast_arrays(np.asarray(x, float), np.asarray(y, float), np.asarray(yaw, float))
        idx = self._index(x, y, yaw)
        out = np.full(idx.shape, np.inf)
        ok = idx >= 0
        out[ok] = self._flat[idx[ok]]
        return out

    def collides(self, x: np.ndarray, y: np.ndarray, yaw: np.ndarray, order: np.ndarray | float) -> np.ndarray:
        """True where the footprint may cover material printed before ``order``; shape (n,) bool."""
        return self.first_order(x, y, yaw) < np.asarray(order, dtype=float)

    def first_order_scalar(self, x: float, y: float, yaw: float) -> float:
        """:meth:`first_order` for one pose, without numpy (for OMPL's per-state validity checker)."""
        k = int(round((yaw % math.pi) * self._inv_dyaw)) % self.yaw_bins
        c, s, u0, v0, na, nb, off = self._scalar[k]
        a = int(round((c * x + s * y - u0) * self._inv_res))
        b = int(round((-s * x + c * y - v0) * self._inv_res))
        if 0 <= a < na and 0 <= b < nb:
            return self._mv[off + a * nb + b]
        return math.inf

    def clearance(
        self, x: np.ndarray, y: np.ndarray, yaw: np.ndarray, order: np.ndarray | float, max_m: float = 1.0
    ) -> np.ndarray:
        """Distance from the exact footprint rectangle to material printed before ``order``.

        Exact for the bead model (segments dilated by the bead half-width), capped at ``max_m``;
        0 where they overlap. Slower than :meth:`first_order` (a k-d tree query per pose).

        Returns
        -------
        ndarray, shape (n,), metres
        """
        from armstone.task.clearance import rectangle_clearance

        return rectangle_clearance(
            self._volume, self.length_m, self.width_m, x, y, yaw, order, max_m, cache=self
        )


def exact_first_order(
    volume: PrintedVolume, x: np.ndarray, y: np.ndarray, yaw: np.ndarray, length_m: float, width_m: float
) -> np.ndarray:
    """The exact answer :meth:`FootprintMap.first_order` bounds from below, for checks and benchmarks.

    The earliest order (segment start) of any bead segment, dilated by the bead half-width, that
    the ``length_m`` x ``width_m`` rectangle at each pose intersects (shapely, a polygon per pose:
    milliseconds a pose, so only for validation).

    Returns
    -------
    ndarray, shape (n,); ``inf`` where the rectangle touches no material
    """
    import shapely

    seg = volume.segments()
    polys = shapely.buffer(shapely.linestrings(np.stack([seg.p0, seg.p1], axis=1)), volume.width_m / 2, quad_segs=8)
    tree = shapely.STRtree(polys)
    corners = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * [length_m / 2, width_m / 2]
    rects = []
    for xi, yi, th in zip(x, y, yaw):
        c, s = math.cos(th), math.sin(th)
        rects.append(shapely.Polygon(corners @ np.array([[c, s], [-s, c]]) + [xi, yi]))
    hit_rect, hit_seg = tree.query(rects, predicate="intersects")
    out = np.full(len(x), np.inf)
    np.minimum.at(out, hit_rect, seg.order0[hit_seg])
    return out
