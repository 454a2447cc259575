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

from armstone.io.artifact_files import LayerFile, open_npz, save_npz_lzma
from armstone.sim.trace import SimTrace

FORMAT = "armstone.sim.bead/1"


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
        """Write ``bead.npz`` with LZMA members, the positions column by column
        (:func:`armstone.io.artifact_files.save_npz_lzma`; a bowtie layer's 3.55 MB deflated become 2.11 MB,
        for 3.5 s of CPU; deflated at level 1 column by column 3.31 MB in 0.13 s, benchmarks/bench_trace_io.py)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        with path.open("wb") as f:
            save_npz_lzma(f, {"format": np.asarray(FORMAT), "layer": np.asarray(self.layer, dtype=np.int64),
                              "t_s": self.t_s, "xyz_m": self.xyz_m, "s_m": self.s_m, "extruding": self.extruding})
        return path

    @classmethod
    def load(cls, path: str | Path) -> DepositedBead:
        """Read a file written by :meth:`save`."""
        with open_npz(Path(path), cls.WHAT) as d:
            fmt = str(d["format"]) if "format" in d.files else None
            if fmt != FORMAT:
                raise ValueError(f"{path}: expected format {FORMAT!r}, got {fmt!r}")
            return cls(int(d["layer"]), d["t_s"], d["xyz_m"], d["s_m"], d["extruding"])
