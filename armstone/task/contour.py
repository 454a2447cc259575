"""Clean slice contours before anything is laid along them, within a stated bound.

A mesh's slice has a vertex wherever the plane cuts an edge: a decimated or scanned mesh gives
runs of short, nearly collinear segments and corners a few millimetres apart, which no band of a
few centimetres can follow. Each ring is cleaned in two steps that each move it by at most
``0.4 tol`` (``tol`` the tolerance):

1. Douglas-Peucker at ``0.4 tol`` (GEOS, topology kept) merges near-collinear runs: every point
   of the original lies within ``0.4 tol`` of the simplified ring and back;
2. a segment shorter than ``0.8 tol`` that is left (a corner split in two by a chamfer or by
   noise) is collapsed onto its midpoint; a vertex moves at most once, by at most half the
   segment, and the ring near it by no more.

So the cleaned ring stays within ``0.8 tol`` of the original (Hausdorff distance). The distance
is measured, not assumed: :func:`ring_distance` samples both rings every ``tol / 5`` and adds
the ``tol / 10`` the samples may miss, so the reported bound never exceeds ``tol``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

#: Share of the tolerance each cleaning step may use (two steps and the measurement's slack fit).
_DP = 0.4


@dataclass(frozen=True)
class CleanReport:
    """What cleaning did to one slice.

    Attributes
    ----------
    displacement_m : float
        Upper bound of the Hausdorff distance between each cleaned ring and its original, metres
        (the largest over the rings).
    vertices_in, vertices_out : int
        Ring vertices before and after.
    """

    displacement_m: float
    vertices_in: int
    vertices_out: int


def ring_distance(a: np.ndarray, b: np.ndarray, step_m: float) -> float:
    """Upper bound of the Hausdorff distance between two closed rings.

    Each ring is sampled every ``step_m`` at most and every sample's distance to the other ring
    (its segments) is taken; the distance to a ring is 1-Lipschitz along a segment, so the true
    value exceeds the largest sample by at most ``step_m / 2``, which is added.

    Parameters
    ----------
    a, b : ndarray, shape (k, 2)
        Ring vertices without the closing vertex, metres.
    step_m : float
        Sample spacing, metres.
    """
    import shapely

    def far(p: np.ndarray, q: np.ndarray) -> float:  # largest distance from p's samples to ring q
        samples = np.asarray(shapely.segmentize(shapely.LinearRing(p), step_m).coords)
        segs = shapely.linestrings(np.stack([q, np.roll(q, -1, axis=0)], axis=1))
        _, dist = shapely.STRtree(segs).query_nearest(shapely.points(samples), return_distance=True, all_matches=False)
        return float(dist.max())

    return max(far(a, b), far(b, a)) + step_m / 2


def _collapse_short(ring: np.ndarray, min_len_m: float) -> np.ndarray:
    """Collapse segments shorter than ``min_len_m`` onto their midpoints, shortest first, each
    vertex at most once; at least three vertices stay."""
    n = len(ring)
    seg = np.linalg.norm(np.roll(ring, -1, axis=0) - ring, axis=1)  # segment j: vertex j -> j+1
    moved = np.zeros(n, dtype=bool)
    drop = np.zeros(n, dtype=bool)
    out = ring.copy()
    left = n
    for j in np.argsort(seg, kind="stable"):
        if seg[j] >= min_len_m or left <= 3:
            break
        k = (j + 1) % n
        if moved[j] or moved[k] or drop[j] or drop[k]:
            continue
        out[j] = 0.5 * (ring[j] + ring[k])
        moved[j] = moved[k] = True
        drop[k] = True
        left -= 1
    return out[~drop]


def _clean_ring(ring: np.ndarray, tol_m: float) -> np.ndarray:
    import shapely

    simple = shapely.simplify(shapely.LinearRing(ring), _DP * tol_m, preserve_topology=True)
    pts = np.asarray(simple.coords)[:-1, :2]
    if len(pts) < 3:
        return ring
    return _collapse_short(pts, 2 * _DP * tol_m)


def _oriented_rings(poly: Any) -> list[np.ndarray]:
    import shapely

    poly = shapely.geometry.polygon.orient(poly, sign=1.0)  # exterior CCW, holes CW
    return [np.asarray(r.coords)[:-1, :2] for r in (poly.exterior, *poly.interiors)]


def clean_region(region: Any, tolerance_m: float) -> tuple[Any, CleanReport]:
    """Clean every ring of a slice (see the module's docstring).

    Parameters
    ----------
    region : shapely Polygon or MultiPolygon
        The slice, metres.
    tolerance_m : float
        Bound on how far any ring may move, metres.

    Returns
    -------
    cleaned : shapely Polygon or MultiPolygon
        Valid; exteriors counter-clockwise, holes clockwise.
    report : CleanReport
    """
    import shapely

    polys_out = []
    worst, n_in, n_out = 0.0, 0, 0
    step = tolerance_m / 5
    for poly in getattr(region, "geoms", [region]):
        if poly.is_empty or poly.geom_type != "Polygon":
            continue
        rings = _oriented_rings(poly)
        cleaned = [_clean_ring(r, tolerance_m) for r in rings]
        new = shapely.Polygon(cleaned[0], cleaned[1:])
        if not new.is_valid:  # a collapse made a ring touch itself or another: keep step 1 only
            simple = shapely.simplify(poly, _DP * tolerance_m, preserve_topology=True)
            new = shapely.geometry.polygon.orient(simple, sign=1.0)
            cleaned = _oriented_rings(new)
            if len(cleaned) != len(rings) or not new.is_valid:
                new, cleaned = shapely.geometry.polygon.orient(poly, sign=1.0), rings
        for a, b in zip(rings, cleaned):
            worst = max(worst, ring_distance(a, b, step) if len(a) != len(b) or not np.array_equal(a, b) else 0.0)
        n_in += sum(len(r) for r in rings)
        n_out += sum(len(r) for r in cleaned)
        polys_out.append(new)
    out = polys_out[0] if len(polys_out) == 1 else shapely.MultiPolygon(polys_out)
    return out, CleanReport(worst, n_in, n_out)
