"""Checks that run before any heavy work: does the part, in the unit it is given in, fit at all?

A millimetre file read as metres is a part a kilometre wide: slicing it would run for hours. A
metre file read as millimetres is a crumb no bead can print. Both are told in well under a second
from the mesh's bounding box, with the unit that would make sense.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from armstone.errors import InputError

#: Metres per mesh unit.
UNITS = {"m": 1.0, "cm": 1e-2, "mm": 1e-3, "in": 25.4e-3}


@dataclass(frozen=True)
class Workspace:
    """Where a task may stand.

    Attributes
    ----------
    lower_m, upper_m : (2,)
        Corners of the floor rectangle in the world, metres.
    max_z_m : float
        Highest nozzle position the robot reaches, metres.
    """

    lower_m: tuple[float, float] = (-5.0, -5.0)
    upper_m: tuple[float, float] = (5.0, 5.0)
    max_z_m: float = 2.0

    @property
    def size_m(self) -> np.ndarray:
        return np.asarray(self.upper_m, dtype=float) - np.asarray(self.lower_m, dtype=float)


def fmt_length(x_m: float) -> str:
    """A length with a unit that reads well: ``1500 m``, ``1.50 m``, ``36 mm``, ``0.4 mm``."""
    a = abs(x_m)
    if a >= 10.0:
        return f"{x_m:.0f} m"
    if a >= 1.0:
        return f"{x_m:.2f} m"
    if a >= 1e-3:
        return f"{x_m * 1e3:.3g} mm"
    return f"{x_m * 1e3:.2g} mm"


def size_text(extent_m: np.ndarray) -> str:
    return " x ".join(fmt_length(float(v)) for v in extent_m)


@dataclass(frozen=True)
class PartLimits:
    """What a part's size must be for a task to make sense.

    Attributes
    ----------
    workspace : Workspace
    min_width_m : float
        The part's larger floor extent must reach this (two beads: less prints nothing), metres.
    min_height_m : float
        Its height must reach this (half a layer: less gives no layer), metres.
    lift_m : float
        Nozzle path above the top layer, metres (counts towards the highest nozzle position).
    """

    workspace: Workspace
    min_width_m: float
    min_height_m: float
    lift_m: float = 0.0

    def problem(self, extent_m: np.ndarray) -> str | None:
        """Why a part of this extent (x, y, z) cannot be printed at all, or None."""
        ws = self.workspace
        if extent_m[0] > ws.size_m[0] or extent_m[1] > ws.size_m[1] or extent_m[2] + self.lift_m > ws.max_z_m:
            return (
                f"larger than the world ({size_text(ws.size_m)} of floor, nozzle up to "
                f"{fmt_length(ws.max_z_m)})"
            )
        if max(extent_m[0], extent_m[1]) < self.min_width_m or extent_m[2] < self.min_height_m:
            return (
                f"too small to print (it must be at least {fmt_length(self.min_width_m)} across and "
                f"{fmt_length(self.min_height_m)} tall)"
            )
        return None


def check_part_size(extent_units: np.ndarray, unit: str, limits: PartLimits, file: str) -> None:
    """Refuse a part whose size in ``unit`` cannot be printed, suggesting the unit that can.

    Parameters
    ----------
    extent_units : ndarray, shape (3,)
        Bounding-box size in the file's own numbers (x and y after the placement's yaw).
    unit : str
        The unit the task gives (a key of :data:`UNITS`).
    limits : PartLimits
    file : str
        Named in the message.

    Raises
    ------
    InputError
        Key ``source.unit``, e.g. "the part is 1500 m x 800 m x 36 m in unit: m, larger than
        the world (...); did you mean unit: mm (1.50 m x 0.80 m x 36 mm)?"
    """
    ext = np.asarray(extent_units, dtype=float)
    if not np.all(np.isfinite(ext)):
        raise InputError("the mesh has coordinates that are not finite numbers (nan or inf); repair it", file=file)
    extent_m = ext * UNITS[unit]
    why = limits.problem(extent_m)
    if why is None:
        return
    fits = [u for u in UNITS if u != unit and limits.problem(ext * UNITS[u]) is None]
    # the likeliest unit makes the part closest to a metre, the scale this robot prints at
    fits.sort(key=lambda u: abs(math.log10(max(float(ext[:2].max()) * UNITS[u], 1e-12))))
    msg = f"the part is {size_text(extent_m)} in unit: {unit}, {why}"
    if fits:
        msg += f"; did you mean unit: {fits[0]} ({size_text(ext * UNITS[fits[0]])})?"
        msg += "".join(f" unit: {u} would give {size_text(ext * UNITS[u])}." for u in fits[1:])
    else:
        msg += "; no unit makes it fit: scale the mesh, or change world_bounds"
    raise InputError(msg, file=file, key="source.unit")


def outline_outside(points_m: np.ndarray, margin_m: float, world_xy_m: tuple[float, float], yaw_rad: float,
                    ws: Workspace) -> str | None:
    """Why an outline (task frame, (k, 2)) widened by ``margin_m`` cannot stand in the workspace
    after the task's placement (``world_xy_m``, ``yaw_rad``), or None. Cheap: run before any band."""
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    pts = np.asarray(points_m, dtype=float) @ np.array([[c, s], [-s, c]]) + np.asarray(world_xy_m, dtype=float)
    lo, hi = pts.min(axis=0) - margin_m, pts.max(axis=0) + margin_m
    low, up = np.asarray(ws.lower_m), np.asarray(ws.upper_m)
    if np.all(lo >= low) and np.all(hi <= up):
        return None
    return (
        f"the outline spans x {lo[0]:.4g}..{hi[0]:.4g} m, y {lo[1]:.4g}..{hi[1]:.4g} m in the world, outside the "
        f"world bounds ({low[0]:g}..{up[0]:g}, {low[1]:g}..{up[1]:g}); shrink it, move it (placement.xyz_m) or "
        "enlarge world_bounds"
    )
