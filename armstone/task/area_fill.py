"""Area fill: perimeters along a slice's edge, and a zig-zag raster over what they enclose.

A band along the contour leaves the middle of a solid slice empty; a slab or a floor tile is a
solid area. Area fill prints ``perimeters`` loops inside the edge, the outermost half a bead in
and each next one ``pitch`` further, then covers the rest with straight raster lines ``pitch``
apart at ``angle`` (turned by 90 deg on odd layers when ``alternate``). Neighbouring lines are
joined end to end into zig-zags where the join stays within a quarter pitch of the raster's area;
elsewhere one piece hops to the next (extruding when the hop stays inside the solid and crosses
nothing printed, as travel otherwise: :class:`armstone.task.joins.PathJoiner`). Islands are
printed one after the other, nearest first, each perimeters first.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from armstone.task.joins import PathJoiner, loop_starting_near

#: Quarter-circle segments of the perimeters' round joins (chosen here: a chord error below
#: 0.3 % of the radius, far below a bead at any inset a slice has).
_QUAD_SEGS = 16
#: How far outside the raster's area a zig-zag join may run, in pitches (chosen here: a quarter
#: pitch overlaps the innermost perimeter's bead by at most a quarter bead when pitch = bead).
_JOIN_MARGIN = 0.25


@dataclass(frozen=True)
class AreaFill:
    """How a solid area is filled.

    Attributes
    ----------
    pitch_m : float
        Distance between neighbouring bead centrelines (perimeters and raster lines), metres.
    angle_rad : float
        Raster line direction from the x axis on even layers, radians.
    alternate : bool
        Odd layers turn the raster by 90 deg.
    perimeters : int
        Loops along the edge before the raster (0: raster only).
    """

    pitch_m: float
    angle_rad: float = math.pi / 4
    alternate: bool = True
    perimeters: int = 1


@dataclass(frozen=True)
class FillReport:
    """What one layer's area fill holds: loops, raster lines, and the zig-zag chains they form."""

    perimeter_loops: int
    raster_lines: int
    chains: int


def _polygons(geom: Any) -> list[Any]:
    return [g for g in getattr(geom, "geoms", [geom]) if g.geom_type == "Polygon" and not g.is_empty and g.area > 0]


def _rings(poly: Any) -> list[np.ndarray]:
    return [np.asarray(r.coords)[:-1, :2] for r in (poly.exterior, *poly.interiors)]


def raster_lines(area: Any, pitch_m: float, angle_rad: float) -> tuple[np.ndarray, np.ndarray]:
    """Straight lines ``pitch_m`` apart across an area, clipped to it (even-odd over its rings).

    Parameters
    ----------
    area : shapely Polygon or MultiPolygon
    pitch_m : float
    angle_rad : float
        Line direction from the x axis.

    Returns
    -------
    lines : ndarray, shape (n, 3)
        ``(j, u0, u1)``: scanline index and the line's extent along it, ``u0 < u1``, in the frame
        turned by ``angle_rad`` (sorted by ``j``, then ``u0``).
    w : ndarray, shape (n_scanlines,)
        Offset of scanline ``j`` across the lines, metres.
    """
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    edges = []
    for poly in _polygons(area):
        for ring in _rings(poly):
            u = ring[:, 0] * c + ring[:, 1] * s
            w = -ring[:, 0] * s + ring[:, 1] * c
            uw = np.stack([u, w], axis=1)
            edges.append(np.hstack([uw, np.roll(uw, -1, axis=0)]))
    if not edges:
        return np.zeros((0, 3)), np.zeros(0)
    e = np.concatenate(edges)
    w_lo, w_hi = float(min(e[:, 1].min(), e[:, 3].min())), float(max(e[:, 1].max(), e[:, 3].max()))
    n = int(math.floor((w_hi - w_lo) / pitch_m + 1e-9)) + 1
    w0 = w_lo + ((w_hi - w_lo) - (n - 1) * pitch_m) / 2
    # a line on the area's edge (an exact multiple of the pitch) is moved a nanometre inside
    ws = np.clip(w0 + pitch_m * np.arange(n), w_lo + 1e-9, w_hi - 1e-9)
    out = []
    for j, wj in enumerate(ws):
        hit = ((e[:, 1] <= wj) & (wj < e[:, 3])) | ((e[:, 3] <= wj) & (wj < e[:, 1]))
        if not hit.any():
            continue
        h = e[hit]
        u = h[:, 0] + (wj - h[:, 1]) * (h[:, 2] - h[:, 0]) / (h[:, 3] - h[:, 1])
        u.sort()
        for a, b in zip(u[0::2], u[1::2]):
            if b - a > 1e-6:
                out.append((j, a, b))
    return (np.asarray(out, dtype=float) if out else np.zeros((0, 3))), ws


def raster_ends(area: Any, pitch_m: float, angle_rad: float) -> tuple[np.ndarray, np.ndarray]:
    """Raster lines of ``area`` in the plane: their ends (n, 2, 2) and scanline indices (n,)."""
    lines, ws = raster_lines(area, pitch_m, angle_rad)
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    jl = lines[:, 0].astype(int)
    w = ws[jl] if len(jl) else np.zeros(0)
    ends = np.stack([np.stack([u * c - w * s, u * s + w * c], axis=-1) for u in (lines[:, 1], lines[:, 2])], axis=1)
    return ends.reshape(-1, 2, 2), jl


