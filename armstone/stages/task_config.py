"""The print task description: the config of the ``slice`` stage (a task YAML file sets these keys).

A task is a ``source`` (parametric outline, mesh or G-code, chosen by ``kind:``) plus process
parameters. Outlines and patterns are themselves ``kind:``-tagged, so a new shape is a YAML file::

    name: bowtie
    source:
      kind: parametric
      layers: 5
      outline: {kind: bowtie, size_m: [1.94, 0.94], waist_height_m: 0.10, knot_size_m: [0.20, 0.918]}
      pattern: {kind: cross_hatch, width_m: 6 cm, pitch_m: 1 cm, tilt_rad: 15 deg}
"""

from typing import Annotated, Literal, Union

from pydantic import BaseModel, ConfigDict, Field, model_validator

from armstone.pipeline.files import InputFile
from armstone.pipeline.units import Metres, MetresPerSecond, Radians

XY = tuple[Metres, Metres]


OptionalMetres = Metres | None
OptionalMetresPerSecond = MetresPerSecond | None


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


# ------------------------------------------------------------------------------------ outlines
class _Placed(_Model):
    offset_m: XY = Field((0.0, 0.0), description="translation of this outline, metres (after yaw_rad)")
    yaw_rad: Radians = Field(0.0, description="rotation of this outline about the task origin, radians")


class PolylineOutline(_Placed):
    """Straight segments through points."""

    kind: Literal["polyline"]
    points_m: list[XY] = Field(min_length=2, description="vertices (x, y), metres")
    closed: bool = Field(False, description="join the last point back to the first")

    @model_validator(mode="after")
    def _enough(self) -> "PolylineOutline":
        if self.closed and len(self.points_m) < 3:
            raise ValueError("a closed polyline needs at least 3 points")
        return self


class ArcOutline(_Placed):
    """A circular arc (a full circle when |sweep| is 360 deg)."""

    kind: Literal["arc"]
    centre_m: XY = Field((0.0, 0.0), description="centre (x, y), metres")
    radius_m: Metres = Field(gt=0, description="radius, metres")
    start_rad: Radians = Field(0.0, description="angle of the first point from +x, radians")
    sweep_rad: Radians = Field(description="signed sweep, counter-clockwise positive, radians")

    @model_validator(mode="after")
    def _sweep(self) -> "ArcOutline":
        if self.sweep_rad == 0 or abs(self.sweep_rad) > 6.283185307179587:
            raise ValueError("sweep_rad must be non-zero and at most a full turn")
        return self


class SineOutline(_Placed):
    """``y = A sin(2 pi periods (x + L/2) / L + phase)`` from x = -L/2 to L/2."""

    kind: Literal["sine"]
    length_m: Metres = Field(gt=0, description="extent along x, metres")
    amplitude_m: Metres = Field(ge=0, description="peak deviation from the x axis, metres")
    periods: float = Field(gt=0, description="number of periods over the length")
    phase_rad: Radians = Field(0.0, description="phase at the left end, radians")


class BowtieOutline(_Placed):
    """Two wings tapering from the ends to a waist, optionally joined by a central knot."""

    kind: Literal["bowtie"]
    size_m: XY = Field(description="overall extent (X, Y) of the outline (the band's centreline), metres")
    waist_height_m: Metres = Field(gt=0, description="height of the wings where they meet the knot, metres")
    knot_size_m: XY = Field((0.0, 0.0), description="(width, height) of the central knot, metres; width 0: no knot")

    @model_validator(mode="after")
    def _shape(self) -> "BowtieOutline":
        x, y = self.size_m
        k, h = self.knot_size_m
        if not (0 < self.waist_height_m < y and x > 0):
            raise ValueError("need 0 < waist_height_m < size_m[1] and size_m[0] > 0")
        if k < 0 or k >= x or (k > 0 and not (self.waist_height_m <= h <= y)):
            raise ValueError("the knot must be narrower than the bowtie and between the waist and the full height tall")
        return self


Segment = Annotated[Union[PolylineOutline, ArcOutline, SineOutline], Field(discriminator="kind")]


