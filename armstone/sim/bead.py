"""The bead actually laid down in one layer: material follows the *true* nozzle path.

The deposited bead is what the next layer must avoid and what the evaluation compares with the
task. It is the true nozzle position (every plant error source included) at each tick where the
reference extrudes, with the arc length ``s`` of the reference at that tick, so print order
``(layer, s)`` stays comparable with the task's. :meth:`DepositedBead.volume_input` is the tuple
:meth:`armstone.task.PrintedVolume.from_beads` takes.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from armstone.io.artifact_files import LayerFile, open_npz, save_npz_deflate
from armstone.io.byte_planes import from_byte_planes, to_byte_planes
from armstone.sim.trace import SimTrace

FORMAT = "armstone.sim.bead/2"
_FORMAT_V1 = "armstone.sim.bead/1"  # plain columns, LZMA members (simulate version 13)
#: bead/2's members that hold byte planes (armstone.io.byte_planes), with their trailing shape.
_PLANES = {"t_s": (), "xyz_m": (3,), "s_m": ()}


@dataclass
class DepositedBead(LayerFile):
    """Nozzle samples of one layer.

    Attributes
    ----------
    layer : int
        Layer index, 0-based.
    t_s : ndarray, shape (n,)
        Simulation time of each sample from the layer start, s.
    xyz_m : ndarray, shape (n, 3)
        True nozzle tip position in the world, m.
    s_m : ndarray, shape (n,)
        Arc length of the reference at that time, m.
    extruding : ndarray of bool, shape (n,)
        Material flowed at that sample.
    """

    FILE = "bead.npz"
    WHAT = "the deposited bead"

    layer: int
    t_s: np.ndarray
    xyz_m: np.ndarray
    s_m: np.ndarray
    extruding: np.ndarray

    def __post_init__(self) -> None:
        self.t_s = np.asarray(self.t_s, dtype=np.float64)
        n = len(self.t_s)
        self.xyz_m = np.asarray(self.xyz_m, dtype=np.float64).reshape(n, 3)
        self.s_m = np.asarray(self.s_m, dtype=np.float64).reshape(n)
        self.extruding = np.asarray(self.extruding, dtype=bool).reshape(n)

    @classmethod
    def from_trace(cls, trace: SimTrace) -> DepositedBead:
        """The bead of a simulated layer: its true nozzle path, flagged where it extruded.

        Its ``s`` is the furthest the reference had reached (the running maximum of the trace's): a
        layer that resumed after a fault (:mod:`armstone.sim.recovery`) re-prints the overlap after
        the material beyond it, so that is its print order; without a resume it is the trace's ``s``.
        """
        return cls(trace.layer, trace.t_s.copy(), trace.ee_true[:, :3].copy(), np.maximum.accumulate(trace.s_m),
                   trace.extruding.copy())

    def extruded_xyz(self) -> np.ndarray:
        """Positions where material flowed. Shape (k, 3)."""
        return self.xyz_m[self.extruding]

    def volume_input(self) -> tuple[int, np.ndarray, np.ndarray, np.ndarray]:
        """``(layer, xyz (n, 3), s (n,), extruding (n,))`` for ``PrintedVolume.from_beads``."""
        return self.layer, self.xyz_m, self.s_m, self.extruding

    def save(self, path: str | Path) -> Path:
        """Write ``bead.npz``: the float columns as byte planes (:mod:`armstone.io.byte_planes`),
        deflated at level 1 (a bowtie layer's bead 1.92 MB in 0.06 s of CPU, against 2.12 MB in
        3.9 s as LZMA of the plain columns, the format before); ``extruding`` plain."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        arrays = {"format": np.asarray(FORMAT), "layer": np.asarray(self.layer, dtype=np.int64)}
        arrays |= {f"{name}.planes": to_byte_planes(getattr(self, name)) for name in _PLANES}
        arrays["extruding"] = self.extruding
        with path.open("wb") as f:
            save_npz_deflate(f, arrays, level=1)
        return path

    @classmethod
    def load(cls, path: str | Path) -> DepositedBead:
        """Read a file written by :meth:`save` (or by simulate version 13's, ``bead/1``)."""
        with open_npz(Path(path), cls.WHAT) as d:
            fmt = str(d["format"]) if "format" in d.files else None
            if fmt == _FORMAT_V1:
                return cls(int(d["layer"]), d["t_s"], d["xyz_m"], d["s_m"], d["extruding"])
            if fmt != FORMAT:
                raise ValueError(f"{path}: expected format {FORMAT!r}, got {fmt!r}")
            cols = {name: from_byte_planes(d[f"{name}.planes"], np.float64, tail) for name, tail in _PLANES.items()}
            return cls(int(d["layer"]), cols["t_s"], cols["xyz_m"], cols["s_m"], d["extruding"])