def _crosses(link: Any, geoms: Any) -> bool:
    """Whether ``link`` (a 2-point LineString) meets any of ``geoms`` away from its ends."""
    import shapely

    a, b = np.asarray(link.coords)
    d = np.linalg.norm(b - a)
    if d < 1e-12 or not len(geoms):
        return False
    step = (b - a) / d * min(1e-6, d / 4)
    return bool(np.any(shapely.intersects(shapely.LineString([a + step, b - step]), geoms)))


def _raster_chains(area: Any, fill: AreaFill, ends: np.ndarray, jl: np.ndarray, start: np.ndarray | None) -> list[np.ndarray]:
    """Raster lines (``ends``, ``jl`` from :func:`raster_ends`) as zig-zag chains (each (k, 2)),
    in print order. A join between neighbouring lines must stay in the lane around the area and
    cross no raster line and no earlier join."""
    import shapely

    if not len(ends):
        return []
    segs = shapely.linestrings(ends)
    joins: list[Any] = []
    by_line: dict[int, list[int]] = {}
    for i, j in enumerate(jl):
        by_line.setdefault(int(j), []).append(i)
    lane = area.buffer(_JOIN_MARGIN * fill.pitch_m)
    shapely.prepare(lane)
    todo = np.ones(len(ends), dtype=bool)
    chains = []
    pos = start
    while todo.any():
        idx = np.flatnonzero(todo)
        if pos is None:
            i, e0 = int(idx[0]), 0
        else:
            d = np.linalg.norm(ends[idx] - pos, axis=2)  # (k, 2)
            k = int(np.argmin(d.min(axis=1)))
            i, e0 = int(idx[k]), int(np.argmin(d[k]))
        chain = [ends[i, e0], ends[i, 1 - e0]]
        todo[i] = False
        direction = 1
        while True:
            p = chain[-1]
            nxt = None
            for dj in (direction, -direction):
                cands = [m for m in by_line.get(int(jl[i]) + dj, []) if todo[m]]
                if not cands:
                    continue
                dd = np.linalg.norm(ends[cands] - p, axis=2)
                k = int(np.argmin(dd.min(axis=1)))
                m, e = cands[k], int(np.argmin(dd[k]))
                link = shapely.LineString([p, ends[m, e]])
                if lane.contains(link) and not _crosses(link, segs) and not _crosses(link, np.asarray(joins, dtype=object)):
                    nxt = (m, e, dj)
                    joins.append(link)
                    break
            if nxt is None:
                break
            m, e, direction = nxt
            chain.extend([ends[m, e], ends[m, 1 - e]])
            todo[m] = False
            i = m
        chains.append(np.asarray(chain))
        pos = chains[-1][-1]
    return chains


def area_fill_path(
    region: Any, fill: AreaFill, bead_width_m: float, layer_index: int
) -> tuple[np.ndarray, np.ndarray, FillReport]:
    """One layer's area fill of a slice region.

    Parameters
    ----------
    region : shapely Polygon or MultiPolygon
        The (cleaned) slice, metres: the material's edge.
    fill : AreaFill
    bead_width_m : float
    layer_index : int
        Odd layers turn the raster when ``fill.alternate``.

    Returns
    -------
    xy : ndarray, shape (m, 2)
    extruding : ndarray of bool, shape (m - 1,)
    report : FillReport

    Raises
    ------
    ValueError
        Nothing of the region is wider than a bead.
    """
    import shapely

    from armstone.task.layer import ORDER_STRIDE

    estimate = region.area / fill.pitch_m
    if not estimate < ORDER_STRIDE:
        raise ValueError(
            f"filling {region.area:.4g} m2 at a {fill.pitch_m * 1000:.3g} mm pitch takes about {estimate:.4g} m of bead, "
            f"more than a layer may hold ({ORDER_STRIDE:g} m); widen the pitch (pitch_m) or print a smaller part"
        )
    angle = fill.angle_rad + (math.pi / 2 if fill.alternate and layer_index % 2 == 1 else 0.0)
    joiner = PathJoiner(region.buffer(-bead_width_m / 2 + 1e-9))
    islands = _polygons(region)
    loops = lines = chains_n = 0
    while islands:
        pos = joiner.pos
        k = 0 if pos is None else int(np.argmin([isl.distance(shapely.Point(pos)) for isl in islands]))
        island = islands.pop(k)
        loops_k = []
        for p in range(fill.perimeters):
            inset = island.buffer(-(bead_width_m / 2 + p * fill.pitch_m), quad_segs=_QUAD_SEGS)
            loops_k.append([r for poly in _polygons(inset) for r in _rings(poly) if len(r) >= 3])
        area = island.buffer(-(bead_width_m / 2 + fill.perimeters * fill.pitch_m), quad_segs=_QUAD_SEGS)
        ends, jl = raster_ends(area, fill.pitch_m, angle) if not area.is_empty else (np.zeros((0, 2, 2)), np.zeros(0, int))
        # what this island will print: joins made before it is printed must not cross it
        joiner.future = [shapely.LinearRing(r) for rings in loops_k for r in rings] + list(shapely.linestrings(ends))
        for rings in loops_k:
            while rings:
                pos = joiner.pos
                q = 0 if pos is None else int(np.argmin([np.linalg.norm(r - pos, axis=1).min() for r in rings]))
                joiner.add(loop_starting_near(rings.pop(q), joiner.pos))
                loops += 1
        for chain in _raster_chains(area, fill, ends, jl, joiner.pos):
            joiner.add(chain)
            lines += len(chain) // 2
            chains_n += 1
    if not joiner.pieces:
        raise ValueError(f"no part of the slice is wider than a bead ({bead_width_m * 1000:.0f} mm)")
    xy, flags = joiner.path()
    return xy, flags, FillReport(loops, lines, chains_n)
