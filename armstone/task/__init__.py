"""armstone.task: print tasks (the nozzle reference per layer) and the printed-volume model.

Public API (stable names; see each module for details):

- :class:`Layer`, :class:`PrintTask` (``task.npz``), :data:`ORDER_STRIDE`, :func:`order`
- :class:`PrintedVolume` (``volume.npz``), :class:`Bead`, :class:`FootprintMap`
- builders: :func:`bowtie_task`, :func:`sine_task`, :func:`parametric_task`,
  :func:`armstone.task.gcode_task.gcode_task` (with :func:`armstone.task.gcode.read_gcode`),
  :func:`armstone.task.mesh_task.mesh_task`
- :class:`armstone.task.mesh_export.TriMesh` from :func:`armstone.task.mesh_export.volume_mesh`

Only numpy is imported here; scipy, shapely, trimesh and manifold3d load inside the functions
that need them.
"""

from armstone.task.footprint import FootprintMap
from armstone.task.layer import NOZZLE_DOWN_WXYZ, ORDER_STRIDE, Layer, order, split_order
from armstone.task.parametric import bowtie_task, parametric_task, sine_task
from armstone.task.print_task import PrintTask
from armstone.task.volume import Bead, PrintedVolume

__all__ = [
    "NOZZLE_DOWN_WXYZ",
    "ORDER_STRIDE",
    "Bead",
    "FootprintMap",
    "Layer",
    "PrintTask",
    "PrintedVolume",
    "bowtie_task",
    "order",
    "parametric_task",
    "sine_task",
    "split_order",
]
