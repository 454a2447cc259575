"""The paper's ICP error: align the executed path to the reference, then the mean L2 distance.

Table I's "ICP" column is "an average L2 error, but after firstly point matching and aligning"
the two paths with Iterative Closest Point (Besl and McKay, paper ref. [48]). This module does
exactly that with open3d's point-to-point ICP (nearest-neighbour correspondences, closed-form
rigid update), with two choices a print path forces:

1. **Where ICP starts.** A printed layer is a flat, periodic curve (infill lines 1 cm apart):
   started from the identity, nearest-neighbour matches slide along the path and converge slowly
   (docs api-notes: 50 iterations, still mm off), and an offset above half a line spacing lands
   on the neighbouring line. The executed and reference samples are already paired in time, so
   the start is the Besl-McKay closed-form step on those pairs (``init="time_matched"``); ICP
   then re-matches by nearest neighbour and iterates. ``init="identity"`` is the textbook start.
2. **What a "closest point" is.** The reference is sampled every 2.5 mm; distances to its
   samples alone would add up to 1.25 mm of sampling error along the path. The target is the
   reference polyline densified to ``target_spacing_m`` (not across breaks in extrusion), so the
   nearest target point is, within that spacing, the closest point of the path itself.

The reported error is the mean distance of *every* aligned executed point to the reference
(inliers or not); ``fitness`` says which share was within the correspondence distance.

Direction: the paper aligns the reference onto the measured path; here the executed path is
moved onto the design, so that the distances are taken at the executed samples (where material
was laid) against the densified design. Nearest-neighbour ICP is not exactly symmetric: on the
bowtie's first layer with a lag, a rigid offset and 0.5 mm noise, the two directions' alignments
agree to 5 um and their errors to 0.1 mm (the reverse densifies the noisy path).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np


def densify_polyline(p: np.ndarray, spacing_m: float, keep_segment: np.ndarray | None = None) -> np.ndarray:
    """Points along a polyline no further apart than ``spacing_m``.

    Parameters
    ----------
    p : array-like, shape (n, 3)
        Vertices in order.
    spacing_m : float
        Largest distance between consecutive output points on a kept segment, m.
    keep_segment : array-like of bool, shape (n - 1,), optional
        Segments to fill; a False segment (a travel move, a break in extrusion) contributes its
        end vertices only. All segments by default.

    Returns
    -------
    ndarray, shape (k, 3)
        Every input vertex, plus the filled points, in path order.
    """
    p = np.asarray(p, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"p must have shape (n, 3), got {p.shape}")
    if spacing_m <= 0:
        raise ValueError(f"spacing_m must be positive, got {spacing_m}")
    if len(p) < 2:
        return p.copy()
    seg = np.diff(p, axis=0)
    count = np.maximum(1, np.ceil(np.linalg.norm(seg, axis=1) / spacing_m).astype(np.int64))
    if keep_segment is not None:
        keep = np.asarray(keep_segment, dtype=bool)
        if keep.shape != (len(p) - 1,):
            raise ValueError(f"keep_segment must have shape ({len(p) - 1},), got {keep.shape}")
        count[~keep] = 1
    idx = np.repeat(np.arange(len(seg)), count)
    starts = np.cumsum(count) - count
    frac = (np.arange(len(idx)) - np.repeat(starts, count)) / np.repeat(count, count)
    return np.vstack([p[idx] + seg[idx] * frac[:, None], p[-1:]])


@dataclass(frozen=True)
class IcpAlignment:
    """Result of :func:`align_path_icp`.

    Attributes
    ----------
    ref2exec : ndarray, shape (4, 4)
        Pose of the executed path in the reference's frame (docs/dataflow.md: ``a2b`` is the pose
        of ``b`` in ``a``): it takes executed points onto the reference, ``p_ref ~ R p_exec + t``.
    init : ndarray, shape (4, 4)
        The transform ICP started from.
    distances_m : ndarray, shape (n,)
        Distance of each aligned executed point to the reference path, m.
    fitness : float
        Share of executed points with a reference point within the correspondence distance.
    inlier_rmse_m : float
        RMS distance over those points, m.
    n_target : int
        Points in the densified reference.
    centroid_m : ndarray, shape (3,)
        Centroid of the executed points (where :attr:`shift_m` is measured).
    """

    ref2exec: np.ndarray
    init: np.ndarray
    distances_m: np.ndarray
    fitness: float
    inlier_rmse_m: float
    n_target: int
    centroid_m: np.ndarray

    @property
    def mean_m(self) -> float:
        """The paper's ICP error: mean distance after alignment, m."""
        return float(self.distances_m.mean()) if self.distances_m.size else float("nan")

    @property
    def shift_m(self) -> np.ndarray:
        """How far the alignment moves the executed path's centroid, shape (3,), m.

        A small rotation about the world origin moves a path a metre away by millimetres; this
        is the shift the path itself sees.
        """
        return self.apply(self.centroid_m[None, :])[0] - self.centroid_m

    @property
    def rotation_rad(self) -> float:
        """Angle of the alignment's rotation, rad."""
        c = (np.trace(self.ref2exec[:3, :3]) - 1.0) / 2.0
        return float(np.arccos(np.clip(c, -1.0, 1.0)))

    @property
    def yaw_rad(self) -> float:
        """Rotation about world z of the alignment, rad."""
        R = self.ref2exec
        return float(np.arctan2(R[1, 0], R[0, 0]))

    def apply(self, p: np.ndarray) -> np.ndarray:
        """``ref2exec`` applied to points (n, 3)."""
        p = np.asarray(p, dtype=np.float64)
        return p @ self.ref2exec[:3, :3].T + self.ref2exec[:3, 3]


