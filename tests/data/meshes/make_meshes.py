"""Make the low-poly test meshes shipped beside this file (run by hand; the files are committed).

    .venv/bin/python tests/data/meshes/make_meshes.py

Scan-like solids in millimetres, decimated with open3d's quadric decimation to a few hundred
triangles, so their slices have what real low-poly scans have: runs of short, nearly collinear
segments and corners a few millimetres apart. Every random draw comes from a seeded generator.

- ``slab_{200,400}.stl``: a 1.5 m x 0.8 m x 36 mm slab with a bumpy, rounded-rectangle outline
  (seeds 1 and 2); ``tasks/examples/slab.stl`` is the 400-triangle one of seed 0.
- ``planter_300.stl``: a 1.2 m ring, 35 cm wall, 30 mm tall, bumpy inside and out (seed 3).
- ``tile_chamfered.stl``: a trimesh box with 3 mm chamfers on its vertical edges (two corners
  3 mm apart at each; no decimation), 0.6 m x 0.4 m x 12 mm.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import trimesh

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[2]


def _decimate(vertices: np.ndarray, faces: np.ndarray, target: int) -> trimesh.Trimesh:
    from armstone.io.open3d_loader import import_open3d

    o3d = import_open3d()
    m = o3d.geometry.TriangleMesh(o3d.utility.Vector3dVector(vertices), o3d.utility.Vector3iVector(faces))
    d = m.simplify_quadric_decimation(target_number_of_triangles=target)
    out = trimesh.Trimesh(np.asarray(d.vertices), np.asarray(d.triangles))
    assert out.is_watertight, "decimation opened the mesh; try another seed"
    return out


def slab(seed: int, target: int) -> trimesh.Trimesh:
    """A bumpy rounded-rectangle slab, 1.5 m x 0.8 m x 36 mm (millimetres)."""
    rng = np.random.default_rng(seed)
    cube = trimesh.creation.box(extents=[2, 2, 2]).subdivide_to_size(0.05)
    v = cube.vertices
    rr = np.maximum(np.abs(v[:, 0]), np.abs(v[:, 1]))
    ang = np.arctan2(v[:, 1], v[:, 0])
    bump = 1 + 0.04 * np.sin(3 * ang + 1) + 0.03 * np.sin(7 * ang) + rng.normal(0, 0.003, len(v))
    c, s = np.cos(ang), np.sin(ang)
    ex, ey = np.sign(c) * np.abs(c) ** 0.35, np.sign(s) * np.abs(s) ** 0.35
    xyz = np.stack([750 * rr * ex * bump, 400 * rr * ey * bump, 18 * v[:, 2] + 18 + rng.normal(0, 0.3, len(v))], 1)
    return _decimate(xyz, cube.faces, target)


def planter(seed: int, target: int) -> trimesh.Trimesh:
    """A bumpy ring: outer radius 600 mm, inner 250 mm, 30 mm tall (millimetres)."""
    rng = np.random.default_rng(seed)
    ring = trimesh.creation.annulus(r_min=250, r_max=600, height=30, sections=96).subdivide_to_size(40)
    v = ring.vertices.copy()
    ang = np.arctan2(v[:, 1], v[:, 0])
    bump = 1 + 0.05 * np.sin(5 * ang) + rng.normal(0, 0.004, len(v))
    v[:, :2] *= bump[:, None]
    v[:, 2] += 15 + rng.normal(0, 0.3, len(v))
    return _decimate(v, ring.faces, target)


def chamfered_tile() -> trimesh.Trimesh:
    """A 600 x 400 x 12 mm box whose vertical edges are cut by 3 mm chamfers."""
    from shapely.geometry import Polygon

    a, b, k = 300.0, 200.0, 3.0
    outline = Polygon([(-a + k, -b), (a - k, -b), (a, -b + k), (a, b - k), (a - k, b), (-a + k, b), (-a, b - k), (-a, -b + k)])
    return trimesh.creation.extrude_polygon(outline, 12.0)


def main() -> None:
    slab(0, 400).export(ROOT / "tasks" / "examples" / "slab.stl")
    slab(1, 200).export(HERE / "slab_200.stl")
    slab(2, 400).export(HERE / "slab_400.stl")
    planter(3, 300).export(HERE / "planter_300.stl")
    chamfered_tile().export(HERE / "tile_chamfered.stl")


if __name__ == "__main__":
    main()
