"""A print task: its layers and the process parameters they were made with; owns ``task.npz``."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from armstone.io.artifact_files import FolderFile, open_npz
from armstone.task.layer import ORDER_STRIDE, Layer

#: Version of the ``task.npz`` layout; :meth:`PrintTask.load` refuses other versions.
FORMAT_VERSION = 1

_LAYER_ARRAYS = ("xyz_m", "quat_wxyz", "s_m", "t_s", "extruding", "feature")


@dataclass
class PrintTask(FolderFile):
    """The end-effector reference of a whole print, one :class:`Layer` at a time.

    Attributes
    ----------
    name : str
        Name of the task (``bowtie``).
    layers : list of Layer
        In print order, ``layers[i].index == i``.
    bead_width_m : float
        Width of the deposited bead, metres (the paper's nozzle: 6 mm).
    layer_height_m : float
        Nominal layer thickness, metres (the paper: 6 mm).
    speed_mps : float
        Print speed along the path, metres per second (the paper: 3 cm/s).
    spacing_m : float
        Nominal sample spacing along the path, metres (the paper: 2.5 mm).
    lift_m : float
        Height of the nozzle path above the top of the layer it prints, metres (the paper: 1 cm).
    feature_names : list of str
        Names indexed by :attr:`Layer.feature` (slicer feature types; empty for parametric tasks).
    meta : dict
        JSON-able description of where the task came from (source kind, file, counters).
    """

    FILE = "task.npz"
    WHAT = "the print task"

    name: str
    layers: list[Layer]
    bead_width_m: float
    layer_height_m: float
    speed_mps: float
    spacing_m: float
    lift_m: float = 0.0
    feature_names: list[str] = field(default_factory=list)
    meta: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for i, layer in enumerate(self.layers):
            if layer.index != i:
                raise ValueError(f"layers must be numbered 0.. in order, layer {i} has index {layer.index}")
            if layer.length_m >= ORDER_STRIDE:
                raise ValueError(
                    f"layer {i} is {layer.length_m:.1f} m long; layers must be shorter than "
                    f"ORDER_STRIDE = {ORDER_STRIDE:g} m"
                )

    # ------------------------------------------------------------------ summaries
    @property
    def n_layers(self) -> int:
        return len(self.layers)

    @property
    def length_m(self) -> float:
        """Total path length over all layers (travel included), metres."""
        return float(sum(layer.length_m for layer in self.layers))

    @property
    def duration_s(self) -> float:
        """Total time to run every layer back to back, seconds."""
        return float(sum(layer.duration_s for layer in self.layers))

    def bounds_m(self) -> np.ndarray:
        """Axis-aligned bounds of every sample, shape (2, 3): ``[[xmin, ymin, zmin], [xmax, ymax, zmax]]``."""
        allxyz = np.concatenate([layer.xyz_m for layer in self.layers])
        return np.stack([allxyz.min(axis=0), allxyz.max(axis=0)])

    # ------------------------------------------------------------------ file format
    def save(self, path: str | Path) -> None:
        """Write the task as an uncompressed ``.npz`` (arrays per layer plus a JSON header)."""
        header = {
            "format": "armstone.task",
            "version": FORMAT_VERSION,
            "name": self.name,
            "bead_width_m": self.bead_width_m,
            "layer_height_m": self.layer_height_m,
            "speed_mps": self.speed_mps,
            "spacing_m": self.spacing_m,
            "lift_m": self.lift_m,
            "feature_names": list(self.feature_names),
            "meta": self.meta,
            "layers": [
                {"index": layer.index, "z_top_m": layer.z_top_m, "height_m": layer.height_m}
                for layer in self.layers
            ],
        }
        arrays: dict[str, np.ndarray] = {"header": np.array(json.dumps(header, sort_keys=True))}
        for layer in self.layers:
            for key in _LAYER_ARRAYS:
                arrays[f"layer{layer.index}.{key}"] = getattr(layer, key)
        with Path(path).open("wb") as f:
            np.savez(f, **arrays)

    @classmethod
    def load(cls, path: str | Path) -> PrintTask:
        """Read a task written by :meth:`save`."""
        with open_npz(path, cls.WHAT) as data:
            if "header" not in data.files:
                raise ValueError(f"{path}: not an armstone task file (no header)")
            header = json.loads(str(data["header"]))
            if header.get("format") != "armstone.task" or header.get("version") != FORMAT_VERSION:
                raise ValueError(
                    f"{path}: task format {header.get('format')!r} version {header.get('version')!r}, "
                    f"expected armstone.task version {FORMAT_VERSION}"
                )
            layers = []
            for info in header["layers"]:
                i = info["index"]
                arrays = {key: data[f"layer{i}.{key}"] for key in _LAYER_ARRAYS}
                layers.append(Layer(index=i, z_top_m=info["z_top_m"], height_m=info["height_m"], **arrays))
        return cls(
            name=header["name"],
            layers=layers,
            bead_width_m=header["bead_width_m"],
            layer_height_m=header["layer_height_m"],
            speed_mps=header["speed_mps"],
            spacing_m=header["spacing_m"],
            lift_m=header["lift_m"],
            feature_names=list(header["feature_names"]),
            meta=header["meta"],
        )
