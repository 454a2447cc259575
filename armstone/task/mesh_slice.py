"""Load a solid (STL, OBJ, PLY) and cut it into planar contours, holes kept.

The cut is computed on the mesh's unique edges, so neighbouring triangles share the exact same
crossing point and contours close without tolerance matching; rings are combined with the
even-odd rule (a ring inside a ring is a hole, inside that an island, ...).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from armstone.errors import InputError
from armstone.task.mesh_vertices import read_vertices
from armstone.task.sanity import UNITS, PartLimits, check_part_size


@dataclass(frozen=True)
class MeshPlacement:
    """Where a mesh stands in the task frame.

    Attributes
    ----------
    unit : str
        Unit of the mesh's coordinates (a key of :data:`UNITS`).
    xyz_m : (3,)
        Translation after scaling and rotation, metres.
    yaw_rad : float
        Rotation about z, radians.
    drop_to_floor : bool
        Translate so the lowest point is at ``z = xyz_m[2]``.
    centre_xy : bool
        Translate so the middle of the bounding box is at ``xyz_m[:2]``.
    """

    unit: str = "mm"
    xyz_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    yaw_rad: float = 0.0
    drop_to_floor: bool = True
    centre_xy: bool = False


def load_mesh(
    path: str | Path,
    placement: MeshPlacement,
    require_watertight: bool = True,
    limits: PartLimits | None = None,
    world_yaw_rad: float = 0.0,
) -> Any:
    """Read a mesh with trimesh, check it, and place it.

    The size check (``limits``) runs on the file's own numbers before anything is merged or
    sliced; for STL and OBJ before trimesh is even imported (:mod:`armstone.task.mesh_vertices`),
    so a wrong unit is told at once.

    Parameters
    ----------
    path : str or Path
    placement : MeshPlacement
    require_watertight : bool
    limits : PartLimits, optional
        Refuse a part that cannot fit or is too small, naming the likely unit
        (:func:`armstone.task.sanity.check_part_size`).
    world_yaw_rad : float
        Yaw the task frame gets in the world, radians (the size check turns the part by it).

    Returns
    -------
    trimesh.Trimesh
        In metres, in the task frame.

    Raises
    ------
    InputError
        Unreadable, empty, not finite, of the wrong size or (when required) not watertight.
    """
    p = Path(path)
    if placement.unit not in UNITS:
        raise InputError(f"unknown mesh unit {placement.unit!r}; use one of {', '.join(UNITS)}", file=str(p))
    yaw = placement.yaw_rad + world_yaw_rad
    raw = read_vertices(p) if limits is not None else None
    if raw is not None:  # STL and OBJ: checked before trimesh (and scipy) are even imported
        _check_size(raw, placement.unit, limits, yaw, str(p))
    import trimesh

    try:
        mesh = trimesh.load(p, force="mesh", process=False)
    except Exception as exc:  # trimesh raises many kinds for a bad file
        raise InputError(f"cannot read the mesh ({type(exc).__name__}: {exc}); give an STL, OBJ or PLY file", file=str(p)) from None
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise InputError("the mesh is empty (no triangles); give a solid with faces", file=str(p))
    v = np.asarray(mesh.vertices, dtype=float)
    if not np.all(np.isfinite(v)):
        raise InputError("the mesh has coordinates that are not finite numbers (nan or inf); repair it", file=str(p))
    if limits is not None and raw is None:
        _check_size(v, placement.unit, limits, yaw, str(p))
    mesh.process(validate=False)
    if len(mesh.faces) == 0:
        raise InputError("the mesh has no triangle with three distinct corners; give a solid with faces", file=str(p))
    if require_watertight and not mesh.is_watertight:
        open_edges = int(len(trimesh.grouping.group_rows(mesh.edges_sorted, require_count=1)))
        raise InputError(
            f"the mesh is not watertight ({open_edges} edges belong to one triangle only); repair it "
            "(e.g. close its holes) so that its slices are closed contours",
            file=str(p),
        )
    mesh = mesh.copy()
    mesh.apply_scale(UNITS[placement.unit])
    c, s = math.cos(placement.yaw_rad), math.sin(placement.yaw_rad)
    rot = np.eye(4)
    rot[:2, :2] = [[c, -s], [s, c]]
    mesh.apply_transform(rot)
    lo, hi = mesh.bounds
    shift = np.asarray(placement.xyz_m, dtype=float).copy()
    if placement.drop_to_floor:
        shift[2] -= lo[2]
    if placement.centre_xy:
        shift[:2] -= (lo[:2] + hi[:2]) / 2
    mesh.apply_translation(shift)
    return mesh


def _check_size(vertices: np.ndarray, unit: str, limits: PartLimits, yaw_rad: float, file: str) -> None:
    """The part's extent, turned by ``yaw_rad``, against the limits (see :func:`check_part_size`)."""
    v = np.asarray(vertices, dtype=float)
    if not len(v):
        return
    if not np.all(np.isfinite(v)):
        raise InputError("the mesh has coordinates that are not finite numbers (nan or inf); repair it", file=file)
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    xy = v[:, :2] @ np.array([[c, s], [-s, c]])
    ext = np.array([np.ptp(xy[:, 0]), np.ptp(xy[:, 1]), np.ptp(v[:, 2])])
    check_part_size(ext, unit, limits, file)


