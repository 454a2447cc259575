"""Self-crossing check, printed-volume meshes and the top-view figure."""

from __future__ import annotations

import math

import numpy as np
import pytest

from armstone.task import Bead, PrintedVolume, order
from armstone.task import outline as ol
from armstone.task.checks import outside_bounds, self_crossings
from armstone.task.mesh_export import footprint_polygons, volume_mesh, write_mesh
from armstone.task.parametric import PAPER_PATTERN, PAPER_PROCESS, parametric_task


def test_figure_eight_crosses_itself() -> None:
    eight = ol.polyline([(-1, -0.5), (1, 0.5), (1, -0.5), (-1, 0.5)], closed=True)
    task = parametric_task("eight", eight, PAPER_PATTERN, 1, PAPER_PROCESS)
    found = self_crossings(task.layers[0], 0.006)
    assert found
    for c in found:  # where the two diagonals meet
        assert abs(c.xy_m[0]) < 0.12 and abs(c.xy_m[1]) < 0.12
        assert c.s_b_m - c.s_a_m > 0.006


def test_paper_tasks_do_not_cross_themselves(bowtie, sine) -> None:
    for task in (bowtie, sine):
        for layer in task.layers[:2]:
            assert self_crossings(layer, task.bead_width_m) == []


def test_outside_bounds() -> None:
    pts = np.array([[0, 0, 0], [6, 0, 0], [0, -7, 0.1]], dtype=float)
    np.testing.assert_array_equal(outside_bounds(pts, [-5, -5, -1], [5, 5, 1]), [1, 2])


def straight_bead(length: float, layer: int = 0) -> Bead:
    x = np.linspace(0, length, 101)
    xyz = np.column_stack([x, np.zeros_like(x), np.full_like(x, 0.016)])
    return Bead(layer, xyz, x, np.ones(len(x), bool), z_bottom_m=0.006 * layer, height_m=0.006)


def test_straight_bead_mesh_has_the_analytic_volume(tmp_path) -> None:
    import trimesh

    vol = PrintedVolume([straight_bead(1.0, 0), straight_bead(1.0, 1)], width_m=0.006)
    mesh = volume_mesh(vol)
    parts = mesh.split()
    assert len(parts) == 2
    stadium = 1.0 * 0.006 + math.pi * 0.003**2  # rectangle plus two round caps
    for k, part in enumerate(parts):
        tm = trimesh.Trimesh(part.vertices_m, part.faces, process=False)
        assert tm.is_watertight
        assert tm.volume == pytest.approx(stadium * 0.006, rel=5e-3)  # round caps are polygons
        assert tm.bounds[0][2] == pytest.approx(0.006 * k) and tm.bounds[1][2] == pytest.approx(0.006 * (k + 1))
    # cut at half of layer 1: half a bead there
    half = volume_mesh(vol, upto_order=order(1, 0.5))
    tm = trimesh.Trimesh(half.split()[1].vertices_m, half.split()[1].faces, process=False)
    assert tm.volume == pytest.approx((0.5 * 0.006 + math.pi * 0.003**2) * 0.006, rel=5e-3)
    write_mesh(mesh, tmp_path / "v.stl")
    write_mesh(mesh, tmp_path / "v.glb")
    scene = trimesh.load(tmp_path / "v.glb")
    assert len(scene.geometry) == 2
    assert trimesh.load(tmp_path / "v.stl").volume == pytest.approx(2 * stadium * 0.006, rel=5e-3)


def test_footprint_polygons_cover_the_beads(sine) -> None:
    vol = PrintedVolume.from_task(sine)
    polys = footprint_polygons(vol)
    assert sorted(polys) == [0, 1]
    import shapely

    for bead in vol.beads:
        pts = shapely.points(bead.xyz_m[:, :2])
        # every sample of the path lies in its layer's footprint, at least half a bead from its edge
        assert np.all(shapely.distance(pts, polys[bead.layer].exterior) >= 0.003 - 2e-4)


def test_top_view_png(tmp_path, sine) -> None:
    from armstone.viz.task_plot import plot_task_top

    path = tmp_path / "top.png"
    plot_task_top(sine, path, dpi=60)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert path.stat().st_size > 5000