def _cloud(o3d, p: np.ndarray):
    cloud = o3d.geometry.PointCloud()
    cloud.points = o3d.utility.Vector3dVector(np.ascontiguousarray(p, dtype=np.float64))
    return cloud


def align_path_icp(
    p_exec: np.ndarray,
    p_ref: np.ndarray,
    *,
    init: Literal["time_matched", "identity"] = "time_matched",
    max_correspondence_m: float = 0.01,
    max_iterations: int = 50,
    relative_fitness: float = 1e-7,
    relative_rmse: float = 1e-7,
    target_spacing_m: float = 5e-4,
    ref_keep_segment: np.ndarray | None = None,
    threads: int = 1,
) -> IcpAlignment:
    """Point-to-point ICP of an executed path onto its reference, and the error after it.

    Parameters
    ----------
    p_exec : array-like, shape (n, 3)
        Executed (true) positions, m. With ``init="time_matched"`` row ``i`` must be the
        position at the instant the reference was at ``p_ref[i]``.
    p_ref : array-like, shape (n, 3) or (m, 3)
        Reference path samples in path order, m.
    init : {"time_matched", "identity"}
        Start from the closed-form rigid fit of the time pairs, or from the identity.
    max_correspondence_m : float
        Nearest neighbours further than this take no part in an ICP update, m.
    max_iterations, relative_fitness, relative_rmse
        open3d's ``ICPConvergenceCriteria``.
    target_spacing_m : float
        The reference is densified to this spacing before matching, m.
    ref_keep_segment : array-like of bool, shape (m - 1,), optional
        Reference segments to densify (False across breaks in extrusion).
    threads : int
        open3d's CPU threads for the registration and the distances (its limit is restored after).

    Returns
    -------
    IcpAlignment
    """
    from armstone.io.open3d_loader import import_open3d, open3d_threads

    o3d = import_open3d()
    with open3d_threads(threads):
        return _align(o3d, p_exec, p_ref, init, max_correspondence_m, max_iterations, relative_fitness, relative_rmse,
                      target_spacing_m, ref_keep_segment)


def _align(o3d, p_exec, p_ref, init, max_correspondence_m, max_iterations, relative_fitness, relative_rmse,
           target_spacing_m, ref_keep_segment) -> IcpAlignment:
    reg = o3d.pipelines.registration
    p_exec = np.asarray(p_exec, dtype=np.float64)
    p_ref = np.asarray(p_ref, dtype=np.float64)
    if p_exec.ndim != 2 or p_exec.shape[1] != 3 or len(p_exec) < 3:
        raise ValueError(f"p_exec must have shape (n >= 3, 3), got {p_exec.shape}")
    if not np.all(np.isfinite(p_exec)) or not np.all(np.isfinite(p_ref)):
        raise ValueError("p_exec and p_ref must be finite")
    dense = densify_polyline(p_ref, target_spacing_m, ref_keep_segment)
    source, target = _cloud(o3d, p_exec), _cloud(o3d, dense)
    estimator = reg.TransformationEstimationPointToPoint(with_scaling=False)
    if init == "time_matched":
        if p_ref.shape != p_exec.shape:
            raise ValueError(f"time-matched start needs paired samples; got {p_exec.shape} and {p_ref.shape}")
        pairs = np.repeat(np.arange(len(p_exec), dtype=np.int32)[:, None], 2, axis=1)
        T0 = estimator.compute_transformation(source, _cloud(o3d, p_ref), o3d.utility.Vector2iVector(pairs))
    elif init == "identity":
        T0 = np.eye(4)
    else:
        raise ValueError(f"init must be 'time_matched' or 'identity', got {init!r}")
    criteria = reg.ICPConvergenceCriteria(
        relative_fitness=relative_fitness, relative_rmse=relative_rmse, max_iteration=int(max_iterations)
    )
    result = reg.registration_icp(source, target, max_correspondence_m, np.asarray(T0), estimator, criteria)
    T = np.asarray(result.transformation).copy()
    source.transform(T)
    distances = np.asarray(source.compute_point_cloud_distance(target))
    return IcpAlignment(
        ref2exec=T,
        init=np.asarray(T0).copy(),
        distances_m=distances,
        fitness=float(result.fitness),
        inlier_rmse_m=float(result.inlier_rmse),
        n_target=len(dense),
        centroid_m=p_exec.mean(axis=0),
    )