class ComposeOutline(_Placed):
    """Open outlines chained end to start (each must begin where the previous one ends)."""

    kind: Literal["compose"]
    parts: list[Segment] = Field(min_length=1, description="open outlines, in order")
    closed: bool = Field(False, description="the last part ends where the first begins")
    tolerance_m: Metres = Field(1e-3, gt=0, description="largest gap allowed between parts, metres (chosen here: 1 mm)")


Outline = Annotated[
    Union[PolylineOutline, ArcOutline, SineOutline, BowtieOutline, ComposeOutline], Field(discriminator="kind")
]


# ------------------------------------------------------------------------------------ patterns
class _Band(_Model):
    width_m: Metres = Field(0.06, gt=0, description="band width between the outermost bead centrelines, metres (paper Sec. VI-A: 6 cm)")
    corner_radius_m: OptionalMetres = Field(
        None,
        ge=0,
        description="radius sharp outline corners are rounded to, metres; default half the band plus half a bead "
        "(chosen here: the smallest radius at which the band's inner edge keeps a bead-wide turn instead of folding)",
    )
    min_corner_radius_m: OptionalMetres = Field(
        None,
        ge=0,
        description="where two corners are too close for corner_radius_m, each gets the largest radius that fits, "
        "down to this, metres; default half the band plus a quarter bead (chosen here: the band's inner edge still "
        "turns on a quarter-bead radius; below half the band it folds). In a mesh slice, a convex feature without "
        "room for it is left out where the band cannot reach, and counted (metric band.trimmed_features)",
    )


class CrossHatch(_Band):
    """The paper's step-like cross-hatching (Fig. 7): tilted lines across the band joined along its edges."""

    kind: Literal["cross_hatch"]
    pitch_m: Metres = Field(0.01, gt=0, description="distance between neighbouring lines, square to them, metres (paper Fig. 7: 1 cm)")
    tilt_rad: Radians = Field(
        0.2617993877991494,
        ge=-1.3,
        le=1.3,
        description="line angle from the band's normal, radians (paper Sec. VI-A gives none; chosen here: 15 deg)",
    )
    alternate: bool = Field(True, description="odd layers tilt the other way (paper Sec. VI-A)")


class ZigZag(_Band):
    """A triangle wave across the band."""

    kind: Literal["zig_zag"]
    pitch_m: Metres = Field(
        0.01, gt=0, description="distance along the band between apexes on opposite edges, metres (chosen here: the paper's 1 cm line pitch)"
    )
    alternate: bool = Field(True, description="odd layers mirror the wave")


class Contour(_Band):
    """Passes parallel to the outline."""

    kind: Literal["contour"]
    passes: int = Field(1, ge=1, description="number of passes spread over the band's width (default 1: the outline itself)")


class AreaFill(_Model):
    """Perimeters along the area's edge, then a zig-zag raster over the rest: for solid slices (a slab, a
    floor tile). A parametric outline must be closed and is the area's edge."""

    kind: Literal["area_fill"]
    pitch_m: OptionalMetres = Field(
        None, gt=0, description="distance between neighbouring bead centrelines, metres; default the bead width "
        "(chosen here: beads side by side, neither gaps nor overlap)"
    )
    angle_rad: Radians = Field(
        0.7853981633974483, description="raster direction from the x axis on even layers, radians (chosen here: "
        "45 deg, desktop slicers' default fill angle)"
    )
    alternate: bool = Field(True, description="odd layers turn the raster by 90 deg (chosen here: crossed layers bond, as slicers do)")
    perimeters: int = Field(
        1, ge=0, le=50, description="loops along the edge before the raster (chosen here: one gives the edge a clean line)"
    )


Pattern = Annotated[Union[CrossHatch, ZigZag, Contour, AreaFill], Field(discriminator="kind")]


# ------------------------------------------------------------------------------------ sources
class ParametricSource(_Model):
    """A band of infill following an outline, stacked layer on layer."""

    kind: Literal["parametric"]
    outline: Outline
    pattern: Pattern
    layers: int = Field(ge=1, le=1000, description="number of layers")
    reverse_odd_layers: bool = Field(False, description="odd layers run the path backwards (out and back)")


