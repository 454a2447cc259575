"""From dense per-layer paths to :class:`Layer` objects: resampling, timing, orientation, placement.

Every source (parametric shapes, mesh slices, G-code) ends here, so all tasks are sampled and
timed the same way.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from armstone.errors import InputError
from armstone.task.checks import PathCrossingError, path_crossings
from armstone.task.layer import NOZZLE_DOWN_WXYZ, Layer
from armstone.task.print_task import PrintTask
from armstone.task.resample import resample_path


#: Most samples a layer may have (chosen here: five times a full 1000 m layer at the paper's
#: 2.5 mm spacing; more is a mistyped spacing_m, and resampling would take all the memory there is).
MAX_LAYER_SAMPLES = 2_000_000


@dataclass(frozen=True)
class Process:
    """Process parameters shared by every layer of a task.

    Attributes
    ----------
    bead_width_m : float
        Deposited bead width, metres.
    layer_height_m : float
        Nominal layer thickness, metres.
    lift_m : float
        Nozzle path height above the top of the layer being printed, metres.
    speed_mps : float
        Print speed along extruding stretches, m/s.
    travel_speed_mps : float
        Speed along travel moves, m/s.
    spacing_m : float
        Nominal sample spacing along the path, metres.
    nozzle_wxyz : (4,)
        Constant ``world2nozzle`` orientation before the placement's yaw, (w, x, y, z).
    """

    bead_width_m: float
    layer_height_m: float
    lift_m: float
    speed_mps: float
    travel_speed_mps: float
    spacing_m: float
    nozzle_wxyz: tuple[float, float, float, float] = NOZZLE_DOWN_WXYZ


@dataclass(frozen=True)
class Placement:
    """Where the task frame stands in the world: rotate by ``yaw_rad`` about z, then translate."""

    xyz_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    yaw_rad: float = 0.0

    def apply(self, xyz: np.ndarray) -> np.ndarray:
        """Task-frame points (k, 3) to world points (k, 3)."""
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        return xyz @ rot.T + np.asarray(self.xyz_m, dtype=float)

    def rotate_quat(self, q_wxyz: Sequence[float]) -> np.ndarray:
        """``world2nozzle`` after the placement's yaw: ``q_yaw * q`` (w, x, y, z)."""
        h = self.yaw_rad / 2
        a = np.array([math.cos(h), 0.0, 0.0, math.sin(h)])
        w1, x1, y1, z1 = a
        w2, x2, y2, z2 = np.asarray(q_wxyz, dtype=float)
        return np.array(
            [
                w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
                w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
                w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
            ]
        )


def make_layer(
    index: int,
    xyz_m: np.ndarray,
    extruding_seg: np.ndarray,
    process: Process,
    placement: Placement,
    z_top_m: float,
    height_m: float,
    feature_seg: np.ndarray | None = None,
    crossing_window_m: float | None = None,
) -> Layer:
    """Resample one layer's dense path and time it.

    Parameters
    ----------
    index : int
        0-based layer number.
    xyz_m : ndarray, shape (m, 3)
        Dense nozzle path in the task frame, metres.
    extruding_seg : ndarray of bool, shape (m - 1,)
        Per-segment extruding flag.
    process : Process
    placement : Placement
    z_top_m, height_m : float
        Top of the layer's bead above the floor and its thickness (task frame), metres.
    feature_seg : ndarray of int, shape (m - 1,), optional
        Per-segment feature index (-1: none).
    crossing_window_m : float, optional
        Check that the dense path does not cross itself (neighbours within this arc length
        excepted) and raise :class:`armstone.task.checks.PathCrossingError` if it does.

    Returns
    -------
    Layer
        Samples every ``process.spacing_m`` (run by run, see :func:`resample_path`) in the world.
    """
    xyz_m = np.asarray(xyz_m, dtype=float)
    flags = np.asarray(extruding_seg, dtype=bool)
    length = float(np.linalg.norm(np.diff(xyz_m, axis=0), axis=1).sum())
    if not length / process.spacing_m <= MAX_LAYER_SAMPLES:
        raise InputError(
            f"layer {index} is {length:.4g} m long: at {process.spacing_m * 1000:.3g} mm that is "
            f"{length / process.spacing_m:.3g} samples (at most {MAX_LAYER_SAMPLES:.0e}); raise spacing_m",
            key="spacing_m",
        )
    if crossing_window_m is not None:
        check_crossings(xyz_m[:, :2], flags, crossing_window_m, index)
    feat = np.full(len(flags), -1, dtype=np.int64) if feature_seg is None else np.asarray(feature_seg, np.int64)
    # fold the feature into the code so runs also break where the feature changes
    xyz, s, code = resample_path(xyz_m, (feat + 1) * 2 + flags, process.spacing_m)
    extruding = (code % 2).astype(bool)
    feature = (code // 2 - 1).astype(np.int16)
    ds = np.diff(s)
    speed = np.where(extruding[:-1], process.speed_mps, process.travel_speed_mps)
    t = np.concatenate([[0.0], np.cumsum(ds / speed)])
    quat = np.tile(placement.rotate_quat(process.nozzle_wxyz), (len(s), 1))
    return Layer(
        index=index,
        xyz_m=placement.apply(xyz),
        quat_wxyz=quat,
        s_m=s,
        t_s=t,
        extruding=extruding,
        z_top_m=z_top_m + placement.xyz_m[2],
        height_m=height_m,
        feature=feature,
    )



def check_crossings(xy: np.ndarray, flags: np.ndarray, window_m: float, index: int) -> None:
    """Raise :class:`PathCrossingError` if the path crosses itself (see :func:`path_crossings`)."""
    found = path_crossings(xy, flags, window_m, index, limit=3)
    if found:
        raise PathCrossingError(found)


def assemble_task(
    name: str,
    layers: list[Layer],
    process: Process,
    meta: dict[str, Any],
    *,
    layer_height_m: float | None = None,
    feature_names: Sequence[str] = (),
) -> PrintTask:
    """The :class:`PrintTask` of ``layers``, with the process parameters every source shares.

    Parameters
    ----------
    name : str
    layers : list of Layer
        In print order.
    process : Process
    meta : dict
        Where the task came from (JSON-able).
    layer_height_m : float, optional
        The task's layer height when the source sets its own (a mesh's slicing); default the
        process's.
    feature_names : sequence of str
        Names of :attr:`Layer.feature` values (G-code feature types).

    Returns
    -------
    PrintTask
    """
    return PrintTask(
        name=name,
        layers=layers,
        bead_width_m=process.bead_width_m,
        layer_height_m=process.layer_height_m if layer_height_m is None else layer_height_m,
        speed_mps=process.speed_mps,
        spacing_m=process.spacing_m,
        lift_m=process.lift_m,
        feature_names=list(feature_names),
        meta=meta,
    )
