"""slice: a print task description -> the nozzle reference per layer and the printed volume.

Reads the task (a parametric outline with an infill pattern, a mesh, or slicer G-code; the task
YAML's keys are this stage's config), and writes ``task.npz`` (:class:`armstone.task.PrintTask`),
``volume.npz`` (:class:`armstone.task.PrintedVolume`), ``top.png`` and the volume as
``volume.stl`` and ``volume.glb`` (one body per layer). Bad input (an unreadable or open mesh, a
slice with no contour, G-code that prints nothing, a path crossing itself, a task outside the
world bounds) stops the stage before anything is written.
"""

from typing import Any

from pydantic import ConfigDict, Field

from armstone.pipeline.stage import StageConfig, StageContext, StageDef
from armstone.pipeline.units import Metres, MetresPerSecond
from armstone.stages.task_config import OptionalMetres, OptionalMetresPerSecond, PlacementConfig, Source, WorldBounds

__all__ = ["STAGE", "SliceConfig", "build_task"]


class SliceConfig(StageConfig):
    """A print task: where its path comes from and how it is printed."""

    model_config = ConfigDict(extra="forbid", validate_assignment=True, allow_inf_nan=False)

    name: str = Field("task", description="name of the task (figures, reports)")
    source: Source = Field(description="parametric | mesh | gcode (the `kind:` key)")
    bead_width_m: Metres = Field(0.006, gt=0, description="deposited bead width, metres (paper Sec. III-D: 6 mm nozzle)")
    layer_height_m: Metres = Field(0.006, gt=0, description="layer thickness, metres (paper Sec. VI-A: 6 mm)")
    lift_m: Metres = Field(0.01, ge=0, description="nozzle path above the top of the layer it prints, metres (paper Sec. VI-A: 1 cm)")
    speed_mps: MetresPerSecond = Field(0.03, gt=0, description="print speed, m/s (paper Sec. VI-A: 3 cm/s)")
    travel_speed_mps: OptionalMetresPerSecond = Field(
        None, gt=0, description="speed of travel moves, m/s; default the print speed (chosen here: the arm never rushes)"
    )
    spacing_m: Metres = Field(0.0025, gt=0, description="sample spacing along the path, metres (paper Sec. VI-A: 2.5 mm)")
    placement: PlacementConfig = Field(default_factory=PlacementConfig, description="where the task stands in the world")
    world_bounds: WorldBounds = Field(default_factory=WorldBounds, description="the task must fit inside")
    check_self_crossing: bool = Field(True, description="refuse paths that cross themselves")
    crossing_window_m: OptionalMetres = Field(
        None, gt=0, description="stretches closer than this along the path are neighbours, not a crossing; default the bead width"
    )
    png_dpi: int = Field(150, ge=30, le=600, description="resolution of top.png, dots per inch (chosen here: readable on screen)")


def _domain_pattern(p: Any, bead_width_m: float) -> Any:
    from armstone.task.parametric import Pattern

    if p.kind == "area_fill":
        return Pattern(
            kind=p.kind, width_m=0.0, pitch_m=p.pitch_m or bead_width_m, alternate=p.alternate,
            angle_rad=p.angle_rad, perimeters=p.perimeters,
        )
    radius = p.corner_radius_m if p.corner_radius_m is not None else p.width_m / 2 + bead_width_m / 2
    min_radius = p.min_corner_radius_m if p.min_corner_radius_m is not None else p.width_m / 2 + bead_width_m / 4
    return Pattern(
        kind=p.kind,
        width_m=p.width_m,
        pitch_m=getattr(p, "pitch_m", 0.01),
        tilt_rad=getattr(p, "tilt_rad", 0.0),
        alternate=getattr(p, "alternate", False),
        passes=getattr(p, "passes", 1),
        corner_radius_m=radius,
        min_corner_radius_m=min(min_radius, radius),
    )


def _domain_outline(o: Any) -> Any:
    from armstone.task import outline as ol

    if o.kind == "polyline":
        shape = ol.polyline(o.points_m, o.closed)
    elif o.kind == "arc":
        shape = ol.arc(o.centre_m, o.radius_m, o.start_rad, o.sweep_rad)
    elif o.kind == "sine":
        shape = ol.sine(o.length_m, o.amplitude_m, o.periods, o.phase_rad)
    elif o.kind == "bowtie":
        shape = ol.bowtie(o.size_m, o.waist_height_m, o.knot_size_m)
    else:  # compose
        parts = []
        for i, part in enumerate(o.parts):
            try:
                parts.append(_domain_outline(part))
            except ValueError as exc:
                raise ValueError(f"parts[{i}]: {exc}") from None
        shape = ol.compose(parts, o.closed, o.tolerance_m)
    return ol.transformed(shape, o.offset_m, o.yaw_rad)


