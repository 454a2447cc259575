"""A :class:`PrintTask` from a parsed G-code program: units, placement, lift, timing."""

from __future__ import annotations

import numpy as np

from armstone.task.assemble import Placement, Process, assemble_task, make_layer
from armstone.task.gcode import GcodeProgram
from armstone.task.print_task import PrintTask


def gcode_task(
    name: str,
    program: GcodeProgram,
    process: Process,
    placement: Placement = Placement(),
    max_layers: int | None = None,
    crossing_window_m: float | None = None,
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
    """
    glayers = program.layers[:max_layers] if max_layers else program.layers
    layers = []
    prev_z = 0.0
    for k, gl in enumerate(glayers):
        height = gl.height_m if gl.height_m is not None else gl.z_m - prev_z
        if height <= 0:
            height = process.layer_height_m
        prev_z = gl.z_m
        xyz = gl.points_m + np.array([0.0, 0.0, process.lift_m])
        layers.append(
            make_layer(
                k, xyz, gl.extruding, process, placement, z_top_m=gl.z_m, height_m=height,
                feature_seg=gl.feature, crossing_window_m=crossing_window_m,
            )
        )
    meta = {
        "source": "gcode",
        "dialect": program.dialect,
        "moves": program.moves,
        "arcs": program.arcs,
        "retractions": program.retractions,
        "skipped": dict(sorted(program.skipped.items())),
        "dropped_layers": program.dropped_layers,
        "first_lines": [gl.first_line for gl in glayers],
    }
    return assemble_task(name, layers, process, meta, feature_names=program.feature_names)
