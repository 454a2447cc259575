"""The printed structure as the MPC sees it: a height map of the layers up to the one being printed.

Layers run at once on the engine's workers, so a layer's controller cannot wait for the beads its
neighbours actually lay: it sees the printed-volume model of the task (:meth:`PrintedVolume.from_task`),
the layers below and its own, whole (its own is conservative: ahead of the nozzle it is not there
yet, but the nozzle rides above it anyway). Each cell within ``half width + pad`` of a bead's path
holds that bead's top; the rest the floor (0). The map has a border of floor cells around it.
"""

from __future__ import annotations

import numpy as np

from armstone.control.print_clearance import PrintHeightMap
from armstone.sim.print_clearance import bead_cells
from armstone.task.volume import PrintedVolume

#: Floor cells around the material (chosen here: the bilinear ramp and the nozzle's drift off the map).
BORDER_CELLS = 4


def print_height_map(task, layer: int, cell_m: float, pad_m: float | None = None) -> PrintHeightMap:
    """The height map of ``task``'s layers ``0 .. layer`` as planned.

    Parameters
    ----------
    task : armstone.task.PrintTask
    layer : int
        0-based; its own bead is included.
    cell_m : float
        Cell size, m.
    pad_m : float, optional
        Cells this far beyond a bead's edge hold its top too (default: one cell, so the bilinear
        ramp starts outside the bead).
    """
    pad = cell_m if pad_m is None else float(pad_m)
    full = PrintedVolume.from_task(task)
    vol = PrintedVolume([b for b in full.beads if b.layer <= layer], full.width_m)
    cells = bead_cells(vol, spacing_m=0.5 * cell_m)
    reach = 0.5 * vol.width_m + pad
    if len(cells) == 0:
        return PrintHeightMap(np.zeros(2), cell_m, np.zeros((2, 2)))
    pts = np.concatenate([cells.xy, cells.xy_end])
    top = np.concatenate([cells.z_top, cells.z_top])
    lo = pts.min(axis=0) - reach - BORDER_CELLS * cell_m
    hi = pts.max(axis=0) + reach + BORDER_CELLS * cell_m
    shape = tuple(int(v) + 1 for v in np.ceil((hi - lo) / cell_m))
    H = np.zeros(shape)
    k = int(np.ceil(reach / cell_m)) + 1
    di, dj = np.meshgrid(np.arange(-k, k + 1), np.arange(-k, k + 1), indexing="ij")
    di, dj = di.ravel(), dj.ravel()
    idx = np.rint((pts - lo) / cell_m).astype(np.int64)
    for a, b in zip(di, dj):
        i, j = idx[:, 0] + a, idx[:, 1] + b
        centre = lo + np.column_stack([i, j]) * cell_m
        near = np.linalg.norm(centre - pts, axis=1) <= reach
        np.maximum.at(H, (i[near], j[near]), top[near])
    return PrintHeightMap(lo, cell_m, H)
