"""Bands inside a slice: centrelines that a band can follow, and the layer path through them.

The slice region (already cleaned, :mod:`armstone.task.contour`) is shrunk by half a bead plus
half the band with round joins, so every concave turn of the result has at least that radius and
the band's beads stay inside the solid. Convex corners are rounded to the configured radius, or
to the largest that fits (:func:`armstone.task.band.round_corners`). A convex feature that has no
room even for the minimum radius (a sliver of solid narrower than the band) is cut off where the
band cannot reach: the part of it a disk of that radius cannot enter is removed, and its area is
reported. What is left is refused only when a band still cannot follow it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from armstone.task.band import Band, BandError, round_corners
from armstone.task.joins import PathJoiner
from armstone.task.outline import Outline
from armstone.task.parametric import Pattern, band_uv, closed_loop_world
from armstone.task.resample import densify, resample_path

#: Chord tolerance of fillet arcs, metres (as :func:`armstone.task.band.fillet`).
_ARC_TOL_M = 1e-5
#: Centreline sample spacing, metres, and rounds of smoothing (chosen here: the buffer arcs and
#: fillets of a centreline are polygons with chords of about 1.5 mm; where two of them meet, a
#: short chord next to a full turn makes the band's mitred offset fold locally although the curve
#: is wide enough. Resampled every 0.5 mm and smoothed over about +-2 mm (16 rounds of moving each
#: sample half way to its neighbours' mean), the turn is spread evenly; an arc shrinks by about
#: 2 um a round, a straight stretch not at all).
_CENTRE_STEP_M = 5e-4
_SMOOTH_ROUNDS = 16
#: Rounds of cutting off features too narrow for the band before giving up (chosen here: a cut
#: can expose a new narrow feature only next to an old one; two rounds sufficed on every mesh tried).
_TRIM_ROUNDS = 4


@dataclass
class BandReport:
    """How the band centrelines of one slice were made.

    Attributes
    ----------
    corners, corners_reduced : int
        Rounded corners, and those that got less than the configured radius.
    min_radius_m : float
        Smallest fillet radius used, metres (``inf``: none).
    trimmed_features : int
        Narrow convex features cut off because the band cannot enter them.
    trimmed_area_m2 : float
        Area of the band's centreline region they took, square metres.
    """

    corners: int = 0
    corners_reduced: int = 0
    min_radius_m: float = math.inf
    trimmed_features: int = 0
    trimmed_area_m2: float = 0.0
    where: list[tuple[float, float]] = field(default_factory=list)


def arc_segments(radius_m: float) -> int:
    """Segments per quarter circle for buffer arcs, so that each of their vertices turns by less
    than half a fillet step at ``radius_m`` (where an arc meets a straight, the turn adds up to
    less than a step): fillets then leave those arcs alone."""
    if radius_m <= 0:
        return 16
    step = 2.0 * math.acos(max(-1.0, 1.0 - _ARC_TOL_M / radius_m))
    return int(min(512, math.ceil((math.pi / 2) / max(step / 2, 1e-6)) + 1))


def _polygons(geom: Any) -> list[Any]:
    return [g for g in getattr(geom, "geoms", [geom]) if g.geom_type == "Polygon" and not g.is_empty and g.area > 0]


def _rings(poly: Any) -> list[np.ndarray]:
    """Rings of a centreline polygon, solid on the left, without the sub-micrometre segments that
    buffer and difference leave where two curves meet (a band's mitred offset folds on them)."""
    import shapely

    poly = shapely.simplify(poly, _ARC_TOL_M, preserve_topology=True)
    poly = shapely.geometry.polygon.orient(poly, sign=1.0)  # exterior CCW, holes CW: solid on the left
    return [np.asarray(r.coords)[:-1, :2] for r in (poly.exterior, *poly.interiors)]


def _even(outline: Outline) -> Outline:
    """A closed outline resampled at equal arc-length steps and smoothed (see ``_CENTRE_STEP_M``)."""
    pts = np.vstack([outline.points, outline.points[:1]])
    dense, _, _ = resample_path(pts, np.zeros(len(pts) - 1, dtype=np.int64), _CENTRE_STEP_M)
    p = dense[:-1]
    for _ in range(_SMOOTH_ROUNDS):
        p = 0.5 * p + 0.25 * (np.roll(p, 1, axis=0) + np.roll(p, -1, axis=0))
    return Outline(p, closed=True)


def _trim(poly: Any, at: np.ndarray, radius_m: float, qs: int) -> tuple[Any, float, int]:
    """``poly`` without the parts near the points ``at`` that a disk of ``radius_m`` cannot enter."""
    import shapely

    opened = poly.buffer(-radius_m, quad_segs=qs).buffer(radius_m, quad_segs=qs)
    slivers = _polygons(poly.difference(opened))
    pts = shapely.points(at)
    cut = [s for s in slivers if bool(np.any(shapely.distance(s, pts) < 1e-7)) or bool(np.any(s.contains(pts)))]
    if not cut:
        return poly, 0.0, 0
    gone = shapely.union_all(cut)
    # the difference leaves zero-width slits where the cut shared an edge with what stays: a
    # micrometre opening (mitred, so corners stay as they are) removes them
    left = poly.difference(gone).buffer(-1e-6, join_style="mitre").buffer(1e-6, join_style="mitre")
    return left, float(gone.area), len(cut)


def band_centrelines(
    region: Any, pattern: Pattern, bead_width_m: float, min_radius_m: float
) -> tuple[list[Band], BandReport]:
    """Bands a pattern can fill inside a slice region.

    Parameters
    ----------
    region : shapely Polygon or MultiPolygon
        The cleaned slice, metres.
    pattern : Pattern
        Band pattern; ``corner_radius_m`` is the fillet radius wanted.
    bead_width_m : float
    min_radius_m : float
        Smallest fillet radius allowed at a convex corner, metres.

    Returns
    -------
    bands : list of Band
        One per ring (outer boundaries and holes), closed; empty when nothing is wider than the
        band plus a bead.
    report : BandReport

    Raises
    ------
    BandError
        A band cannot follow what is left (``xy`` says where).
    """
    inset = bead_width_m / 2 + pattern.width_m / 2
    radius = pattern.corner_radius_m
    r_min = min(min_radius_m, radius) if radius > 0 else 0.0
    qs = arc_segments(radius)
    core = region.buffer(-inset, quad_segs=qs)
    report = BandReport()
    todo = _polygons(core)
    bands: list[Band] = []
    while todo:
        poly = todo.pop(0)
        for _ in range(_TRIM_ROUNDS):
            rings = [r for r in _rings(poly) if len(r) >= 3]
            rounded = [round_corners(Outline(r, closed=True), radius, _ARC_TOL_M, r_min) for r in rings]
            tight = [rep.tight_xy[rep.tight_convex] for _, rep in rounded]
            tight_xy = np.concatenate(tight) if tight else np.zeros((0, 2))
            if not len(tight_xy):
                break
            poly_new, area, n = _trim(poly, tight_xy, r_min, qs)
            if n == 0:
                break
            report.trimmed_features += n
            report.trimmed_area_m2 += area
            report.where.extend((float(x), float(y)) for x, y in tight_xy[:3])
            parts = _polygons(poly_new)
            if not parts:
                rounded = []
                break
            poly, rest = parts[0], parts[1:]
            todo.extend(rest)
        for outline, rep in rounded:
            report.corners += rep.corners
            report.corners_reduced += rep.reduced
            report.min_radius_m = min(report.min_radius_m, rep.min_radius_m)
            # what is still tight is a kink where a cut meets the contour: the smoothing spreads it,
            # and the fold check below is the judge
            band = Band.along(_even(outline))
            band.check(pattern.width_m / 2)
            bands.append(band)
    return bands, report


def _deep_side_loop(band: Band, pattern: Pattern, layer_index: int) -> np.ndarray:
    """The band's closed pattern, started on its ``+v`` edge (the side facing into the solid), so
    that joining moves to the next ring need not cross the band just printed."""
    uv = densify(band_uv(band, pattern, layer_index), 1e-3)
    top = np.flatnonzero(uv[:, 1] >= uv[:, 1].max() - 1e-12)
    if len(top) and 0 < top[0] < len(uv) - 1:
        k = int(top[0])
        uv = np.vstack([uv[k:], uv[1 : k + 1] + [band.length_m, 0.0]])
    return closed_loop_world(band, uv)


def _rolled_band(band: Band, point: np.ndarray | None) -> Band:
    """The same closed band with its start moved to the centreline vertex nearest ``point``."""
    if point is None:
        return band
    pts = band.centre[:-1]
    k = int(np.argmin(np.linalg.norm(pts - point, axis=1)))
    if k == 0:
        return band
    return Band.along(Outline(np.roll(pts, -k, axis=0), closed=True))


def bands_path(
    bands: list[Band], pattern: Pattern, region: Any, bead_width_m: float, layer_index: int
) -> tuple[np.ndarray, np.ndarray]:
    """One layer's path through every band, nearest band first, joined into one path.

    Returns
    -------
    xy : ndarray, shape (m, 2)
    extruding : ndarray of bool, shape (m - 1,)
    """
    joiner = PathJoiner(region.buffer(-bead_width_m / 2 + 1e-9))
    todo = list(range(len(bands)))
    while todo:
        pos = joiner.pos
        if pos is None:
            k = 0
        else:
            k = min(todo, key=lambda i: float(np.min(np.linalg.norm(bands[i].centre - pos, axis=1))))
        todo.remove(k)
        band = _rolled_band(bands[k], pos)
        joiner.add(_deep_side_loop(band, pattern, layer_index))
    return joiner.path()
