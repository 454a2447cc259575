"""A :class:`PrintTask` from a solid: each slice's contours become bands filled with a pattern.

Per layer: the slice region is shrunk by half a bead plus half the band, so the band's beads stay
inside the solid; every ring of the shrunk region (outer boundaries and holes) is the centreline
of one closed band, filled with the pattern. Rings are visited nearest first and joined into one
continuous path: a joining move extrudes when it stays inside the solid and crosses nothing
already printed, and is a travel move (flagged not extruding) otherwise.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from armstone.errors import InputError
from armstone.task.assemble import Placement, Process, assemble_task, make_layer
from armstone.task.band import BandError
from armstone.task.mesh_slice import MeshPlacement, layer_heights, load_mesh, slice_mesh
from armstone.task.outline import Outline
from armstone.task.parametric import Pattern, band_uv, closed_loop_world, prepare_band
from armstone.task.print_task import PrintTask
from armstone.task.resample import densify


def _rings(region: Any, tolerance_m: float) -> list[np.ndarray]:
    """Exterior and interior rings (k, 2) of a (Multi)Polygon, without the closing vertex,
    simplified to ``tolerance_m`` (drops the cut's collinear points and sub-tolerance zig-zags)."""
    import shapely

    out = []
    for poly in getattr(region, "geoms", [region]):
        if poly.is_empty or poly.geom_type != "Polygon":
            continue
        poly = shapely.geometry.polygon.orient(poly, sign=1.0)  # exterior CCW, holes CW
        for ring in [poly.exterior, *poly.interiors]:
            simple = shapely.simplify(shapely.LinearRing(ring), tolerance_m, preserve_topology=True)
            out.append(np.asarray(simple.coords)[:-1, :2])
    return out


def _loop_starting_near(ring: np.ndarray, point: np.ndarray | None) -> np.ndarray:
    if point is None:
        return ring
    k = int(np.argmin(np.linalg.norm(ring - point, axis=1)))
    return np.roll(ring, -k, axis=0)


def _deep_side_loop(band: Any, pattern: Pattern, layer_index: int) -> np.ndarray:
    """The band's closed pattern, started on its ``+v`` edge (the side facing into the solid), so
    that joining moves to the next ring need not cross the band just printed."""
    uv = densify(band_uv(band, pattern, layer_index), 1e-3)
    top = np.flatnonzero(uv[:, 1] >= uv[:, 1].max() - 1e-12)
    if len(top) and 0 < top[0] < len(uv) - 1:
        k = int(top[0])
        uv = np.vstack([uv[k:], uv[1 : k + 1] + [band.length_m, 0.0]])
    return closed_loop_world(band, uv)


def layer_path(
    region: Any,
    pattern: Pattern,
    bead_width_m: float,
    layer_index: int,
    z_desc: str,
    tolerance_m: float = 5e-5,
) -> tuple[np.ndarray, np.ndarray]:
    """One layer's path through every band of a slice region.

    Parameters
    ----------
    region : shapely (Multi)Polygon
        The slice, metres.
    pattern : Pattern
    bead_width_m : float
    layer_index : int
    z_desc : str
        Where the slice is, for messages (``"z = 12.0 mm"``).
    tolerance_m : float
        Contours are simplified to within this distance before the bands are laid, metres.

    Returns
    -------
    xy : ndarray, shape (m, 2)
    extruding : ndarray of bool, shape (m - 1,)

    Raises
    ------
    ValueError
        No ring is left after shrinking, or a band cannot follow a ring.
    """
    import shapely

    inset = bead_width_m / 2 + pattern.width_m / 2
    core = region.buffer(-inset, join_style="mitre", mitre_limit=10.0)
    rings = [r for r in _rings(core, tolerance_m) if len(r) >= 3]
    if not rings:
        raise ValueError(
            f"the slice at {z_desc} has no part wider than the band plus a bead "
            f"({2 * inset * 1000:.0f} mm); narrow the pattern's width or scale the mesh up"
        )
    solid = region.buffer(-bead_width_m / 2 + 1e-9)
    pieces: list[np.ndarray] = []
    flags: list[np.ndarray] = []
    printed: list[Any] = []
    pos: np.ndarray | None = None
    todo = list(range(len(rings)))
    while todo:
        if pos is None:
            k = 0
        else:
            k = min(todo, key=lambda i: float(np.min(np.linalg.norm(rings[i] - pos, axis=1))))
        todo.remove(k)
        ring = _loop_starting_near(rings[k], pos)
        try:
            band = prepare_band(Outline(ring, closed=True), pattern)
        except BandError as exc:
            raise ValueError(f"the slice at {z_desc}: {exc} near {np.round(exc.xy, 4).tolist()}") from None
        xy = _deep_side_loop(band, pattern, layer_index)
        if pos is not None:
            hop = shapely.LineString([pos, xy[0]])
            # away from its ends (which lie on the loops it joins), it must touch nothing printed
            step = (xy[0] - pos) / max(hop.length, 1e-12) * min(1e-6, hop.length / 4)
            inner = shapely.LineString([pos + step, xy[0] - step])
            extrude = bool(solid.contains(hop)) and not any(inner.intersects(p) for p in printed)
            pieces.append(xy[:1])
            flags.append(np.array([extrude]))
        pieces.append(xy if pos is None else xy[1:])
        flags.append(np.ones(len(xy) - 1, dtype=bool))
        printed.append(shapely.LineString(xy))
        pos = xy[-1]
    return np.concatenate(pieces), np.concatenate(flags)


def mesh_task(
    name: str,
    path: str | Path,
    placement: MeshPlacement,
    pattern: Pattern,
    process: Process,
    world: Placement = Placement(),
    max_layers: int | None = None,
    require_watertight: bool = True,
    tolerance_m: float = 5e-5,
    crossing_window_m: float | None = None,
) -> PrintTask:
    """Slice a mesh at mid-layer heights and fill each slice's bands.

    Layer ``k`` is the solid between ``z_min + k h`` and ``z_min + (k + 1) h``, cut at its middle;
    its nozzle path runs at ``z_min + (k + 1) h + lift``.

    Raises
    ------
    InputError
        Naming the mesh file: unreadable, empty, not watertight, or a slice with no contour.
    PathCrossingError
        A layer's path crosses itself (checked when ``crossing_window_m`` is given).
    """
    mesh = load_mesh(path, placement, require_watertight)
    h = process.layer_height_m
    heights = layer_heights(mesh, h, max_layers)
    regions = slice_mesh(mesh, heights)
    layers = []
    for k, (z, region) in enumerate(zip(heights, regions)):
        z_desc = f"z = {z * 1000:.1f} mm (layer {k})"
        if region.is_empty or region.area <= 0:
            raise InputError(
                f"the slice at {z_desc} has no contour: the solid has a gap at that height; repair the mesh "
                "or print fewer layers (source.max_layers)",
                file=str(path),
            )
        try:
            xy, flags = layer_path(region, pattern, process.bead_width_m, k, z_desc, tolerance_m)
        except ValueError as exc:
            raise InputError(str(exc), file=str(path)) from None
        z_top = float(z + h / 2)
        xyz = np.column_stack([xy, np.full(len(xy), z_top + process.lift_m)])
        layers.append(
            make_layer(k, xyz, flags, process, world, z_top_m=z_top, height_m=h, crossing_window_m=crossing_window_m)
        )
    meta = {"source": "mesh", "triangles": int(len(mesh.faces)), "bounds_m": np.asarray(mesh.bounds).tolist()}
    return assemble_task(name, layers, process, meta, layer_height_m=h)
