"""Results of planning: a layer's base path and the transits between layers, with their files."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from armstone.io.artifact_files import FolderFile, LayerFile, open_npz

_FORMAT = "armstone.plan.BasePath/1"
_TRANSITS = "armstone.plan.Transits/1"


def _check_nodes(nodes: np.ndarray) -> np.ndarray:
    nodes = np.asarray(nodes, dtype=float)
    if nodes.ndim != 2 or nodes.shape[1] != 4 or len(nodes) < 2:
        raise ValueError(f"nodes must have shape (k>=2, 4) = x, y, theta, s; got {nodes.shape}")
    if np.any(np.diff(nodes[:, 3]) <= 0.0):
        raise ValueError("nodes must have strictly increasing s")
    return nodes


@dataclass
class BasePath(LayerFile):
    """A layer's base path from TCPP.

    Attributes
    ----------
    layer : int
        0-based layer index.
    nodes : ndarray, shape (k, 4)
        ``x, y`` (m, world), ``theta`` (rad, unwrapped: consecutive nodes differ by less than pi)
        and ``s`` (m, strictly increasing, from the layer's first to its last ``s``). Consecutive
        nodes are joined by the straight base motion (linear in ``x, y, theta, s``), which TCPP
        checked densely.
    stats : dict
        Planner statistics that the seed determines (floats): ``success``, ``graph_vertices_first``,
        ``graph_vertices``, ``graph_doubled``, ``iterations``, ``cost``, ``path_length`` ...
    timings : dict
        Wall-clock times of the run that made it (``time_to_first_s``, ``planning_time_s`` ...).
        Not saved: they differ from run to run, and files must not.
    """

    FILE = "nodes.npz"
    WHAT = "the planned base path"

    layer: int
    nodes: np.ndarray
    stats: dict[str, float] = field(default_factory=dict)
    timings: dict[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.nodes = _check_nodes(self.nodes)

    def save(self, path: str | Path) -> None:
        with Path(path).open("wb") as f:
            np.savez(
                f,
                format=np.array(_FORMAT),
                layer=np.array(self.layer),
                nodes=self.nodes,
                stats=np.array(json.dumps(self.stats, sort_keys=True)),
            )

    @classmethod
    def load(cls, path: str | Path) -> BasePath:
        with open_npz(path, cls.WHAT) as d:
            if str(d["format"]) != _FORMAT:
                raise ValueError(f"{path}: not a {_FORMAT} file (format {d['format']!s})")
            return cls(layer=int(d["layer"]), nodes=d["nodes"], stats=json.loads(str(d["stats"])))


@dataclass
class Transit:
    """The base's drive between two layers, through free floor only.

    Attributes
    ----------
    from_layer, to_layer : int
    xyyaw : ndarray, shape (k, 3)
        Waypoints ``x, y, yaw`` (m, m, rad; yaw unwrapped) joined by straight motions, from the
        last node of ``from_layer`` to the first node of ``to_layer``.
    stats : dict
        ``direct``, ``length_m``, ``waypoints``.
    timings : dict
        Wall-clock times (not saved).
    """

    from_layer: int
    to_layer: int
    xyyaw: np.ndarray
    stats: dict[str, float] = field(default_factory=dict)
    timings: dict[str, float] = field(default_factory=dict)


@dataclass
class Transits(FolderFile):
    """Every transit of a task, in layer order; one file."""

    FILE = "transits.npz"
    WHAT = "the transits between layers"

    items: list[Transit] = field(default_factory=list)

    def save(self, path: str | Path) -> None:
        arrays: dict[str, np.ndarray] = {"format": np.array(_TRANSITS), "count": np.array(len(self.items))}
        for i, t in enumerate(self.items):
            arrays[f"t{i}_layers"] = np.array([t.from_layer, t.to_layer])
            arrays[f"t{i}_xyyaw"] = np.asarray(t.xyyaw, dtype=float)
            arrays[f"t{i}_stats"] = np.array(json.dumps(t.stats, sort_keys=True))
        with Path(path).open("wb") as f:
            np.savez(f, **arrays)

    @classmethod
    def load(cls, path: str | Path) -> Transits:
        with open_npz(path, cls.WHAT) as d:
            if str(d["format"]) != _TRANSITS:
                raise ValueError(f"{path}: not a {_TRANSITS} file")
            items = []
            for i in range(int(d["count"])):
                a, b = (int(v) for v in d[f"t{i}_layers"])
                items.append(Transit(a, b, d[f"t{i}_xyyaw"], json.loads(str(d[f"t{i}_stats"]))))
            return cls(items)
