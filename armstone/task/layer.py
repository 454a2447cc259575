"""One layer of a print task: the nozzle reference sampled along the path, and the print order.

Conventions (docs/dataflow.md): world frame z up, metres and seconds, quaternions (w, x, y, z).
Material is deposited in the order of ``(layer, s)``; :func:`order` folds the pair into one scalar
so that "printed before" is a single comparison.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

#: Metres of print order reserved per layer: ``order = layer * ORDER_STRIDE + s``. A convention,
#: not a tunable: every layer must be shorter than this (checked when a task is built).
ORDER_STRIDE = 1000.0

#: world2nozzle orientation with the nozzle's z axis along world -z: a half-turn about x, (w, x, y, z).
NOZZLE_DOWN_WXYZ = (0.0, 1.0, 0.0, 0.0)


def order(layer: int | np.ndarray, s_m: float | np.ndarray) -> float | np.ndarray:
    """Global print order of arc length ``s_m`` on layer ``layer`` (0-based).

    Parameters
    ----------
    layer : int or array of int, shape (n,)
    s_m : float or array, shape (n,)
        Arc length from the layer's start, metres, in ``[0, ORDER_STRIDE)``.

    Returns
    -------
    float or array, shape (n,)
        ``layer * ORDER_STRIDE + s_m``.
    """
    if np.ndim(layer) == 0 and np.ndim(s_m) == 0:
        return float(layer) * ORDER_STRIDE + float(s_m)
    return np.asarray(layer, dtype=float) * ORDER_STRIDE + np.asarray(s_m, dtype=float)


def split_order(o: float | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Inverse of :func:`order`: ``(layer, s_m)`` arrays of the same shape as ``o``."""
    o = np.asarray(o, dtype=float)
    layer = np.floor(o / ORDER_STRIDE).astype(np.int64)
    return layer, o - layer * ORDER_STRIDE


@dataclass
class Layer:
    """The nozzle reference of one layer, sampled along the print path.

    Attributes
    ----------
    index : int
        0-based layer number (reports print it from 1).
    xyz_m : ndarray, shape (n, 3)
        Nozzle tip positions in ``world``, metres.
    quat_wxyz : ndarray, shape (n, 4)
        ``world2nozzle`` orientation per sample, (w, x, y, z); nozzle z along world -z unless the
        task says otherwise. The yaw about the nozzle axis is free (the MPC weighs it 0).
    s_m : ndarray, shape (n,)
        Arc length along the path from the layer's start, metres; ``s_m[0] == 0``.
    t_s : ndarray, shape (n,)
        Time from the layer's start at the print (or travel) speed, seconds.
    extruding : ndarray of bool, shape (n,)
        ``extruding[i]`` is True when material is laid on the stretch from sample ``i`` to sample
        ``i + 1``; the last entry repeats the one before it. False marks a travel move.
    z_top_m : float
        Height of the top of this layer's bead above the floor, metres.
    height_m : float
        Thickness of this layer's bead, metres (its bottom is ``z_top_m - height_m``).
    feature : ndarray of int16, shape (n,)
        Index into :attr:`PrintTask.feature_names` per sample (-1: none given), e.g. the slicer's
        ``;TYPE:`` of a G-code move.
    """

    index: int
    xyz_m: np.ndarray
    quat_wxyz: np.ndarray
    s_m: np.ndarray
    t_s: np.ndarray
    extruding: np.ndarray
    z_top_m: float
    height_m: float
    feature: np.ndarray = field(default=None)  # type: ignore[assignment]

    def __post_init__(self) -> None:
        self.xyz_m = np.ascontiguousarray(self.xyz_m, dtype=float)
        n = len(self.xyz_m)
        if self.xyz_m.shape != (n, 3) or n < 2:
            raise ValueError(f"layer {self.index}: xyz_m must have shape (n>=2, 3), got {self.xyz_m.shape}")
        self.quat_wxyz = np.ascontiguousarray(self.quat_wxyz, dtype=float)
        self.s_m = np.ascontiguousarray(self.s_m, dtype=float)
        self.t_s = np.ascontiguousarray(self.t_s, dtype=float)
        self.extruding = np.ascontiguousarray(self.extruding, dtype=bool)
        if self.feature is None:
            self.feature = np.full(n, -1, dtype=np.int16)
        self.feature = np.ascontiguousarray(self.feature, dtype=np.int16)
        for name, arr, shape in (
            ("quat_wxyz", self.quat_wxyz, (n, 4)),
            ("s_m", self.s_m, (n,)),
            ("t_s", self.t_s, (n,)),
            ("extruding", self.extruding, (n,)),
            ("feature", self.feature, (n,)),
        ):
            if arr.shape != shape:
                raise ValueError(f"layer {self.index}: {name} must have shape {shape}, got {arr.shape}")
        if np.any(np.diff(self.s_m) < 0):
            raise ValueError(f"layer {self.index}: s_m must be non-decreasing")
        self.index = int(self.index)
        self.z_top_m = float(self.z_top_m)
        self.height_m = float(self.height_m)

    @property
    def n(self) -> int:
        """Number of samples."""
        return len(self.s_m)

    @property
    def length_m(self) -> float:
        """Path length of the layer (travel included), metres."""
        return float(self.s_m[-1])

    @property
    def duration_s(self) -> float:
        """Time to run the layer, seconds."""
        return float(self.t_s[-1])

    @property
    def extruded_length_m(self) -> float:
        """Length of the stretches that lay material, metres."""
        ds = np.diff(self.s_m)
        return float(ds[self.extruding[:-1]].sum())

    @property
    def order(self) -> np.ndarray:
        """Global print order of each sample, shape (n,)."""
        return self.index * ORDER_STRIDE + self.s_m

    def time_at(self, s_m: float | np.ndarray) -> np.ndarray:
        """Time from the layer's start at arc length ``s_m`` (linear between samples)."""
        return np.interp(np.asarray(s_m, dtype=float), self.s_m, self.t_s)

    def s_at_time(self, t_s: float | np.ndarray) -> np.ndarray:
        """Arc length reached at time ``t_s`` (the inverse of :meth:`time_at`)."""
        return np.interp(np.asarray(t_s, dtype=float), self.t_s, self.s_m)

    def extruding_runs(self) -> list[tuple[int, int]]:
        """Index ranges ``(i0, i1)`` (inclusive) of the stretches that lay material."""
        seg = self.extruding[:-1]
        runs: list[tuple[int, int]] = []
        i = 0
        while i < len(seg):
            if seg[i]:
                j = i
                while j + 1 < len(seg) and seg[j + 1]:
                    j += 1
                runs.append((i, j + 1))
                i = j + 1
            else:
                i += 1
        return runs
