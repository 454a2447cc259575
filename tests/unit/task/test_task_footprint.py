"""The footprint map against brute force (exact rectangle vs bead polygons, shapely) on random poses."""

from __future__ import annotations

import math

import numpy as np
import pytest

from armstone.task import ORDER_STRIDE, PrintedVolume, footprint, order
from armstone.task.footprint import FootprintMap
from armstone.task.outline import arc, bowtie
from armstone.task.parametric import PAPER_PATTERN, PAPER_PROCESS, parametric_task

BASE_L, BASE_W = 0.8, 0.62


def exact_first_order(vol: PrintedVolume, x, y, yaw, length=BASE_L, width=BASE_W) -> np.ndarray:
    return footprint.exact_first_order(vol, x, y, yaw, length, width)


@pytest.fixture(scope="module")
def small_volume() -> PrintedVolume:
    """Two layers of a 1.2 m bowtie: corners, a waist, a knot, and print order within and across layers."""
    shape = bowtie((1.2, 0.6), 0.12, (0.16, 0.5))
    task = parametric_task("small", shape, PAPER_PATTERN, 2, PAPER_PROCESS)
    return PrintedVolume.from_task(task)


@pytest.fixture(scope="module")
def poses(small_volume: PrintedVolume):
    rng = np.random.default_rng(7)
    n = 600
    (x0, y0), (x1, y1) = small_volume.bounds_xy()
    x = rng.uniform(x0 - 0.6, x1 + 0.6, n)
    y = rng.uniform(y0 - 0.6, y1 + 0.6, n)
    yaw = rng.uniform(-2 * math.pi, 2 * math.pi, n)
    layer = rng.integers(0, 2, n)
    o = order(layer, rng.uniform(0, small_volume.beads[0].s_m[-1], n))
    return x, y, yaw, o, exact_first_order(small_volume, x, y, yaw)


@pytest.mark.parametrize("resolution_m,yaw_bins", [(0.01, 90), (0.02, 45)])
def test_never_reports_free_where_material_is(small_volume, poses, resolution_m, yaw_bins) -> None:
    x, y, yaw, o, exact = poses
    fm = FootprintMap.build(small_volume, BASE_L, BASE_W, resolution_m=resolution_m, margin_m=0.5, yaw_bins=yaw_bins)
    first = fm.first_order(x, y, yaw)
    assert np.all(first <= exact)  # conservative: a lower bound of the exact earliest order
    hits = exact < o
    assert hits.any() and (~hits).any()
    assert np.all(fm.collides(x, y, yaw, o)[hits])
    # false "collides": few, and only close to material
    false = fm.collides(x, y, yaw, o) & ~hits
    rate = false.sum() / (~hits).sum()
    assert rate < (0.12 if resolution_m == 0.01 else 0.25)
    if false.any():
        near = fm.clearance(x[false], y[false], yaw[false], o[false])
        assert near.max() <= fm.slack_m


def test_scalar_path_matches_vectorised(small_volume, poses) -> None:
    x, y, yaw, *_ = poses
    fm = FootprintMap.build(small_volume, BASE_L, BASE_W, resolution_m=0.02, yaw_bins=45)
    vec = fm.first_order(x, y, yaw)
    sca = np.array([fm.first_order_scalar(float(a), float(b), float(c)) for a, b, c in zip(x, y, yaw)])
    np.testing.assert_array_equal(vec, sca)


def test_yaw_is_periodic_in_a_half_turn(small_volume, poses) -> None:
    x, y, yaw, *_ = poses
    fm = FootprintMap.build(small_volume, BASE_L, BASE_W, resolution_m=0.02, yaw_bins=45)
    np.testing.assert_array_equal(fm.first_order(x, y, yaw), fm.first_order(x, y, yaw + math.pi))


def test_far_away_poses_are_free(small_volume) -> None:
    fm = FootprintMap.build(small_volume, BASE_L, BASE_W, resolution_m=0.02, yaw_bins=45)
    assert np.all(np.isinf(fm.first_order(np.array([50.0, -50.0]), np.array([0.0, 3.0]), np.array([0.0, 1.0]))))
    assert math.isinf(fm.first_order_scalar(50.0, 0.0, 0.3))


def test_clearance_is_zero_exactly_on_overlap(small_volume, poses) -> None:
    x, y, yaw, o, exact = poses
    fm = FootprintMap.build(small_volume, BASE_L, BASE_W, resolution_m=0.02, yaw_bins=45)
    cl = fm.clearance(x, y, yaw, o)
    hits = exact < o
    assert np.all(cl[hits] == 0.0)
    assert np.all(cl[~hits] >= 0.0)
    # where the exact answer is free, a clearance of zero can only come from a grazing contact
    assert np.mean(cl[~hits] > 1e-6) > 0.99


def test_clearance_against_an_arc_of_known_radius() -> None:
    """A ring of bead of radius R: from its centre the rectangle's corner is the closest point."""
    from armstone.task import Bead

    ring = arc((0.0, 0.0), 1.0, 0.0, 2 * math.pi, max_step_m=0.002).points
    xyz = np.column_stack([ring, np.zeros(len(ring))])
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(xyz, axis=0), axis=1))])
    vol = PrintedVolume([Bead(0, xyz, s, np.ones(len(s), bool), 0.0, 0.006)], width_m=0.006)
    fm = FootprintMap.build(vol, BASE_L, BASE_W, resolution_m=0.02, yaw_bins=45)
    expected = 1.0 - math.hypot(BASE_L / 2, BASE_W / 2) - 0.003
    got = fm.clearance(np.zeros(3), np.zeros(3), np.array([0.0, 0.7, 2.0]), ORDER_STRIDE)
    np.testing.assert_allclose(got, expected, atol=2e-5)


def test_volume_save_load(tmp_path, small_volume) -> None:
    small_volume.save(tmp_path / "volume.npz")
    back = PrintedVolume.load(tmp_path / "volume.npz")
    assert back.width_m == small_volume.width_m and len(back.beads) == len(small_volume.beads)
    for a, b in zip(small_volume.beads, back.beads):
        np.testing.assert_array_equal(a.xyz_m, b.xyz_m)
        np.testing.assert_array_equal(a.s_m, b.s_m)
        assert (a.layer, a.z_bottom_m, a.height_m) == (b.layer, b.z_bottom_m, b.height_m)


def test_segments_cut_at_an_order(small_volume) -> None:
    cut = order(1, 3.0)
    seg = small_volume.segments(upto_order=cut)
    assert seg.order1.max() == pytest.approx(cut)
    assert np.all(seg.order0 < cut)
    full = small_volume.segments()
    before = full.order0 < cut
    assert len(seg) == before.sum()
    np.testing.assert_array_equal(seg.p0, full.p0[before])
    last = np.flatnonzero(before)[-1]
    f = (cut - full.order0[last]) / (full.order1[last] - full.order0[last])
    np.testing.assert_allclose(seg.p1[-1], full.p0[last] + f * (full.p1[last] - full.p0[last]))


def test_nothing_printed_yet_is_free_everywhere() -> None:
    vol = PrintedVolume.from_beads([], width_m=0.006, layer_height_m=0.006)
    fm = FootprintMap.build(vol, BASE_L, BASE_W)
    assert np.all(np.isinf(fm.first_order(np.zeros(4), np.arange(4.0), np.zeros(4))))
    assert math.isinf(fm.first_order_scalar(0.0, 0.0, 0.0))
    assert np.all(fm.clearance(np.zeros(2), np.zeros(2), np.zeros(2), 1e9) == 1.0)