def build_task(cfg: SliceConfig, on_progress: Any = None, on_lines: Any = None) -> Any:
    """The :class:`armstone.task.PrintTask` a validated config describes (nothing is written).

    ``on_progress(done, total)`` is called as layers are built, ``on_lines(done, total)`` as a
    G-code file is read.

    Raises
    ------
    InputError
        Bad input: the source file (mesh, G-code) or the config key to change is named.
    """
    from armstone.errors import InputError
    from armstone.task.checks import PathCrossingError

    try:
        return _build(cfg, on_progress, on_lines)
    except PathCrossingError as exc:
        raise InputError(
            f"{exc}; change the outline so that its band does not overlap itself, or set check_self_crossing: false",
            file=getattr(cfg.source, "file", None),
            key=None if hasattr(cfg.source, "file") else "source.outline",
        ) from None


def _build(cfg: SliceConfig, on_progress: Any = None, on_lines: Any = None) -> Any:
    from armstone.errors import InputError
    from armstone.task.assemble import Placement, Process
    from armstone.task.band import BandError
    from armstone.task.checks import PathCrossingError

    process = Process(
        bead_width_m=cfg.bead_width_m,
        layer_height_m=cfg.layer_height_m,
        lift_m=cfg.lift_m,
        speed_mps=cfg.speed_mps,
        travel_speed_mps=cfg.travel_speed_mps or cfg.speed_mps,
        spacing_m=cfg.spacing_m,
    )
    placement = Placement(tuple(cfg.placement.xyz_m), cfg.placement.yaw_rad)
    window = (cfg.crossing_window_m or cfg.bead_width_m) if cfg.check_self_crossing else None
    src = cfg.source
    if src.kind == "parametric":
        from armstone.task.parametric import parametric_task
        from armstone.task.sanity import outline_outside

        try:
            shape = _domain_outline(src.outline)
        except ValueError as exc:
            raise InputError(str(exc), key="source.outline") from None
        half = getattr(src.pattern, "width_m", 0.0) / 2 + cfg.bead_width_m / 2
        outside = outline_outside(shape.points, half, placement.xyz_m[:2], placement.yaw_rad, _workspace(cfg))
        if outside:  # before any band is drawn: a mistyped size must not run for minutes
            raise InputError(outside, key="world_bounds")
        try:
            return parametric_task(
                cfg.name, shape, _domain_pattern(src.pattern, cfg.bead_width_m), src.layers, process,
                placement, reverse_odd_layers=src.reverse_odd_layers, crossing_window_m=window,
                on_progress=on_progress,
            )
        except PathCrossingError:
            raise
        except BandError as exc:
            raise InputError(
                f"{exc} near ({exc.xy[0]:.3f}, {exc.xy[1]:.3f}) m; round the outline's corners "
                "(pattern.corner_radius_m, pattern.min_corner_radius_m), space them further apart or narrow the "
                "band (pattern.width_m)",
                key="source.outline",
            ) from None
        except ValueError as exc:
            raise InputError(str(exc), key="source.pattern") from None
    if src.kind == "mesh":
        from armstone.task.mesh_slice import MeshPlacement
        from armstone.task.mesh_task import Contours, mesh_task

        mp = MeshPlacement(src.unit, (0.0, 0.0, 0.0), 0.0, src.drop_to_floor, src.centre_xy)
        pattern = _domain_pattern(src.pattern, cfg.bead_width_m)
        contours = Contours(src.contour_tolerance_m or cfg.bead_width_m / 4, pattern.min_corner_radius_m or 0.0)
        return mesh_task(
            cfg.name, src.file, mp, pattern, process, placement, src.max_layers, src.require_watertight,
            contours, window, _workspace(cfg), on_progress,
        )
    from armstone.task.gcode import GcodeChecks, read_gcode
    from armstone.task.gcode_task import gcode_task

    checks = GcodeChecks(src.arc_tolerance_m, src.arc_radius_tolerance_m, src.z_tolerance_m, src.truncated)
    program = read_gcode(src.file, checks=checks, on_progress=on_lines)
    return gcode_task(cfg.name, program, process, placement, src.max_layers, window, src.first_travel,
                      _workspace(cfg), on_progress)


def _workspace(cfg: SliceConfig) -> Any:
    from armstone.task.sanity import Workspace

    wb = cfg.world_bounds
    return Workspace(tuple(wb.lower_m), tuple(wb.upper_m), wb.max_z_m)


def check_task(task: Any, cfg: SliceConfig, file: str | None) -> None:
    """The task must fit the world bounds; raises :class:`InputError` saying what to change."""
    import numpy as np

    from armstone.errors import InputError
    from armstone.task.checks import outside_bounds

    wb = cfg.world_bounds
    lo = np.array([*wb.lower_m, -np.inf])
    hi = np.array([*wb.upper_m, wb.max_z_m])
    for layer in task.layers:
        if len(outside_bounds(layer.xyz_m, lo, hi)):
            blo, bhi = task.bounds_m()
            raise InputError(
                f"the task spans x {blo[0]:.2f}..{bhi[0]:.2f} m, y {blo[1]:.2f}..{bhi[1]:.2f} m, z up to "
                f"{bhi[2]:.2f} m, outside the world bounds ({wb.lower_m[0]:g}..{wb.upper_m[0]:g}, "
                f"{wb.lower_m[1]:g}..{wb.upper_m[1]:g}, z <= {wb.max_z_m:g}); move it (placement.xyz_m), "
                "scale it down or enlarge world_bounds",
                file=file,
                key="world_bounds",
            )