class MeshSource(_Model):
    """A solid sliced at the layer heights; each slice's contours become bands."""

    kind: Literal["mesh"]
    file: InputFile = Field(description="STL, OBJ or PLY file, relative to the YAML file that names it")
    unit: Literal["m", "cm", "mm", "in"] = Field("mm", description="unit of the mesh's coordinates (slicers' default: mm)")
    drop_to_floor: bool = Field(True, description="rest the mesh's lowest point on the placement's z (default: print from the floor)")
    centre_xy: bool = Field(False, description="centre the mesh's bounding box on the placement's x, y")
    pattern: Pattern
    max_layers: int | None = Field(None, ge=1, description="slice only the lowest layers")
    require_watertight: bool = Field(True, description="refuse meshes with open edges")
    contour_tolerance_m: OptionalMetres = Field(
        None, gt=0, description="how far cleaning may move a slice contour (it merges near-collinear and very short "
        "segments; the distance reached is metric contour.displacement_max_m), metres; default a quarter bead "
        "(chosen here: 1.5 mm for a 6 mm bead merges a decimated mesh's short segments and stays small beside the bead)"
    )


class GcodeSource(_Model):
    """Extrusion paths from slicer G-code (PrusaSlicer or Cura)."""

    kind: Literal["gcode"]
    file: InputFile = Field(description="G-code file, relative to the YAML file that names it")
    max_layers: int | None = Field(None, ge=1, description="import only the first layers")
    arc_tolerance_m: Metres = Field(1e-5, gt=0, description="chord error allowed when G2/G3 arcs become lines, metres (chosen here: 0.01 mm)")
    arc_radius_tolerance_m: Metres = Field(
        5e-5, gt=0, description="an arc whose start and end radii differ by more than this is warned about and drawn as "
        "a spiral between them, metres (chosen here: 0.05 mm, 25 times the 0.002 mm by which rounding start, end and "
        "centre to slicers' 3 decimals of a millimetre can make them disagree)"
    )
    z_tolerance_m: Metres = Field(
        1e-4, ge=0, description="a move below the floor (z = 0) or, once printing has started, below the first layer by "
        "more than this is refused, metres (chosen here: 0.1 mm, well under any layer; slicers write Z to 1 um)"
    )
    truncated: Literal["refuse", "warn"] = Field(
        "refuse", description="a file cut short (last line without a newline and no end block, fewer layers than the "
        "header declares, or a last layer under half the one below and no end block): refuse it, or warn and leave out "
        "its partial last layer (chosen here: refuse; a cut file is rarely what was meant)"
    )
    first_travel: Literal["drop", "keep"] = Field(
        "drop", description="the travel before the first extrusion (from the machine's home after G28, or a purge line): "
        "drop it so the first layer starts where printing starts, or keep it and warn (chosen here: drop; the robot has "
        "no machine home)"
    )


Source = Annotated[Union[ParametricSource, MeshSource, GcodeSource], Field(discriminator="kind")]


class PlacementConfig(_Model):
    """Where the task frame (or a mesh's or G-code bed's origin) stands in the world."""

    xyz_m: tuple[Metres, Metres, Metres] = Field((0.0, 0.0, 0.0), description="translation, metres")
    yaw_rad: Radians = Field(0.0, description="rotation about world z, radians (the nozzle yaw turns with it)")


class WorldBounds(_Model):
    """The floor area the task must fit in."""

    lower_m: XY = Field((-5.0, -5.0), description="(x, y) of the lower corner, metres (chosen here: a 10 m x 10 m hall)")
    upper_m: XY = Field((5.0, 5.0), description="(x, y) of the upper corner, metres")
    max_z_m: Metres = Field(2.0, gt=0, description="highest nozzle position, metres (chosen here)")

    @model_validator(mode="after")
    def _order(self) -> "WorldBounds":
        if not (self.lower_m[0] < self.upper_m[0] and self.lower_m[1] < self.upper_m[1]):
            raise ValueError("lower_m must be below upper_m on both axes")
        return self
