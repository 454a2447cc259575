"""Parametric tasks: an outline, a band of infill following it, stacked layer on layer.

:func:`band_path` draws one layer's path; :func:`parametric_task` stacks layers into a
:class:`PrintTask`. The paper's two tasks are configured in ``tasks/bowtie.yaml`` and
``tasks/sine.yaml``; :func:`bowtie_task` and :func:`sine_task` build the same tasks from code
(tests, notebooks, other stages' fixtures) with those files' numbers as defaults.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

import armstone.task.outline as outlines
import armstone.task.patterns as patterns
from armstone.task.area_fill import AreaFill, area_fill_path
from armstone.task.assemble import Placement, Process, assemble_task, check_crossings, make_layer
from armstone.task.band import Band, BandError, CornerReport, round_corners
from armstone.task.outline import Outline
from armstone.task.print_task import PrintTask
from armstone.task.resample import densify


@dataclass(frozen=True)
class Pattern:
    """How a band is filled.

    Attributes
    ----------
    kind : str
        ``"cross_hatch"``, ``"zig_zag"``, ``"contour"`` (bands along the outline) or
        ``"area_fill"`` (perimeters and a raster over the area the closed outline encloses).
    width_m : float
        Band width between the outermost bead centrelines, metres (band patterns).
    pitch_m : float
        Line spacing (cross-hatch: square to the lines; zig-zag: along the band; area fill:
        between neighbouring bead centrelines), metres.
    tilt_rad : float
        Cross-hatch line angle from the band's normal, radians.
    alternate : bool
        Odd layers mirror the tilt (cross-hatch) or the phase (zig-zag).
    passes : int
        Contour: number of parallel passes across the band.
    corner_radius_m : float
        Radius the outline's sharp corners are rounded to before the band is laid, metres.
    min_corner_radius_m : float, optional
        Where two corners are too close for ``corner_radius_m``, each gets the largest radius that
        fits down to this, metres; ``None``: the full radius or a :class:`BandError`.
    angle_rad : float
        Area fill: raster direction from the x axis on even layers, radians.
    perimeters : int
        Area fill: loops along the edge before the raster.
    """

    kind: str
    width_m: float
    pitch_m: float = 0.01
    tilt_rad: float = 0.0
    alternate: bool = True
    passes: int = 1
    corner_radius_m: float = 0.0
    min_corner_radius_m: float | None = None
    angle_rad: float = math.pi / 4
    perimeters: int = 1


def area_fill_of(pattern: Pattern) -> AreaFill:
    """The :class:`AreaFill` an ``area_fill`` pattern describes."""
    return AreaFill(pattern.pitch_m, pattern.angle_rad, pattern.alternate, pattern.perimeters)


def band_uv(band: Band, pattern: Pattern, layer_index: int) -> np.ndarray:
    """One layer's pattern in band coordinates, shape (k, 2)."""
    odd = pattern.alternate and layer_index % 2 == 1
    if pattern.kind == "cross_hatch":
        tilt = -pattern.tilt_rad if odd else pattern.tilt_rad
        return patterns.cross_hatch(band.length_m, band.closed, pattern.width_m, pattern.pitch_m, tilt)
    if pattern.kind == "zig_zag":
        return patterns.zig_zag(band.length_m, band.closed, pattern.width_m, pattern.pitch_m, phase=int(odd))
    if pattern.kind == "contour":
        return patterns.contour(band.length_m, band.closed, pattern.width_m, pattern.passes)
    raise ValueError(f"unknown pattern kind {pattern.kind!r}")


def prepare_band(outline: Outline, pattern: Pattern) -> Band:
    """Round the outline's corners and set up band coordinates; raises if the band would fold."""
    return rounded_band(outline, pattern)[0]


