"""A :class:`PrintTask` from a parsed G-code program: units, placement, lift, timing.

The first layer starts where printing starts: the travel before the first extrusion (from the
machine's home after ``G28``, or from the end of a purge line) is dropped, or kept and flagged.
Every layer is checked against the workspace before it is resampled, naming the G-code line of
the first point outside.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from armstone.errors import InputError
from armstone.task.assemble import Placement, Process, assemble_task, make_layer
from armstone.task.gcode import GcodeLayer, GcodeProgram
from armstone.task.layer import ORDER_STRIDE
from armstone.task.print_task import PrintTask
from armstone.task.sanity import Workspace


def _lead_in(gl: GcodeLayer) -> int:
    """Index of the point where the layer's first extruding move starts."""
    return int(np.argmax(gl.extruding))


def _drop_lead_in(gl: GcodeLayer) -> tuple[GcodeLayer, float]:
    """The layer without the moves before its first extrusion, and their length (metres)."""
    i0 = _lead_in(gl)
    if i0 == 0:
        return gl, 0.0
    length = float(np.linalg.norm(np.diff(gl.points_m[: i0 + 1], axis=0), axis=1).sum())
    lines = gl.lines[i0:] if len(gl.lines) else gl.lines
    return GcodeLayer(gl.points_m[i0:], gl.extruding[i0:], gl.feature[i0:], gl.z_m, gl.height_m, gl.first_line, lines), length


def _check_inside(gl: GcodeLayer, xyz_world: np.ndarray, ws: Workspace, file: str) -> None:
    lo = np.array([*ws.lower_m, -np.inf])
    hi = np.array([*ws.upper_m, ws.max_z_m])
    bad = np.flatnonzero(np.any((xyz_world < lo) | (xyz_world > hi), axis=1))
    if not len(bad):
        return
    i = int(bad[0])
    line = int(gl.lines[i]) if len(gl.lines) > i else gl.first_line
    x, y, z = xyz_world[i]
    raise InputError(
        f"the path reaches ({x:.3f}, {y:.3f}, {z:.3f}) m in the world here, outside the world bounds "
        f"({ws.lower_m[0]:g}..{ws.upper_m[0]:g}, {ws.lower_m[1]:g}..{ws.upper_m[1]:g}, z <= {ws.max_z_m:g}); "
        "move the bed origin (placement.xyz_m) or enlarge world_bounds",
        file=file, line=line,
    )


def gcode_task(
    name: str,
    program: GcodeProgram,
    process: Process,
    placement: Placement = Placement(),
    max_layers: int | None = None,
    crossing_window_m: float | None = None,
    first_travel: str = "drop",
    workspace: Workspace | None = None,
    on_progress: Callable[[int, int], None] | None = None,
) -> PrintTask:
    """Turn each G-code layer into a resampled, timed :class:`Layer`.

    The nozzle path is the file's path raised by ``process.lift_m`` (the file's Z is the top of
    the layer it prints); travel moves are kept and flagged; the slicer's feature types become
    :attr:`PrintTask.feature_names`. Layer thickness comes from ``;HEIGHT:`` when given, else
    from the step between layer heights (the first layer: its height above the bed).

    Parameters
    ----------
    name : str
    program : GcodeProgram
    process : Process
        ``layer_height_m`` is the task's nominal value; per-layer thickness comes from the file.
    placement : Placement
        Where the slicer's bed origin stands in the world.
    max_layers : int, optional
        Keep only the first layers.
    crossing_window_m : float, optional
        Refuse a layer whose extruding moves cross each other (``PathCrossingError``).
    first_travel : str
        ``"drop"``: the first layer starts at its first extrusion; ``"keep"``: the travel before
        it stays (and is warned about).
    workspace : Workspace, optional
        Refuse a layer that leaves it, naming the line, before resampling.
    on_progress : callable, optional
        ``on_progress(done, total)`` after each layer.
    """
    glayers = program.layers[:max_layers] if max_layers else program.layers
    warnings = [f"{program.file}:{line}: {msg}" if line else f"{program.file}: {msg}" for line, msg in program.warnings]
    lead = float(np.linalg.norm(np.diff(glayers[0].points_m[: _lead_in(glayers[0]) + 1], axis=0), axis=1).sum())
    dropped_m = 0.0
    if first_travel == "drop":
        first, dropped_m = _drop_lead_in(glayers[0])
        glayers = [first, *glayers[1:]]
    elif lead > 0:
        warnings.append(
            f"{program.file}:{glayers[0].first_line}: layer 0 opens with {lead:.3f} m of travel before its first "
            f"extrusion, from {np.round(glayers[0].points_m[0] * 1e3, 1).tolist()} mm on the bed (the machine's home "
            "after G28, or a purge line); the robot drives it (source.first_travel: drop leaves it out)"
        )
    layers = []
    prev_z = 0.0
    if on_progress is not None:
        on_progress(0, len(glayers))
    for k, gl in enumerate(glayers):
        height = gl.height_m if gl.height_m is not None else gl.z_m - prev_z
        if height <= 0:
            height = process.layer_height_m
        prev_z = gl.z_m
        xyz = gl.points_m + np.array([0.0, 0.0, process.lift_m])
        if workspace is not None:
            _check_inside(gl, placement.apply(xyz), workspace, program.file)
        length = float(np.linalg.norm(np.diff(xyz, axis=0), axis=1).sum())
        if length >= ORDER_STRIDE:
            raise InputError(
                f"layer {k} is {length:.0f} m long; a layer must be shorter than {ORDER_STRIDE:g} m: print fewer "
                "layers (source.max_layers) or split the part",
                file=program.file, line=gl.first_line,
            )
        layers.append(
            make_layer(
                k, xyz, gl.extruding, process, placement, z_top_m=gl.z_m, height_m=height,
                feature_seg=gl.feature, crossing_window_m=crossing_window_m,
            )
        )
        if on_progress is not None:
            on_progress(k + 1, len(glayers))
    meta = {
        "source": "gcode",
        "dialect": program.dialect,
        "moves": program.moves,
        "arcs": program.arcs,
        "retractions": program.retractions,
        "skipped": dict(sorted(program.skipped.items())),
        "dropped_layers": program.dropped_layers,
        "first_lines": [gl.first_line for gl in glayers],
        "warnings": warnings,
        "metrics": {
            "gcode.warnings": float(len(warnings)),
            "gcode.arcs_off_radius": float(program.arcs_off_radius),
            "gcode.first_travel_m": lead,
            "gcode.first_travel_dropped_m": dropped_m,
            "gcode.truncated_layers_dropped": float(program.truncated_dropped),
        },
    }
    return assemble_task(name, layers, process, meta, feature_names=program.feature_names)
