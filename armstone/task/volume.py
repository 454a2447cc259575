"""What has been deposited, in print order: the printed-volume model; owns ``volume.npz``.

A :class:`PrintedVolume` is the list of beads laid so far, each a nozzle path with its print order
and extruding flags, a bead width and a layer thickness. From it come the planner's fast
collision query (:meth:`armstone.task.footprint.FootprintMap.build`) and meshes for the simulator
and for viewing (:func:`armstone.task.mesh_export.volume_mesh`); those modules import this one, never
the other way round.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from armstone.io.artifact_files import FolderFile, open_npz
from armstone.task.layer import ORDER_STRIDE

if TYPE_CHECKING:
    from armstone.task.print_task import PrintTask

FORMAT_VERSION = 1


@dataclass
class Bead:
    """The material one layer laid along its nozzle path.

    Attributes
    ----------
    layer : int
        0-based layer.
    xyz_m : ndarray, shape (n, 3)
        Nozzle path (the bead's centreline seen from above), world, metres.
    s_m : ndarray, shape (n,)
        Arc length from the layer's start, metres (non-decreasing).
    extruding : ndarray of bool, shape (n,)
        Material is laid from sample ``i`` to ``i + 1`` (same convention as :class:`Layer`).
    z_bottom_m : float
        Height of the bead's underside, metres.
    height_m : float
        Bead thickness, metres.
    """

    layer: int
    xyz_m: np.ndarray
    s_m: np.ndarray
    extruding: np.ndarray
    z_bottom_m: float
    height_m: float

    def __post_init__(self) -> None:
        self.xyz_m = np.asarray(self.xyz_m, dtype=float).reshape(-1, 3)
        self.s_m = np.asarray(self.s_m, dtype=float)
        self.extruding = np.asarray(self.extruding, dtype=bool)
        n = len(self.xyz_m)
        if self.s_m.shape != (n,) or self.extruding.shape != (n,):
            raise ValueError(f"bead of layer {self.layer}: xyz (n, 3), s (n,) and extruding (n,) must agree")
        if n and np.any(np.diff(self.s_m) < 0):
            raise ValueError(f"bead of layer {self.layer}: s_m must be non-decreasing")

    @property
    def order(self) -> np.ndarray:
        """Print order of each sample, shape (n,)."""
        return self.layer * ORDER_STRIDE + self.s_m


@dataclass(frozen=True)
class Segments:
    """Extruding stretches as 2-D segments, flattened over beads.

    Attributes
    ----------
    p0, p1 : ndarray, shape (k, 2)
        Segment ends in the plane, metres.
    order0, order1 : ndarray, shape (k,)
        Print order at each end (``order0 <= order1``).
    layer : ndarray of int, shape (k,)
    """

    p0: np.ndarray
    p1: np.ndarray
    order0: np.ndarray
    order1: np.ndarray
    layer: np.ndarray

    def __len__(self) -> int:
        return len(self.order0)


class PrintedVolume(FolderFile):
    """Beads in print order.

    Parameters
    ----------
    beads : sequence of Bead
    width_m : float
        Bead width, metres (the footprint of material is the path dilated by ``width_m / 2``).
    """

    FILE = "volume.npz"
    WHAT = "the printed volume"

    def __init__(self, beads: Sequence[Bead], width_m: float) -> None:
        if width_m <= 0:
            raise ValueError(f"bead width must be positive, got {width_m}")
        self.beads = list(beads)
        self.width_m = float(width_m)

    # ---------------------------------------------------------------- constructors
    @classmethod
    def from_task(cls, task: PrintTask) -> PrintedVolume:
        """The volume the task's reference path lays, layer by layer."""
        beads = [
            Bead(
                layer=layer.index,
                xyz_m=layer.xyz_m,
                s_m=layer.s_m,
                extruding=layer.extruding,
                z_bottom_m=layer.z_top_m - layer.height_m,
                height_m=layer.height_m,
            )
            for layer in task.layers
        ]
        return cls(beads, task.bead_width_m)

    @classmethod
    def from_beads(
        cls,
        beads: Iterable[tuple[int, np.ndarray, np.ndarray, np.ndarray]],
        width_m: float,
        layer_height_m: float,
    ) -> PrintedVolume:
        """The volume a simulator actually laid.

        Parameters
        ----------
        beads : iterable of (layer, xyz (n, 3), s (n,), extruding (n,))
            The true nozzle path of each layer (or part of one) with the print order's arc
            length ``s`` of the reference it was tracking and the extruding flags.
        width_m : float
            Bead width, metres.
        layer_height_m : float
            Bead thickness; layer ``k`` sits on ``z = k * layer_height_m``.
        """
        out = [
            Bead(int(layer), xyz, s, ext, z_bottom_m=int(layer) * layer_height_m, height_m=layer_height_m)
            for layer, xyz, s, ext in beads
        ]
        return cls(out, width_m)

    # ---------------------------------------------------------------- queries
    def segments(self, upto_order: float | None = None) -> Segments:
        """Every extruding stretch laid before ``upto_order`` (all when None), cut at that order."""
        p0, p1, o0, o1, lay = [], [], [], [], []
        for bead in self.beads:
            if len(bead.s_m) < 2:
                continue
            o = bead.order
            keep = bead.extruding[:-1].copy()
            a, b = bead.xyz_m[:-1, :2], bead.xyz_m[1:, :2]
            oa, ob = o[:-1], o[1:]
            if upto_order is not None:
                keep &= oa < upto_order
                cut = keep & (ob > upto_order)
                if np.any(cut):
                    f = ((upto_order - oa[cut]) / np.maximum(ob[cut] - oa[cut], 1e-300))[:, None]
                    b = b.copy()
                    ob = ob.copy()
                    b[cut] = a[cut] + f * (b[cut] - a[cut])
                    ob[cut] = upto_order
            p0.append(a[keep])
            p1.append(b[keep])
            o0.append(oa[keep])
            o1.append(ob[keep])
            lay.append(np.full(int(keep.sum()), bead.layer))
        if not p0:
            e2, e1 = np.zeros((0, 2)), np.zeros(0)
            return Segments(e2, e2, e1, e1, np.zeros(0, dtype=np.int64))
        return Segments(
            np.concatenate(p0), np.concatenate(p1), np.concatenate(o0), np.concatenate(o1),
            np.concatenate(lay).astype(np.int64),
        )

    def bounds_xy(self) -> np.ndarray:
        """Bounds of the deposited material (bead half-width included), shape (2, 2): ``[[xmin, ymin], [xmax, ymax]]``."""
        seg = self.segments()
        if len(seg) == 0:
            raise ValueError("the printed volume is empty")
        pts = np.concatenate([seg.p0, seg.p1])
        r = self.width_m / 2
        return np.stack([pts.min(axis=0) - r, pts.max(axis=0) + r])

    # ---------------------------------------------------------------- file format
    def save(self, path: str | Path) -> None:
        """Write ``volume.npz``."""
        header = {
            "format": "armstone.volume",
            "version": FORMAT_VERSION,
            "width_m": self.width_m,
            "beads": [{"layer": b.layer, "z_bottom_m": b.z_bottom_m, "height_m": b.height_m} for b in self.beads],
        }
        arrays: dict[str, np.ndarray] = {"header": np.array(json.dumps(header, sort_keys=True))}
        for i, b in enumerate(self.beads):
            arrays[f"bead{i}.xyz_m"] = b.xyz_m
            arrays[f"bead{i}.s_m"] = b.s_m
            arrays[f"bead{i}.extruding"] = b.extruding
        with Path(path).open("wb") as f:
            np.savez(f, **arrays)

    @classmethod
    def load(cls, path: str | Path) -> PrintedVolume:
        """Read a file written by :meth:`save`."""
        with open_npz(path, cls.WHAT) as data:
            header = json.loads(str(data["header"])) if "header" in data.files else {}
            if header.get("format") != "armstone.volume" or header.get("version") != FORMAT_VERSION:
                raise ValueError(f"{path}: not an armstone.volume file of version {FORMAT_VERSION}")
            beads = [
                Bead(
                    layer=info["layer"],
                    xyz_m=data[f"bead{i}.xyz_m"],
                    s_m=data[f"bead{i}.s_m"],
                    extruding=data[f"bead{i}.extruding"],
                    z_bottom_m=info["z_bottom_m"],
                    height_m=info["height_m"],
                )
                for i, info in enumerate(header["beads"])
            ]
        return cls(beads, header["width_m"])