def task_metrics(task: Any) -> dict[str, float]:
    """Scalar metrics of a task: sizes, lengths, times, sample spacing."""
    import numpy as np

    lo, hi = task.bounds_m()
    m: dict[str, float] = {
        "layers": float(task.n_layers),
        "total_length_m": task.length_m,
        "print_time_s": task.duration_s,
        "samples": float(sum(layer.n for layer in task.layers)),
        "bbox_x_min_m": float(lo[0]), "bbox_x_max_m": float(hi[0]),
        "bbox_y_min_m": float(lo[1]), "bbox_y_max_m": float(hi[1]),
        "bbox_z_min_m": float(lo[2]), "bbox_z_max_m": float(hi[2]),
    }
    dev, chord_min, travel = 0.0, np.inf, 0.0
    for layer in task.layers:
        ds = np.diff(layer.s_m)
        dev = max(dev, float(np.abs(ds - task.spacing_m).max()))
        chord_min = min(chord_min, float(np.linalg.norm(np.diff(layer.xyz_m, axis=0), axis=1).min()))
        lt = layer.length_m - layer.extruded_length_m
        travel += lt
        k = layer.index
        m[f"layer{k}.length_m"] = layer.length_m
        m[f"layer{k}.extruded_length_m"] = layer.extruded_length_m
        m[f"layer{k}.travel_length_m"] = lt
        m[f"layer{k}.print_time_s"] = layer.duration_s
        m[f"layer{k}.samples"] = float(layer.n)
    m["spacing_max_dev_m"] = dev
    m["chord_min_m"] = chord_min
    m["travel_length_m"] = travel
    meta = task.meta
    m.update({k: float(v) for k, v in meta.get("metrics", {}).items()})
    if meta.get("source") == "gcode":
        m["gcode.moves"] = float(meta["moves"])
        m["gcode.arcs"] = float(meta["arcs"])
        m["gcode.retractions"] = float(meta["retractions"])
        m["gcode.skipped_commands"] = float(sum(meta["skipped"].values()))
        m["gcode.dropped_layers"] = float(meta["dropped_layers"])
    return m


def run(ctx: StageContext[SliceConfig]) -> dict[str, float]:
    from armstone.task.mesh_export import volume_mesh, write_mesh
    from armstone.task.volume import PrintedVolume
    from armstone.viz.task_plot import plot_task_top

    cfg = ctx.config
    src_file = getattr(cfg.source, "file", None)
    ctx.log.info("building %s from a %s source", cfg.name, cfg.source.kind)
    with _LazyBar(ctx, "layers", "layer") as tick, _LazyBar(ctx, "G-code lines", "line") as lines:
        task = build_task(cfg, tick, lines)
    for w in task.meta.get("warnings", []):
        ctx.log.warning("%s", w)
    check_task(task, cfg, src_file)
    volume = PrintedVolume.from_task(task)
    with ctx.progress.task("outputs", total=4, unit="file") as bar:
        task.save_dir(ctx.out.dir)
        volume.save_dir(ctx.out.dir)
        bar.advance()
        plot_task_top(task, ctx.out.path("top.png"), dpi=cfg.png_dpi)
        bar.advance()
        mesh = volume_mesh(volume)
        write_mesh(mesh, ctx.out.path("volume.stl"))
        bar.advance()
        write_mesh(mesh, ctx.out.path("volume.glb"))
        bar.advance()
    metrics = task_metrics(task)
    metrics["volume_faces"] = float(mesh.n_faces)
    return metrics


class _LazyBar:
    """A progress bar opened on the first ``tick(done, total)``, once the total is known."""

    def __init__(self, ctx: StageContext[SliceConfig], desc: str, unit: str) -> None:
        self.ctx, self.desc, self.unit = ctx, desc, unit
        self.cm: Any = None
        self.bar: Any = None

    def __enter__(self) -> "_LazyBar":
        return self

    def __call__(self, done: int, total: int) -> None:
        if self.bar is None:
            self.cm = self.ctx.progress.task(self.desc, total=total, unit=self.unit)
            self.bar = self.cm.__enter__()
        self.bar.update(done)

    def __exit__(self, *exc: Any) -> None:
        if self.cm is not None:
            self.cm.__exit__(*exc)


STAGE = StageDef(
    name="slice",
    version="1",
    config=SliceConfig,
    run=run,
    inputs={},
    doc=__doc__ or "",
)

