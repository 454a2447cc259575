"""The perimeter footprint check: a base straddling a bead is free, one whose outline meets it is not."""

from __future__ import annotations

import math

import numpy as np
import pytest

from armstone.plan.problem import ValiditySpec, build_footprint
from armstone.task import PrintedVolume
from armstone.task.footprint import FootprintMap
from armstone.task.footprint_perimeter import PerimeterFootprint, perimeter_points

BASE_L, BASE_W = 0.95, 0.77  # the authors' collision box (TCPPBasic +RRT/AsRobot.m)


def line_volume(length_m: float = 0.4, layers: int = 1, height_m: float = 0.006) -> PrintedVolume:
    """``layers`` straight beads along x from -length/2 to length/2 at y = 0, 1 cm wide."""
    x = np.linspace(-length_m / 2, length_m / 2, 81)
    xyz = np.stack([x, np.zeros_like(x), np.zeros_like(x)], axis=1)
    s = x - x[0]
    return PrintedVolume.from_beads([(k, xyz, s, np.ones(len(x), bool)) for k in range(layers)], 0.01, height_m)


def test_points_cover_the_outline_at_the_stated_spacing() -> None:
    pts = perimeter_points(BASE_L, BASE_W, 0.03)
    assert np.all(np.isclose(np.abs(pts[:, 0]), BASE_L / 2) | np.isclose(np.abs(pts[:, 1]), BASE_W / 2))
    for cx, cy in ((-1, -1), (-1, 1), (1, -1), (1, 1)):  # every corner is a point
        assert np.any(np.all(np.isclose(pts, [cx * BASE_L / 2, cy * BASE_W / 2]), axis=1))
    # walking the outline, no gap exceeds the spacing
    ang = np.arctan2(pts[:, 1] / BASE_W, pts[:, 0] / BASE_L)
    ring = pts[np.argsort(ang)]
    gaps = np.linalg.norm(np.diff(np.vstack([ring, ring[:1]]), axis=0), axis=1)
    assert gaps.max() <= 0.03 + 1e-12 and gaps.min() > 0.02
    assert len(np.unique(np.round(pts, 9), axis=0)) == len(pts)


def test_straddling_base_is_free_under_perimeter_but_not_under_rectangle() -> None:
    vol = line_volume()
    per = PerimeterFootprint.build(vol, BASE_L, BASE_W, 0.03, clearance_m=0.1)
    rect = FootprintMap.build(vol, BASE_L, BASE_W)
    # centred over the 0.4 m bead: wholly inside the outline, at several headings
    x = np.zeros(4)
    y = np.array([0.0, 0.05, -0.1, 0.0])
    yaw = np.array([0.0, 0.3, -0.2, math.pi])
    assert np.all(np.isinf(per.first_order(x, y, yaw)))
    assert not per.collides(x, y, yaw, np.inf).any()
    assert rect.collides(x, y, yaw, np.inf).all()
    assert all(math.isinf(per.first_order_scalar(a, b, c)) for a, b, c in zip(x, y, yaw))
    # the outline's edge on the bead's end, and a long side across the bead: both collide
    x2 = np.array([BASE_L / 2 - 0.19, 0.0])
    y2 = np.array([0.0, BASE_W / 2])
    yaw2 = np.zeros(2)
    assert per.collides(x2, y2, yaw2, np.inf).all()
    assert all(per.first_order_scalar(a, b, c) < math.inf for a, b, c in zip(x2, y2, yaw2))
    # far away: free under both
    assert not per.collides(np.array([3.0]), np.array([3.0]), np.array([0.0]), np.inf).any()
    # clearance is measured from the outline (its edges), not the rectangle's inside
    c = per.clearance(np.array([0.0, 0.0]), np.array([0.0, BASE_W / 2]), np.zeros(2), np.inf, max_m=1.0)
    # nearest edge: a short side, 0.475 - 0.2 - 0.005 m from the bead's end
    assert c[0] == pytest.approx(BASE_L / 2 - 0.2 - 0.005, abs=1e-3) and c[1] == 0.0


def test_a_bead_crossing_the_outline_between_points_counts_only_in_clearance() -> None:
    """The authors' check misses a bead narrower than the point spacing that crosses between two points."""
    x = np.full(41, 0.015)  # a 1 cm bead along y at x = 1.5 cm, halfway between points 3 cm apart
    y = np.linspace(0.2, 0.6, 41)
    xyz = np.stack([x, y, np.zeros_like(x)], axis=1)
    vol = PrintedVolume.from_beads([(0, xyz, y - y[0], np.ones(41, bool))], 0.01, 0.006)
    pts = perimeter_points(0.06, 0.06, 0.03)  # points at x = -3, 0, 3 cm on a 6 cm square's sides
    assert np.allclose(np.unique(np.round(pts[:, 0], 6)), [-0.03, 0.0, 0.03])
    per = PerimeterFootprint.build(vol, 0.06, 0.06, 0.03, clearance_m=0.1, resolution_m=0.002)
    at = (np.array([0.0]), np.array([0.4]), np.array([0.0]))
    assert not per.collides(*at, np.inf).any()
    assert per.clearance(*at, np.inf)[0] == 0.0


def test_refuses_a_print_taller_than_the_belly_clearance() -> None:
    vol = line_volume(layers=5, height_m=0.006)  # top at 3 cm
    PerimeterFootprint.build(vol, BASE_L, BASE_W, 0.03, clearance_m=0.031)
    with pytest.raises(ValueError, match=r"top is 0\.0300 m .*layer 4.*clearance 0\.0290 m"):
        PerimeterFootprint.build(vol, BASE_L, BASE_W, 0.03, clearance_m=0.029)


def test_the_spec_chooses_the_check() -> None:
    vol = line_volume()
    size = np.array([0.8, 0.62])
    rect = build_footprint(vol, size, ValiditySpec(footprint_margin_m=0.075))
    per = build_footprint(vol, size, ValiditySpec(footprint_margin_m=0.075, footprint_check="perimeter"))
    assert isinstance(rect, FootprintMap) and isinstance(per, PerimeterFootprint)
    assert (per.length_m, per.width_m) == pytest.approx((BASE_L, BASE_W))
    with pytest.raises(ValueError, match="unknown footprint_check"):
        build_footprint(vol, size, ValiditySpec(footprint_check="disc"))
    with pytest.raises(ValueError, match="clearance"):
        build_footprint(line_volume(layers=20), size, ValiditySpec(footprint_check="perimeter", base_clearance_m=0.1))


def test_the_stage_config_carries_the_check_into_validity_json(tmp_path) -> None:
    from armstone.stages.tcpp import ValidityConfig, validity_spec

    spec = validity_spec(ValidityConfig(footprint_check="perimeter", footprint_spacing_m=0.02, base_clearance_m=0.05))
    spec.save(tmp_path / "validity.json")
    back = ValiditySpec.load(tmp_path / "validity.json")
    assert (back.footprint_check, back.footprint_spacing_m, back.base_clearance_m) == ("perimeter", 0.02, 0.05)
    with pytest.raises(ValueError):
        ValidityConfig(footprint_check="disc")
