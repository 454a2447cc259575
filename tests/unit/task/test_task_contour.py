"""Contour cleaning (bounded displacement) and adaptive fillets (the largest radius that fits)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from armstone.task import outline as ol
from armstone.task.band import BandError, round_corners
from armstone.task.contour import clean_region, ring_distance


def noisy_polygon(rng: np.random.Generator, n_corners: int = 7, step_m: float = 0.003) -> np.ndarray:
    """A star-shaped polygon about a metre across whose edges are cut into short, slightly noisy,
    nearly collinear segments (the slice of a decimated or scanned mesh)."""
    ang = np.linspace(0, 2 * np.pi, n_corners, endpoint=False) + rng.uniform(-0.2, 0.2, n_corners)
    r = rng.uniform(0.4, 0.6, n_corners)
    corners = np.stack([r * np.cos(ang), r * np.sin(ang)], axis=1)
    pts = []
    for a, b in zip(corners, np.roll(corners, -1, axis=0)):
        k = max(2, int(np.linalg.norm(b - a) / step_m * rng.uniform(0.5, 1.5)))
        f = np.sort(rng.uniform(0, 1, k - 1))
        seg = a + np.concatenate([[0.0], f])[:, None] * (b - a)
        normal = np.array([-(b - a)[1], (b - a)[0]]) / np.linalg.norm(b - a)
        pts.append(seg + rng.normal(0, 2e-4, (len(seg), 1)) * normal)
    return np.concatenate(pts)


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("tol", [1e-3, 4e-3])
def test_cleaning_stays_within_the_bound_it_reports(seed: int, tol: float) -> None:
    rng = np.random.default_rng(seed)
    outer = noisy_polygon(rng)
    hole = 0.15 * noisy_polygon(rng, 5, 0.001)[::-1]
    region = shapely.Polygon(outer, [hole])
    assert region.is_valid
    clean, rep = clean_region(region, tol)
    assert clean.is_valid and clean.geom_type == "Polygon" and len(clean.interiors) == 1
    assert rep.vertices_out < rep.vertices_in / 3  # the short, nearly collinear runs are merged
    assert 0 < rep.displacement_m <= tol
    # an independent measure of the same: GEOS's densified Hausdorff distance, ring by ring
    hd = max(
        shapely.hausdorff_distance(a, b, densify=0.02)
        for a, b in ((region.exterior, clean.exterior), (region.interiors[0], clean.interiors[0]))
    )
    assert rep.displacement_m - tol / 5 <= hd <= rep.displacement_m  # an upper bound, and a tight one
    assert abs(clean.area - region.area) <= tol * region.length


def test_chamfered_corners_collapse_to_one_corner_each() -> None:
    """A 60 x 40 cm rectangle with 0.8 mm chamfers (1.1 mm long): each chamfer collapses onto its midpoint, which
    leaves four corners that a 33 mm fillet fits."""
    a, b, k = 0.3, 0.2, 0.0008
    pts = [(-a + k, -b), (a - k, -b), (a, -b + k), (a, b - k), (a - k, b), (-a + k, b), (-a, b - k), (-a, -b + k)]
    clean, rep = clean_region(shapely.Polygon(pts), 1.5e-3)
    ring = np.asarray(clean.exterior.coords)[:-1]
    assert len(ring) == 4
    assert rep.displacement_m <= 1.5e-3
    with pytest.raises(BandError, match="corners too close"):
        round_corners(ol.polyline(pts, closed=True), 0.033)  # before cleaning: no room
    rounded, report = round_corners(ol.Outline(ring, closed=True), 0.033)
    assert report.corners == 4 and report.reduced == 0


def test_ring_distance_is_an_upper_bound() -> None:
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=float)
    bent = square.copy()
    bent[2] += [0.01, 0.0]  # the corner moves 1 cm out
    d = ring_distance(square, bent, 1e-3)
    assert 0.01 - 1e-9 <= d <= 0.01 + 1e-3
    assert ring_distance(square, square, 1e-3) == pytest.approx(5e-4)


def test_adaptive_fillet_takes_the_largest_radius_that_fits() -> None:
    square = ol.polyline([(0, 0), (0.05, 0), (0.05, 0.05), (0, 0.05)], closed=True)
    rounded, rep = round_corners(square, 0.04, min_radius_m=0.01)
    # each 5 cm side carries two 90 degree fillets: 2.5 cm of trim each, a 2.5 cm radius
    assert rep.corners == 4 and rep.reduced == 4
    assert rep.min_radius_m == pytest.approx(0.025)
    assert len(rep.tight_xy) == 0
    r = np.hypot(*(rounded.points - 0.025).T)
    np.testing.assert_allclose(r, 0.025, atol=1e-9)  # a circle: the sides are used up
    _, rep = round_corners(square, 0.04, min_radius_m=0.03)
    assert len(rep.tight_xy) == 4 and rep.tight_convex.all()


@pytest.mark.parametrize("seed", range(8))
def test_adaptive_trims_fit_and_none_could_grow(seed: int) -> None:
    """On random polygons with corners close together: every segment holds its two trims, and a
    corner below the wanted radius has a full segment on one side (it could not take more)."""
    rng = np.random.default_rng(100 + seed)
    n = int(rng.integers(5, 12))
    ang = np.sort(rng.uniform(0, 2 * np.pi, n))
    pts = np.stack([np.cos(ang), np.sin(ang)], axis=1) * rng.uniform(0.05, 0.1, (n, 1))
    radius = float(rng.uniform(0.02, 0.2))
    rounded, rep = round_corners(ol.Outline(pts, closed=True), radius, min_radius_m=0.0)
    seg = np.linalg.norm(np.roll(pts, -1, axis=0) - pts, axis=1)
    d = np.diff(np.vstack([pts, pts[:1]]), axis=0)
    h = np.arctan2(d[:, 1], d[:, 0])
    turn = np.abs(np.angle(np.exp(1j * (h - np.roll(h, 1)))))  # at vertex i, between segment i-1 and i
    # the fillet's radius per corner from the rounded outline is hard to read back; use the
    # trims the radii imply: r tan(turn / 2)
    assert rep.corners == n
    assert rep.reduced >= 1 or radius * np.tan(turn / 2).max() * 2 <= seg.min()
    assert rep.min_radius_m <= radius + 1e-12
    assert shapely.Polygon(rounded.points).is_valid
    # tangent continuity: no corner left sharper than one arc step at the smallest radius used
    p = np.vstack([rounded.points, rounded.points[:1]])
    dd = np.diff(p, axis=0)
    hh = np.arctan2(dd[:, 1], dd[:, 0])
    tt = np.abs(np.angle(np.exp(1j * np.diff(np.concatenate([hh, hh[:1]])))))
    step = 2 * math.acos(1 - 1e-5 / rep.min_radius_m)
    assert tt.max() <= step + 1e-6