def _rings_at(vertices: np.ndarray, faces_edges: np.ndarray, edges: np.ndarray, z: float) -> list[np.ndarray]:
    """Closed rings (k, 2) where the plane at height ``z`` cuts the surface."""
    d = vertices[:, 2] - z
    if np.any(np.abs(d) < 1e-12):  # a vertex on the plane: nudge the plane
        d = vertices[:, 2] - (z + 1e-9)
    above = d > 0
    cross = above[edges[:, 0]] != above[edges[:, 1]]
    if not cross.any():
        return []
    ce = np.flatnonzero(cross)
    a, b = edges[ce, 0], edges[ce, 1]
    t = d[a] / (d[a] - d[b])
    pts = vertices[a, :2] + t[:, None] * (vertices[b, :2] - vertices[a, :2])
    node = np.full(len(edges), -1, dtype=np.int64)
    node[ce] = np.arange(len(ce))
    fe = node[faces_edges]  # (f, 3) crossing-node per face edge or -1
    hit = (fe >= 0).sum(axis=1) == 2
    pair = np.sort(fe[hit], axis=1)[:, 1:]  # the two nodes (the -1 sorts first)
    adj: list[list[int]] = [[] for _ in range(len(ce))]
    for u, v in pair:
        adj[u].append(v)
        adj[v].append(u)
    seen = np.zeros(len(ce), dtype=bool)
    rings = []
    for start in range(len(ce)):
        if seen[start] or len(adj[start]) != 2:
            continue
        ring = [start]
        seen[start] = True
        prev, cur = start, adj[start][0]
        while cur != start and not seen[cur] and len(adj[cur]) == 2:
            ring.append(cur)
            seen[cur] = True
            nxt = adj[cur][0] if adj[cur][0] != prev else adj[cur][1]
            prev, cur = cur, nxt
        if cur == start and len(ring) >= 3:
            rings.append(pts[ring])
    return rings


def slice_mesh(mesh: Any, heights_m: np.ndarray) -> list[Any]:
    """Contours of ``mesh`` at each height.

    Parameters
    ----------
    mesh : trimesh.Trimesh
        Watertight, metres.
    heights_m : ndarray, shape (n,)

    Returns
    -------
    list of shapely (Multi)Polygon, one per height (empty where the plane misses the solid)
    """
    import shapely

    vertices = np.asarray(mesh.vertices, dtype=float)
    edges = np.asarray(mesh.edges_unique)
    faces_edges = np.asarray(mesh.faces_unique_edges)
    out = []
    for z in np.asarray(heights_m, dtype=float):
        rings = _rings_at(vertices, faces_edges, edges, float(z))
        polys = [shapely.Polygon(r) for r in rings]
        polys = [shapely.make_valid(p) if not p.is_valid else p for p in polys if p.area > 0]
        if not polys:
            out.append(shapely.MultiPolygon())
            continue
        region = polys[0]
        for p in polys[1:]:
            region = shapely.symmetric_difference(region, p)  # even-odd fill
        out.append(shapely.normalize(region))
    return out


def layer_heights(mesh: Any, layer_height_m: float, max_layers: int | None = None) -> np.ndarray:
    """Mid-layer cutting heights ``z_min + (k + 1/2) h`` for the layers that fit the mesh's height."""
    lo, hi = float(mesh.bounds[0][2]), float(mesh.bounds[1][2])
    n = int(math.floor((hi - lo) / layer_height_m + 0.5))
    n = max(1, n if max_layers is None else min(n, max_layers))
    return lo + (np.arange(n) + 0.5) * layer_height_m
