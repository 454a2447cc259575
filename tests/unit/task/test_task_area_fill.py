"""Area fill: perimeters and a zig-zag raster that cover a solid slice at the bead pitch."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
import shapely

from armstone.task import outline as ol
from armstone.task.area_fill import AreaFill, area_fill_path, raster_lines
from armstone.task.assemble import check_crossings
from armstone.task.parametric import PAPER_PATTERN, PAPER_PROCESS, parametric_task

BEAD = 0.006


def star(rng: np.random.Generator, n: int = 9, r0: float = 0.25) -> shapely.Polygon:
    ang = np.linspace(0, 2 * np.pi, n, endpoint=False) + rng.uniform(-0.15, 0.15, n)
    r = r0 * rng.uniform(0.6, 1.0, n)
    return shapely.Polygon(np.stack([r * np.cos(ang), r * np.sin(ang)], axis=1))


def beads(xy: np.ndarray, flags: np.ndarray) -> list[shapely.LineString]:
    return [shapely.LineString(xy[i : i + 2]) for i in np.flatnonzero(flags)]


def check_fill(region: shapely.Geometry, xy: np.ndarray, flags: np.ndarray, pitch: float = BEAD) -> None:
    """Inside, covering, not piling up, not crossing itself."""
    ext = beads(xy, flags)
    inner = region.buffer(-BEAD / 2 + 1e-7)
    assert all(inner.covers(s) for s in ext)  # every bead inside the edge
    printed = shapely.union_all([s.buffer(BEAD / 2, quad_segs=4) for s in ext])
    assert printed.intersection(region).area >= 0.95 * region.area
    deposited = sum(s.length for s in ext) * BEAD
    assert deposited == pytest.approx(region.area * BEAD / pitch, rel=0.06)
    check_crossings(xy, flags, BEAD, 0)


def test_raster_lines_are_a_pitch_apart_and_clipped() -> None:
    square = shapely.box(-0.1, -0.05, 0.1, 0.05)
    lines, ws = raster_lines(square, 0.01, 0.0)
    assert len(lines) == 11 and np.allclose(np.diff(ws), 0.01)
    np.testing.assert_allclose(lines[:, 1:], [[-0.1, 0.1]] * 11, atol=1e-12)
    ring = shapely.Point(0, 0).buffer(0.1, quad_segs=64).difference(shapely.Point(0, 0).buffer(0.05, quad_segs=64))
    lines, ws = raster_lines(ring, 0.01, math.radians(30))
    mid = lines[np.abs(ws[lines[:, 0].astype(int)]) < 0.04]
    assert len(mid) == 2 * len(np.unique(mid[:, 0]))  # lines through the hole come in pairs


@pytest.mark.parametrize("seed", range(4))
def test_star_is_filled_at_the_bead_pitch(seed: int) -> None:
    region = star(np.random.default_rng(seed))
    for layer in (0, 1):
        xy, flags, rep = area_fill_path(region, AreaFill(BEAD), BEAD, layer)
        check_fill(region, xy, flags)
        assert rep.perimeter_loops == 1 and rep.raster_lines > 50
        assert rep.chains <= 4  # one zig-zag, broken only where the outline turns back


def test_odd_layers_turn_the_raster() -> None:
    region = shapely.box(0, 0, 0.3, 0.2)
    fill = AreaFill(BEAD, angle_rad=0.0, perimeters=0)
    (xy0, f0, _), (xy1, f1, _) = (area_fill_path(region, fill, BEAD, k) for k in (0, 1))
    d0 = np.diff(xy0, axis=0)[f0]
    d1 = np.diff(xy1, axis=0)[f1]
    long0 = d0[np.linalg.norm(d0, axis=1) > 0.1]
    long1 = d1[np.linalg.norm(d1, axis=1) > 0.1]
    assert np.allclose(long0[:, 1], 0.0) and np.allclose(long1[:, 0], 0.0)
    assert f0.all() and f1.all()  # a rectangle is one zig-zag


def test_holes_and_islands() -> None:
    ring = shapely.Point(0, 0).buffer(0.2).difference(shapely.Point(0, 0).buffer(0.08))
    island = shapely.box(0.4, -0.1, 0.6, 0.1)
    region = shapely.MultiPolygon([ring, island])
    xy, flags, rep = area_fill_path(region, AreaFill(BEAD, perimeters=2), BEAD, 0)
    check_fill(region, xy, flags)
    assert rep.perimeter_loops == 2 * 2 + 2  # two around the ring's edge, two round its hole, two on the island
    which = [0 if ring.buffer(1e-6).contains(shapely.Point(p)) else 1 for p in xy]
    hops = [i for i in range(len(flags)) if which[i] != which[i + 1]]
    assert len(hops) == 1 and not flags[hops[0]]  # islands one after the other, joined by travel


def test_too_thin_for_a_bead() -> None:
    with pytest.raises(ValueError, match="wider than a bead"):
        area_fill_path(shapely.box(0, 0, 0.5, 0.004), AreaFill(BEAD), BEAD, 0)


def test_parametric_floor_tile() -> None:
    tile = ol.polyline([(0, 0), (0.4, 0), (0.4, 0.3), (0, 0.3)], closed=True)
    pattern = replace(PAPER_PATTERN, kind="area_fill", pitch_m=BEAD, angle_rad=math.radians(45))
    task = parametric_task("tile", tile, pattern, 2, PAPER_PROCESS, crossing_window_m=BEAD)
    assert task.n_layers == 2
    for layer in task.layers:
        xy = layer.xyz_m[:, :2]
        assert xy.min() >= BEAD / 2 - 1e-9 and xy[:, 0].max() <= 0.4 - BEAD / 2 + 1e-9
        assert layer.extruded_length_m == pytest.approx(0.4 * 0.3 / BEAD, rel=0.05)
    assert task.meta["metrics"]["fill.perimeter_loops"] == 1
    with pytest.raises(ValueError, match="closed outline"):
        parametric_task("open", ol.polyline([(0, 0), (1, 0)]), pattern, 1, PAPER_PROCESS)