def rounded_band(outline: Outline, pattern: Pattern) -> tuple[Band, CornerReport]:
    """:func:`prepare_band` and how its corners were rounded.

    Raises
    ------
    BandError
        A corner has no room for ``pattern.min_corner_radius_m`` (or, without a minimum, for the
        full radius), or the band folds.
    """
    rounded, report = round_corners(outline, pattern.corner_radius_m, min_radius_m=pattern.min_corner_radius_m)
    if len(report.tight_xy):
        raise BandError(
            f"corners too close for a fillet of at least {(pattern.min_corner_radius_m or 0.0) * 1000:.1f} mm",
            report.tight_xy[0],
        )
    band = Band.along(rounded)
    band.check(pattern.width_m / 2)
    return band, report


def band_path(band: Band, pattern: Pattern, layer_index: int, max_step_m: float = 1e-3) -> np.ndarray:
    """One layer's path in the plane.

    Parameters
    ----------
    band : Band
        From :func:`prepare_band`.
    pattern : Pattern
    layer_index : int
        0-based; odd layers are mirrored when ``pattern.alternate``.
    max_step_m : float
        Longest step in band coordinates before mapping (curved stretches stay accurate).

    Returns
    -------
    ndarray, shape (k, 2)
        Dense path vertices, metres.
    """
    return closed_loop_world(band, densify(band_uv(band, pattern, layer_index), max_step_m))


def closed_loop_world(band: Band, uv: np.ndarray) -> np.ndarray:
    """``band.to_world(uv)``, with the end snapped onto the start when the pattern closes
    (``uv[-1] = uv[0] + (length, 0)``): wrapping ``u`` must not leave a sub-nanometre gap that
    geometric predicates would see as the path crossing itself."""
    xy = band.to_world(uv)
    if band.closed and np.allclose(uv[-1], uv[0] + [band.length_m, 0.0], rtol=0, atol=1e-9):
        xy[-1] = xy[0]
    return xy


def parametric_task(
    name: str,
    outline: Outline,
    pattern: Pattern,
    n_layers: int,
    process: Process,
    placement: Placement = Placement(),
    reverse_odd_layers: bool = False,
    crossing_window_m: float | None = None,
    on_progress: Callable[[int, int], None] | None = None,
) -> PrintTask:
    """Stack ``n_layers`` layers of a band following ``outline`` (or of an area fill inside it).

    Layer ``k`` (0-based) is a bead from ``z = k h`` to ``(k + 1) h`` printed by a nozzle path at
    ``(k + 1) h + lift``, ``h`` the layer height.

    Parameters
    ----------
    name : str
    outline : Outline
        In the task frame.
    pattern : Pattern
    n_layers : int
    process : Process
    placement : Placement
    reverse_odd_layers : bool
        Odd layers run the path backwards (an open band then goes out and comes back).
    crossing_window_m : float, optional
        Refuse a path that crosses itself (:class:`armstone.task.checks.PathCrossingError`);
        stretches closer than this along the path are neighbours.
    on_progress : callable, optional
        ``on_progress(done, total)`` after each layer.
    """
    if n_layers < 1:
        raise ValueError("a task needs at least one layer")
    if pattern.kind == "area_fill":
        paths, meta = _area_paths(outline, pattern, process.bead_width_m)
    else:
        band, corners = rounded_band(outline, pattern)
        paths = {p: band_path(band, pattern, p) for p in ((0, 1) if pattern.alternate else (0,))}
        meta = {
            "source": "parametric",
            "centreline_length_m": band.length_m,
            "metrics": {
                "fillets.corners": float(corners.corners),
                "fillets.reduced_corners": float(corners.reduced),
                "fillets.min_radius_m": float(min(corners.min_radius_m, pattern.corner_radius_m)),
            },
        }
    layers = []
    h = process.layer_height_m
    checked: set[int] = set()
    for k in range(n_layers):
        parity = k % 2 if len(paths) == 2 else 0
        xy, flags = paths[parity] if isinstance(paths[parity], tuple) else (paths[parity], None)
        if flags is None:
            flags = np.ones(len(xy) - 1, dtype=bool)
        if crossing_window_m is not None and parity not in checked:  # same parity, same geometry
            check_crossings(xy, flags, crossing_window_m, k)
            checked.add(parity)
        if reverse_odd_layers and k % 2 == 1:
            xy, flags = xy[::-1], flags[::-1]
        z_top = (k + 1) * h
        xyz = np.column_stack([xy, np.full(len(xy), z_top + process.lift_m)])
        layers.append(make_layer(k, xyz, flags, process, placement, z_top_m=z_top, height_m=h))
        if on_progress is not None:
            on_progress(k + 1, n_layers)
    return assemble_task(name, layers, process, meta, layer_height_m=h)


