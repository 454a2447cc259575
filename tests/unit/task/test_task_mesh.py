"""Mesh slicing against analytic contours (a box, a tube), and the bands laid in the slices."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import trimesh

from armstone.errors import InputError
from armstone.task.mesh_slice import MeshPlacement, layer_heights, load_mesh, slice_mesh
from armstone.task.mesh_task import mesh_task
from armstone.task.parametric import PAPER_PATTERN, PAPER_PROCESS

SECTIONS = 128


def ngon_area(r: float, n: int = SECTIONS) -> float:
    return 0.5 * n * r * r * math.sin(2 * math.pi / n)


@pytest.fixture()
def tube_file(tmp_path):
    path = tmp_path / "tube.stl"
    trimesh.creation.annulus(r_min=150, r_max=300, height=30, sections=SECTIONS).export(path)
    return path


@pytest.mark.parametrize("suffix", ["stl", "obj", "ply"])
def test_box_slices_are_its_rectangle(tmp_path, suffix: str) -> None:
    import shapely

    path = tmp_path / f"box.{suffix}"
    rng = np.random.default_rng(3)
    ext = rng.uniform(200, 900, 2)
    trimesh.creation.box(extents=[ext[0], ext[1], 24.0]).export(path)
    yaw = float(rng.uniform(-np.pi, np.pi))
    mesh = load_mesh(path, MeshPlacement(unit="mm", xyz_m=(1.0, 2.0, 0.0), yaw_rad=yaw))
    heights = layer_heights(mesh, 0.006)
    np.testing.assert_allclose(heights, [0.003, 0.009, 0.015, 0.021])
    rect = shapely.affinity.rotate(shapely.box(-ext[0] / 2e3, -ext[1] / 2e3, ext[0] / 2e3, ext[1] / 2e3), yaw, use_radians=True, origin=(0, 0))
    rect = shapely.affinity.translate(rect, 1.0, 2.0)
    for region in slice_mesh(mesh, heights):
        assert region.hausdorff_distance(rect) < 1e-6  # float32 vertices in STL and PLY
        assert region.area == pytest.approx(rect.area, rel=1e-6)
        assert len(getattr(region, "interiors", [])) == 0


def test_tube_slices_keep_the_hole(tube_file) -> None:
    mesh = load_mesh(tube_file, MeshPlacement(unit="mm"))
    regions = slice_mesh(mesh, layer_heights(mesh, 0.006))
    assert len(regions) == 5
    for region in regions:
        assert region.geom_type == "Polygon" and len(region.interiors) == 1
        outer = np.asarray(region.exterior.coords)
        inner = np.asarray(region.interiors[0].coords)
        c = math.cos(math.pi / SECTIONS)
        for ring, r in ((outer, 0.3), (inner, 0.15)):
            rad = np.hypot(ring[:, 0], ring[:, 1])
            assert rad.min() >= r * c - 1e-7 and rad.max() <= r + 1e-7  # float32 STL
        assert region.area == pytest.approx(ngon_area(0.3) - ngon_area(0.15), rel=1e-6)


def test_tube_bands_stay_inside_the_wall_in_one_continuous_path(tube_file) -> None:
    task = mesh_task("tube", tube_file, MeshPlacement(unit="mm"), PAPER_PATTERN, PAPER_PROCESS)
    assert task.n_layers == 5
    half_bead = PAPER_PROCESS.bead_width_m / 2
    moved = task.meta["metrics"]["contour.displacement_max_m"]  # cleaning may move a contour this far
    assert 0 < moved <= task.meta["metrics"]["contour.tolerance_m"] == PAPER_PROCESS.bead_width_m / 4
    for layer in task.layers:
        assert layer.extruding.all()  # the hop from the outer band to the inner one stays in the wall
        rad = np.hypot(layer.xyz_m[:, 0], layer.xyz_m[:, 1])
        assert rad.max() <= 0.3 - half_bead + moved
        assert rad.min() >= 0.15 * math.cos(math.pi / SECTIONS) + half_bead - moved
        # both bands are there: samples near both walls
        assert rad.max() > 0.29 and rad.min() < 0.16
        ds = np.diff(layer.s_m)
        assert np.abs(ds - 0.0025).max() < 1e-4
        assert layer.z_top_m == pytest.approx(0.006 * (layer.index + 1))


def test_separate_islands_are_joined_by_travel(tmp_path) -> None:
    a = trimesh.creation.box(extents=[300, 300, 12]).apply_translation([-400, 0, 0])
    b = trimesh.creation.box(extents=[300, 300, 12]).apply_translation([400, 0, 0])
    path = tmp_path / "two.stl"
    trimesh.util.concatenate([a, b]).export(path)
    pattern = replace(PAPER_PATTERN, kind="zig_zag")
    task = mesh_task("two", path, MeshPlacement(unit="mm"), pattern, PAPER_PROCESS)
    for layer in task.layers:
        runs = layer.extruding_runs()
        assert len(runs) == 2
        travel = layer.length_m - layer.extruded_length_m
        assert 0.4 < travel < 1.0  # across the 50 cm gap between the islands' bands


def test_empty_mesh(tmp_path) -> None:
    path = tmp_path / "empty.stl"
    path.write_text("solid empty\nendsolid empty\n")
    with pytest.raises(InputError, match="empty|cannot read") as err:
        load_mesh(path, MeshPlacement())
    assert err.value.file == str(path)


def test_open_mesh(tmp_path) -> None:
    box = trimesh.creation.box(extents=[100, 100, 10])
    box.update_faces(np.arange(len(box.faces)) != 0)
    path = tmp_path / "open.stl"
    box.export(path)
    with pytest.raises(InputError, match="not watertight") as err:
        load_mesh(path, MeshPlacement())
    assert err.value.file == str(path)


def test_slice_with_no_contour(tmp_path) -> None:
    low = trimesh.creation.box(extents=[300, 300, 12]).apply_translation([0, 0, 6])
    high = trimesh.creation.box(extents=[300, 300, 12]).apply_translation([0, 0, 30])
    path = tmp_path / "gap.stl"
    trimesh.util.concatenate([low, high]).export(path)
    with pytest.raises(InputError, match="has no contour") as err:
        mesh_task("gap", path, MeshPlacement(unit="mm"), PAPER_PATTERN, PAPER_PROCESS)
    assert err.value.file == str(path) and "layer 2" in str(err.value)


def test_wall_thinner_than_the_band(tmp_path) -> None:
    path = tmp_path / "thin.stl"
    trimesh.creation.annulus(r_min=280, r_max=300, height=12, sections=64).export(path)
    with pytest.raises(InputError, match="wider than the band.*source.pattern.width_m"):
        mesh_task("thin", path, MeshPlacement(unit="mm"), PAPER_PATTERN, PAPER_PROCESS)


def test_unknown_unit(tube_file) -> None:
    with pytest.raises(InputError, match="unknown mesh unit"):
        load_mesh(tube_file, MeshPlacement(unit="furlong"))


# ------------------------------------------------------------------ low-poly meshes (shipped)
DATA = Path(__file__).resolve().parents[2] / "data" / "meshes"
EXAMPLES = Path(__file__).resolve().parents[3] / "tasks" / "examples"
LOW_POLY = [DATA / "slab_200.stl", DATA / "slab_400.stl", DATA / "planter_300.stl", DATA / "tile_chamfered.stl",
            EXAMPLES / "slab.stl"]
#: The stage's defaults for the paper's band: corner radius half the band plus half a bead, the
#: minimum half the band plus a quarter bead, contours cleaned to a quarter bead.
DEFAULT_BAND = replace(PAPER_PATTERN, min_corner_radius_m=0.03 + 0.0015)


def _inside(task, path: Path, moved: float) -> None:
    """Every extruding sample of every layer lies inside its slice, half a bead in, within the
    distance cleaning may have moved the contour."""
    import shapely

    mesh = load_mesh(path, MeshPlacement(unit="mm"))
    h = PAPER_PROCESS.layer_height_m
    for layer in task.layers:
        (region,) = slice_mesh(mesh, np.array([layer.z_top_m - h / 2]))
        inner = region.buffer(-PAPER_PROCESS.bead_width_m / 2 + moved + 1e-6)
        pts = shapely.points(layer.xyz_m[layer.extruding, :2])
        assert shapely.contains(inner, pts).all(), f"layer {layer.index}"


@pytest.mark.parametrize("path", LOW_POLY, ids=lambda p: p.name)
def test_low_poly_meshes_slice_into_every_layer_with_defaults(path: Path) -> None:
    mesh = load_mesh(path, MeshPlacement(unit="mm"))
    if "tile" not in path.name:
        assert 150 <= len(mesh.faces) <= 500  # a few hundred triangles: short, nearly collinear segments
    expected = len(layer_heights(mesh, PAPER_PROCESS.layer_height_m))
    task = mesh_task(path.stem, path, MeshPlacement(unit="mm"), DEFAULT_BAND, PAPER_PROCESS, crossing_window_m=0.006)
    assert task.n_layers == expected >= 2
    m = task.meta["metrics"]
    assert m["contour.tolerance_m"] == pytest.approx(0.0015)
    assert 0 <= m["contour.displacement_max_m"] <= m["contour.tolerance_m"]
    assert m["contour.vertices_out"] < m["contour.vertices_in"]
    assert m["fillets.corners"] > 0 and m["fillets.min_radius_m"] >= 0.0315 - 1e-12
    for layer in task.layers:
        assert layer.extruding.mean() > 0.95
    _inside(task, path, m["contour.displacement_max_m"])


@pytest.mark.parametrize("path", [DATA / "slab_200.stl", DATA / "planter_300.stl"], ids=lambda p: p.name)
def test_low_poly_meshes_area_fill(path: Path) -> None:
    pattern = replace(PAPER_PATTERN, kind="area_fill", pitch_m=0.006, angle_rad=math.radians(45))
    task = mesh_task(path.stem, path, MeshPlacement(unit="mm"), pattern, PAPER_PROCESS, max_layers=2,
                     crossing_window_m=0.006)
    assert task.n_layers == 2
    m = task.meta["metrics"]
    assert m["contour.displacement_max_m"] <= m["contour.tolerance_m"]
    assert m["fill.perimeter_loops"] >= 2 and m["fill.raster_lines"] > 200
    import shapely

    mesh = load_mesh(path, MeshPlacement(unit="mm"))
    rng = np.random.default_rng(0)
    for layer in task.layers:
        (region,) = slice_mesh(mesh, np.array([layer.z_top_m - 0.003]))
        assert layer.extruded_length_m * 0.006 == pytest.approx(region.area, rel=0.06)  # solid, no pile-up
        # covered: random points of the slice lie within half a bead of an extruding stretch
        xy = layer.xyz_m[:, :2]
        ext = np.flatnonzero(layer.extruding[:-1] & layer.extruding[1:])
        tree = shapely.STRtree(shapely.linestrings(np.stack([xy[ext], xy[ext + 1]], axis=1)))
        (x0, y0, x1, y1) = region.bounds
        pts = shapely.points(rng.uniform([x0, y0], [x1, y1], (4000, 2)))
        pts = pts[shapely.contains(region, pts)]
        _, dist = tree.query_nearest(pts, return_distance=True, all_matches=False)
        assert np.mean(dist <= 0.003 + 1e-6) >= 0.97
    _inside(task, path, m["contour.displacement_max_m"])


def test_narrow_features_are_cut_and_counted(tmp_path) -> None:
    """A plate with a 2 cm finger: the 6 cm band cannot enter the finger. Where the finger joins
    the plate, the band's centreline gets a pointed bump (two arcs about the finger's corners
    meet) that no fillet fits: it is cut off and counted instead of refusing the task."""
    plate = trimesh.creation.box(extents=[400, 300, 12])
    finger = trimesh.creation.box(extents=[100, 20, 12]).apply_translation([240, 0, 0])
    path = tmp_path / "finger.stl"
    trimesh.boolean.union([plate, finger], engine="manifold").export(path)
    task = mesh_task("finger", path, MeshPlacement(unit="mm"), DEFAULT_BAND, PAPER_PROCESS, crossing_window_m=0.006)
    assert task.n_layers == 2
    m = task.meta["metrics"]
    assert m["band.trimmed_features"] == 2  # one a layer
    assert 0 < m["band.trimmed_area_m2"] < 1e-5
    assert task.meta["warnings"] and "band.trimmed_features" in task.meta["warnings"][0]
    assert task.layers[0].xyz_m[:, 0].max() < 0.2  # no band in the finger


def test_corners_without_room_take_the_largest_radius_that_fits(tmp_path) -> None:
    """A 40 x 20 cm plate asked for 10 cm fillets: its band centreline is 33.4 x 13.4 cm, so each
    corner gets 6.7 cm (the short sides are used up), and all four are counted."""
    path = tmp_path / "plate.stl"
    trimesh.creation.box(extents=[400, 200, 12]).export(path)
    task = mesh_task("plate", path, MeshPlacement(unit="mm"), replace(DEFAULT_BAND, corner_radius_m=0.1),
                     PAPER_PROCESS, crossing_window_m=0.006)
    m = task.meta["metrics"]
    assert m["fillets.corners"] == m["fillets.reduced_corners"] == 4 * task.n_layers
    assert m["fillets.min_radius_m"] == pytest.approx(0.134 / 2, abs=1e-6)
    assert m["band.trimmed_features"] == 0 and not task.meta["warnings"]


def test_corner_without_room_for_the_minimum_is_cut_and_warned(tmp_path) -> None:
    """A plate with an 11 cm tab: the band's centreline runs up the tab 4.4 cm wide, so the two
    corners at its end, 4.4 cm apart, hold no 31.5 mm fillet each; the end is cut off where the
    band cannot reach, counted and warned about with where it is."""
    from shapely.geometry import Polygon

    outline = Polygon([(-200, -150), (200, -150), (200, -55), (400, -55), (400, 55), (200, 55), (200, 150), (-200, 150)])
    path = tmp_path / "clipped.stl"
    trimesh.creation.extrude_polygon(outline, 12.0).export(path)
    task = mesh_task("clipped", path, MeshPlacement(unit="mm"), DEFAULT_BAND, PAPER_PROCESS, crossing_window_m=0.006)
    m = task.meta["metrics"]
    assert m["band.trimmed_features"] == task.n_layers == 2
    assert "at (0.367, " in task.meta["warnings"][0]  # at the tab's end, an inset from x = 0.4 m
    assert m["fillets.min_radius_m"] >= 0.0315 - 1e-12


def test_the_refusal_names_layer_place_and_key(tmp_path) -> None:
    """A band too wide for a notch: the message names the layer, the place in the world and the key."""
    from shapely.geometry import Polygon

    notch = Polygon([(-300, -200), (300, -200), (300, 200), (10, 200), (0, 40), (-10, 200), (-300, 200)])
    path = tmp_path / "notch.stl"
    trimesh.creation.extrude_polygon(notch, 12.0).export(path)
    with pytest.raises(InputError) as err:
        mesh_task("notch", path, MeshPlacement(unit="mm"), replace(DEFAULT_BAND, corner_radius_m=0.0,
                  min_corner_radius_m=0.0), PAPER_PROCESS)
    msg = str(err.value)
    assert "layer 0" in msg and "source.pattern.corner_radius_m, now 0 mm" in msg and " m in the world" in msg
    assert err.value.file == str(path)
