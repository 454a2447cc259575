"""A :class:`PrintTask` from a solid: each slice, cleaned, filled with a band or an area fill.

Per layer: the slice's contours are cleaned within a stated bound (:mod:`armstone.task.contour`),
then either

- a band pattern (cross-hatch, zig-zag, contour) runs in closed bands inside every ring of the
  slice shrunk by half a bead plus half the band (:mod:`armstone.task.mesh_bands`), or
- ``area_fill`` prints perimeters and a zig-zag raster over the whole slice
  (:mod:`armstone.task.area_fill`).

The pieces are visited nearest first and joined into one continuous path: a joining move
extrudes when it stays inside the solid and crosses nothing already printed, and is a travel move
(flagged not extruding) otherwise. The part's size and place are checked against the workspace
before anything is sliced (:mod:`armstone.task.sanity`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from armstone.errors import InputError
from armstone.task.area_fill import AreaFill, area_fill_path
from armstone.task.assemble import Placement, Process, assemble_task, make_layer
from armstone.task.band import BandError
from armstone.task.contour import clean_region
from armstone.task.layer import ORDER_STRIDE
from armstone.task.mesh_bands import band_centrelines, bands_path
from armstone.task.mesh_slice import MeshPlacement, layer_heights, load_mesh, slice_mesh
from armstone.task.parametric import Pattern, area_fill_of
from armstone.task.print_task import PrintTask
from armstone.task.sanity import PartLimits, Workspace, fmt_length

#: ``on_progress(done, total)``: called after each layer (and once with 0 before the first).
ProgressFn = Callable[[int, int], None]


@dataclass(frozen=True)
class Contours:
    """How slice contours are prepared before a pattern is laid in them.

    Attributes
    ----------
    tolerance_m : float
        Bound on how far cleaning may move a contour, metres.
    min_corner_radius_m : float
        Smallest fillet radius at a band's convex corner, metres; a feature that has no room for
        it is cut off where the band cannot reach.
    """

    tolerance_m: float
    min_corner_radius_m: float


def _where(xy: Any, world: Placement) -> str:
    p = world.apply(np.array([[float(xy[0]), float(xy[1]), 0.0]]))[0]
    return f"({p[0]:.3f}, {p[1]:.3f}) m"


def _check_place(mesh: Any, world: Placement, ws: Workspace, lift_m: float, file: str) -> None:
    """Refuse a part that fits the workspace in size but stands outside it (before slicing)."""
    lo, hi = np.asarray(mesh.bounds, dtype=float)
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    w = world.apply(corners)
    wlo, whi = w.min(axis=0), w.max(axis=0)
    low, up = np.asarray(ws.lower_m), np.asarray(ws.upper_m)
    if np.any(wlo[:2] < low) or np.any(whi[:2] > up) or whi[2] + lift_m > ws.max_z_m:
        raise InputError(
            f"the part spans x {wlo[0]:.2f}..{whi[0]:.2f} m, y {wlo[1]:.2f}..{whi[1]:.2f} m, z up to "
            f"{whi[2]:.2f} m, outside the world bounds ({low[0]:g}..{up[0]:g}, {low[1]:g}..{up[1]:g}, "
            f"z <= {ws.max_z_m:g}); move it (placement.xyz_m, source.centre_xy) or enlarge world_bounds",
            file=file,
            key="world_bounds",
        )


def mesh_task(
    name: str,
    path: str | Path,
    placement: MeshPlacement,
    pattern: Pattern,
    process: Process,
    world: Placement = Placement(),
    max_layers: int | None = None,
    require_watertight: bool = True,
    contours: Contours | None = None,
    crossing_window_m: float | None = None,
    workspace: Workspace | None = None,
    on_progress: ProgressFn | None = None,
) -> PrintTask:
    """Slice a mesh at mid-layer heights and fill each slice.

    Layer ``k`` is the solid between ``z_min + k h`` and ``z_min + (k + 1) h``, cut at its middle;
    its nozzle path runs at ``z_min + (k + 1) h + lift``.

    Parameters
    ----------
    name : str
    path : str or Path
        STL, OBJ or PLY.
    placement : MeshPlacement
        Unit and placement of the mesh in the task frame.
    pattern : Pattern
        A band pattern or ``area_fill``.
    process : Process
    world : Placement
        Where the task frame stands in the world.
    max_layers : int, optional
    require_watertight : bool
    contours : Contours, optional
        Default: tolerance a quarter bead, minimum radius half the band plus a quarter bead.
    crossing_window_m : float, optional
        Refuse a layer whose path crosses itself (``PathCrossingError``).
    workspace : Workspace, optional
        Refuse, before slicing, a part that cannot fit it (with the likely unit) or stands outside.
    on_progress : callable, optional
        ``on_progress(done, total)`` after each layer.

    Returns
    -------
    PrintTask
        ``meta`` holds the slicing's figures (``meta["metrics"]``) and ``meta["warnings"]``.

    Raises
    ------
    InputError
        Naming the mesh file: unreadable, empty, not watertight, of the wrong size, or a layer
        that cannot be printed (with the layer, the place and the key to change).
    PathCrossingError
        A layer's path crosses itself (checked when ``crossing_window_m`` is given).
    """
    file = str(path)
    b = process.bead_width_m
    h = process.layer_height_m
    if contours is None:
        contours = Contours(b / 4, pattern.width_m / 2 + b / 4)
    limits = None
    if workspace is not None:
        limits = PartLimits(workspace, min_width_m=2 * b, min_height_m=h / 2, lift_m=process.lift_m)
    mesh = load_mesh(path, placement, require_watertight, limits, world.yaw_rad)
    if workspace is not None:
        _check_place(mesh, world, workspace, process.lift_m, file)
    heights = layer_heights(mesh, h, max_layers)
    fill = area_fill_of(pattern) if pattern.kind == "area_fill" else None
    figures = {
        "contour.tolerance_m": contours.tolerance_m, "contour.displacement_max_m": 0.0,
        "contour.vertices_in": 0.0, "contour.vertices_out": 0.0,
    }
    if fill is None:
        figures.update({"fillets.corners": 0.0, "fillets.reduced_corners": 0.0,
                        "fillets.min_radius_m": pattern.corner_radius_m,
                        "band.trimmed_features": 0.0, "band.trimmed_area_m2": 0.0})
    else:
        figures.update({"fill.perimeter_loops": 0.0, "fill.raster_lines": 0.0, "fill.chains": 0.0})
    warnings: list[str] = []
    layers = []
    if on_progress is not None:
        on_progress(0, len(heights))
    for k, z in enumerate(heights):
        (region,) = slice_mesh(mesh, np.array([z]))
        z_desc = f"layer {k} (z = {z * 1000:.1f} mm)"
        if region.is_empty or region.area <= 0:
            raise InputError(
                f"{z_desc} has no contour: the solid has a gap at that height; repair the mesh "
                "or print fewer layers (source.max_layers)",
                file=file,
            )
        clean, crep = clean_region(region, contours.tolerance_m)
        figures["contour.displacement_max_m"] = max(figures["contour.displacement_max_m"], crep.displacement_m)
        figures["contour.vertices_in"] += crep.vertices_in
        figures["contour.vertices_out"] += crep.vertices_out
        if fill is not None:
            try:
                xy, flags, frep = area_fill_path(clean, fill, b, k)
            except ValueError as exc:
                hint = "; check the mesh's unit (source.unit)" if "wider than a bead" in str(exc) else ""
                raise InputError(f"{z_desc}: {exc}{hint}", file=file, key="source.pattern") from None
            figures["fill.perimeter_loops"] += frep.perimeter_loops
            figures["fill.raster_lines"] += frep.raster_lines
            figures["fill.chains"] += frep.chains
        else:
            xy, flags = _band_layer(clean, pattern, b, k, z_desc, contours, world, file, figures, warnings)
        length = float(np.linalg.norm(np.diff(xy, axis=0), axis=1).sum())
        if length >= ORDER_STRIDE:
            raise InputError(
                f"{z_desc} is {length:.0f} m long; a layer must be shorter than {ORDER_STRIDE:g} m: "
                "widen the pitch (source.pattern.pitch_m) or print a smaller part",
                file=file,
            )
        z_top = float(z + h / 2)
        xyz = np.column_stack([xy, np.full(len(xy), z_top + process.lift_m)])
        layers.append(
            make_layer(k, xyz, flags, process, world, z_top_m=z_top, height_m=h, crossing_window_m=crossing_window_m)
        )
        if on_progress is not None:
            on_progress(k + 1, len(heights))
    meta = {
        "source": "mesh",
        "triangles": int(len(mesh.faces)),
        "bounds_m": np.asarray(mesh.bounds).tolist(),
        "metrics": {k: float(v) for k, v in figures.items()},
        "warnings": warnings,
    }
    return assemble_task(name, layers, process, meta, layer_height_m=h)


def _band_layer(
    clean: Any, pattern: Pattern, b: float, k: int, z_desc: str, contours: Contours, world: Placement,
    file: str, figures: dict[str, float], warnings: list[str],
) -> tuple[np.ndarray, np.ndarray]:
    """One layer of a band pattern; figures and warnings are added to."""
    try:
        bands, rep = band_centrelines(clean, pattern, b, contours.min_corner_radius_m)
    except BandError as exc:
        raise InputError(
            f"{z_desc}: {exc} at {_where(exc.xy, world)} in the world; round the corners (source.pattern."
            f"corner_radius_m, now {fmt_length(pattern.corner_radius_m)}: more than half the band), narrow the band "
            f"(source.pattern.width_m, now {fmt_length(pattern.width_m)}), or fill the slice with "
            "source.pattern: {kind: area_fill}",
            file=file,
        ) from None
    if not bands:
        raise InputError(
            f"{z_desc} has no part wider than the band plus a bead ({fmt_length(pattern.width_m + b)}); "
            "narrow the band (source.pattern.width_m), fill the slice with source.pattern: {kind: area_fill}, "
            "or check the mesh's unit (source.unit)",
            file=file,
        )
    figures["fillets.corners"] += rep.corners
    figures["fillets.reduced_corners"] += rep.corners_reduced
    figures["fillets.min_radius_m"] = min(figures["fillets.min_radius_m"], rep.min_radius_m)
    figures["band.trimmed_features"] += rep.trimmed_features
    figures["band.trimmed_area_m2"] += rep.trimmed_area_m2
    if rep.trimmed_features and not any(w.startswith("band: ") for w in warnings):
        warnings.append(
            f"band: features too narrow for the band are left unfilled (metrics band.trimmed_features and "
            f"band.trimmed_area_m2), the first in {z_desc} at {_where(rep.where[0], world)}; narrow the band "
            "(source.pattern.width_m) to reach them"
        )
    try:
        return bands_path(bands, pattern, clean, b, k)
    except ValueError as exc:  # the pattern cannot be drawn (a pitch far too fine)
        raise InputError(f"{z_desc}: {exc}", file=file, key="source.pattern") from None