def _area_paths(outline: Outline, pattern: Pattern, bead_width_m: float) -> tuple[dict, dict]:
    """Area-fill paths (xy, flags) per layer parity of the area a closed outline encloses."""
    import shapely

    if not outline.closed:
        raise ValueError("area fill needs a closed outline (the edge of the area to fill)")
    region = shapely.Polygon(outline.points)
    if not region.is_valid or region.area <= 0:
        raise ValueError("area fill needs an outline that does not cross itself")
    fill = area_fill_of(pattern)
    paths, reports = {}, []
    for p in (0, 1) if fill.alternate else (0,):
        xy, flags, rep = area_fill_path(region, fill, bead_width_m, p)
        paths[p] = (xy, flags)
        reports.append(rep)
    meta = {
        "source": "parametric",
        "area_m2": float(region.area),
        "metrics": {
            "fill.perimeter_loops": float(reports[0].perimeter_loops),
            "fill.raster_lines": float(reports[0].raster_lines),
            "fill.chains": float(max(r.chains for r in reports)),
        },
    }
    return paths, meta


# ---------------------------------------------------------------------------------------------
# The paper's tasks with the numbers of tasks/bowtie.yaml and tasks/sine.yaml (keep in step).

#: Paper Sec. VI: 6 mm bead and layers, 1 cm lift, 3 cm/s, samples every 2.5 mm.
PAPER_PROCESS = Process(
    bead_width_m=0.006,
    layer_height_m=0.006,
    lift_m=0.01,
    speed_mps=0.03,
    travel_speed_mps=0.03,
    spacing_m=0.0025,
)

#: Paper Sec. VI, Fig. 7: a 6 cm band, lines 1 cm apart; tilt and corner radius chosen in tasks/bowtie.yaml.
PAPER_PATTERN = Pattern(
    kind="cross_hatch",
    width_m=0.06,
    pitch_m=0.01,
    tilt_rad=math.radians(15.0),
    alternate=True,
    corner_radius_m=0.033,
)

BOWTIE_SIZE_M = (1.94, 0.94)
BOWTIE_WAIST_M = 0.10
BOWTIE_KNOT_M = (0.20, 0.918)
SINE_LENGTH_M = 2.44
SINE_AMPLITUDE_M = 0.12
SINE_PERIODS = 1.95


def bowtie_task(n_layers: int = 5, process: Process = PAPER_PROCESS, pattern: Pattern = PAPER_PATTERN) -> PrintTask:
    """The paper's bowtie (Sec. VI-A): 2 m x 1 m, five layers of 51.93 m (see tasks/bowtie.yaml)."""
    shape = outlines.bowtie(BOWTIE_SIZE_M, BOWTIE_WAIST_M, BOWTIE_KNOT_M)
    return parametric_task("bowtie", shape, pattern, n_layers, process)


def sine_task(n_layers: int = 2, process: Process = PAPER_PROCESS, pattern: Pattern = PAPER_PATTERN) -> PrintTask:
    """The paper's sine (Sec. VI-B): 2.5 m x 0.3 m, out and back, 36.8 m in all (see tasks/sine.yaml)."""
    shape = outlines.sine(SINE_LENGTH_M, SINE_AMPLITUDE_M, SINE_PERIODS)
    return parametric_task("sine", shape, replace(pattern), n_layers, process, reverse_odd_layers=True)
