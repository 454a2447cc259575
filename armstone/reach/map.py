"""The reachability map (RM) and its inverse (IRM): RI grids in the arm base frame, and lookups.

The RM stores, per voxel of a grid in the arm base frame, the reachability index RI in [0, 1] of
two orientation sets (``"all"``: SE(3), the paper's definition; ``"print"``: nozzle within a cone
of -z, yaw free). The IRM is the same data seen from a print point: for a point ``p`` in the world
and a base pose ``(x, y, yaw)``, ``p`` is taken into the arm frame and its voxel's RI read, which
is what :meth:`ri_at` (vectorised) and :meth:`ri_scalar` (one pose, for OMPL's validity checker)
do; :meth:`sample_base_poses` draws base poses around a point in proportion to RI.

A map may also hold the print set's RI per IK branch class (``"print@front-up"``...,
:mod:`armstone.robot.branches`); :meth:`restricted` gives the map a robot printing in one class
sees: its ``"print"`` grid is that class's.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from armstone.errors import InputError
from armstone.io.artifact_files import FolderFile, open_npz

FORMAT = "armstone.reach/1"
SETS = ("all", "print")


def branch_set(which: str, branch: str) -> str:
    """Key of a set's RI grid restricted to one IK branch class: ``"print@front-up"``."""
    return f"{which}@{branch}"


class ReachabilityMap(FolderFile):
    """RI grids of a robot's arm, with world-frame lookups through the base pose.

    Parameters
    ----------
    origin_m : ndarray, shape (3,)
        Lower corner of voxel ``(0, 0, 0)`` in the arm base frame.
    resolution_m : float
        Voxel edge.
    ri : dict of str -> ndarray, shape (nx, ny, nz), float32
        RI grids, keys ``"all"`` and ``"print"``.
    base2arm : ndarray, shape (4, 4)
        The mount the map was built for.
    directions : dict of str -> ndarray, shape (n_dir, 3)
        Canonical nozzle directions of each set (at azimuth 0).
    n_yaw : int
        Yaw samples per direction.
    settings, stats : dict
        Build settings and measured figures (build time, voxel counts ...).
    """

    FILE = "rm.npz"
    WHAT = "the reachability map"

    def __init__(
        self,
        origin_m: np.ndarray,
        resolution_m: float,
        ri: dict[str, np.ndarray],
        base2arm: np.ndarray,
        directions: dict[str, np.ndarray],
        n_yaw: int,
        settings: dict[str, Any] | None = None,
        stats: dict[str, float] | None = None,
    ) -> None:
        self.origin_m = np.asarray(origin_m, dtype=np.float64)
        self.resolution_m = float(resolution_m)
        self.ri = {k: np.ascontiguousarray(v, dtype=np.float32) for k, v in ri.items()}
        self.base2arm = np.asarray(base2arm, dtype=np.float64)
        self.directions = {k: np.asarray(v, dtype=np.float64) for k, v in directions.items()}
        self.n_yaw = int(n_yaw)
        self.settings = dict(settings or {})
        self.stats = dict(stats or {})
        self.build_time_s: float | None = None
        shapes = {v.shape for v in self.ri.values()}
        if len(shapes) != 1:
            raise ValueError(f"RI grids must share one shape, got {shapes}")
        self.shape = shapes.pop()
        self._prepare_scalar()

    # ------------------------------------------------------------------ branch classes
    def branches(self, which: str = "print") -> list[str]:
        """The IK branch classes the map holds a grid of for ``which`` (empty for an older map)."""
        pre = f"{which}@"
        return sorted(k[len(pre):] for k in self.ri if k.startswith(pre))

    def restricted(self, branch: str | None) -> ReachabilityMap:
        """The map seen by a robot that prints in IK branch class ``branch`` (None: every class).

        Its ``"print"`` grid is the class's (``"all"`` is kept as it is); the per-class grids are
        left out. ``settings["branch"]`` records the class.

        Raises
        ------
        ValueError
            If the map holds no grid of that class.
        """
        if branch is None:
            return self
        key = branch_set("print", branch)
        if key not in self.ri:
            have = self.branches()
            raise ValueError(f"the reachability map has no RI grid of branch class {branch!r}; "
                             + (f"it has {', '.join(have)}" if have else "it was built without branch classes (rebuild it)"))
        ri = {k: v for k, v in self.ri.items() if "@" not in k} | {"print": self.ri[key]}
        out = ReachabilityMap(self.origin_m, self.resolution_m, ri, self.base2arm, self.directions, self.n_yaw,
                              settings=self.settings | {"branch": branch}, stats=self.stats)
        out.build_time_s = self.build_time_s
        return out

    # ------------------------------------------------------------------ geometry
    def voxel_centres(self, axis: int) -> np.ndarray:
        """Centres of the voxels along ``axis`` (0 = x, 1 = y, 2 = z) in the arm frame. Shape (n,)."""
        return self.origin_m[axis] + (np.arange(self.shape[axis]) + 0.5) * self.resolution_m

    def world2arm_inverse_points(self, points_world: np.ndarray, base_xyyaw: np.ndarray) -> np.ndarray:
        """Points in the arm frame of the given base poses. (n, 3), (n, 3) -> (n, 3)."""
        p = np.asarray(points_world, dtype=np.float64)
        b = np.asarray(base_xyyaw, dtype=np.float64)
        c, s = np.cos(b[..., 2]), np.sin(b[..., 2])
        dx, dy = p[..., 0] - b[..., 0], p[..., 1] - b[..., 1]
        q = np.stack([c * dx + s * dy, -s * dx + c * dy, p[..., 2] + 0.0 * dx], axis=-1)
        q = q - self.base2arm[:3, 3]
        return q @ self.base2arm[:3, :3]

    def ri_arm(self, points_arm: np.ndarray, which: str = "print") -> np.ndarray:
        """RI of points given in the arm frame (0 outside the grid). (..., 3) -> (...) float32."""
        grid = self._grid(which)
        idx = np.floor((np.asarray(points_arm, dtype=np.float64) - self.origin_m) / self.resolution_m).astype(np.int64)
        inside = np.all((idx >= 0) & (idx < np.array(self.shape)), axis=-1)
        out = np.zeros(idx.shape[:-1], dtype=np.float32)
        i = idx[inside]
        out[inside] = grid[i[:, 0], i[:, 1], i[:, 2]]
        return out

    def ri_at(self, points_world: np.ndarray, base_xyyaw: np.ndarray, which: str = "print") -> np.ndarray:
        """RI of print points seen from base poses (the IRM lookup).

        Parameters
        ----------
        points_world : array-like, shape (n, 3)
            Print points in the world, m (broadcast against ``base_xyyaw``).
        base_xyyaw : array-like, shape (n, 3)
            Base poses ``(x, y, yaw)``, m and rad.
        which : {"print", "all"}

        Returns
        -------
        ri : ndarray, shape (n,), float32
            0 where the point falls outside the grid.
        """
        p, b = np.broadcast_arrays(np.asarray(points_world, float), np.asarray(base_xyyaw, float))
        return self.ri_arm(self.world2arm_inverse_points(p, b), which)

    def _grid(self, which: str) -> np.ndarray:
        try:
            return self.ri[which]
        except KeyError:
            raise ValueError(f"unknown orientation set {which!r}; the map has {sorted(self.ri)}") from None

    def _prepare_scalar(self) -> None:
        R, t = self.base2arm[:3, :3], self.base2arm[:3, 3]
        self._scalar = (
            float(R[0, 0]), float(R[1, 0]), float(R[2, 0]), float(R[0, 1]), float(R[1, 1]), float(R[2, 1]),
            float(R[0, 2]), float(R[1, 2]), float(R[2, 2]), float(t[0]), float(t[1]), float(t[2]),
            float(self.origin_m[0]), float(self.origin_m[1]), float(self.origin_m[2]), 1.0 / self.resolution_m,
            int(self.shape[0]), int(self.shape[1]), int(self.shape[2]),
        )
        self._flat = {k: v.ravel().tolist() for k, v in self.ri.items()}

    def ri_scalar(self, px: float, py: float, pz: float, x: float, y: float, yaw: float,
                  _cos=math.cos, _sin=math.sin) -> float:
        """RI (print set) of world point ``(px, py, pz)`` from base pose ``(x, y, yaw)``: one call, no numpy."""
        (r00, r10, r20, r01, r11, r21, r02, r12, r22, tx, ty, tz, ox, oy, oz, inv, nx, ny, nz) = self._scalar
        c, s = _cos(yaw), _sin(yaw)
        dx, dy = px - x, py - y
        bx = c * dx + s * dy - tx
        by = c * dy - s * dx - ty
        bz = pz - tz
        fx = ((r00 * bx + r10 * by + r20 * bz) - ox) * inv
        fy = ((r01 * bx + r11 * by + r21 * bz) - oy) * inv
        fz = ((r02 * bx + r12 * by + r22 * bz) - oz) * inv
        if fx < 0.0 or fy < 0.0 or fz < 0.0:
            return 0.0
        i, j, k = int(fx), int(fy), int(fz)
        if i >= nx or j >= ny or k >= nz:
            return 0.0
        return self._flat["print"][(i * ny + j) * nz + k]

    def sample_base_poses(self, point_world: np.ndarray, n: int, rng: np.random.Generator,
                          which: str = "print") -> np.ndarray:
        """Base poses around a print point, drawn with density proportional to their RI.

        A voxel of the horizontal slice through the point's height is drawn with probability
        proportional to its RI, a position uniformly inside it, and a base yaw uniformly in
        ``[-pi, pi)``; the base pose that puts that arm-frame position on the point follows. As the
        map from (arm-frame position, yaw) to base pose preserves volume, the poses have density
        proportional to ``ri_at(point, pose)``.

        Parameters
        ----------
        point_world : array-like, shape (3,)
        n : int
        rng : numpy.random.Generator
        which : {"print", "all"}

        Returns
        -------
        base_xyyaw : ndarray, shape (n, 3)
            Empty (0, 3) when no base pose reaches the point (RI = 0 at its height).
        """
        if abs(self.base2arm[2, 2] - 1.0) > 1e-9:
            raise ValueError("sampling needs a mount that keeps the arm's z vertical")
        p = np.asarray(point_world, dtype=np.float64)
        iz = int(np.floor((p[2] - self.base2arm[2, 3] - self.origin_m[2]) / self.resolution_m))
        if not 0 <= iz < self.shape[2]:
            return np.zeros((0, 3))
        w = self._grid(which)[:, :, iz].astype(np.float64).ravel()
        total = w.sum()
        if total <= 0:
            return np.zeros((0, 3))
        cdf = np.cumsum(w) / total
        flat = np.minimum(np.searchsorted(cdf, rng.random(n), side="right"), len(cdf) - 1)
        ix, iy = np.divmod(flat, self.shape[1])
        u = rng.random((n, 2))
        vx = self.origin_m[0] + (ix + u[:, 0]) * self.resolution_m
        vy = self.origin_m[1] + (iy + u[:, 1]) * self.resolution_m
        yaw = rng.uniform(-np.pi, np.pi, n)
        R, t = self.base2arm[:2, :2], self.base2arm[:2, 3]
        off = np.stack([vx, vy], axis=1) @ R.T + t  # the point in the base frame (xy)
        c, s = np.cos(yaw), np.sin(yaw)
        bx = p[0] - (c * off[:, 0] - s * off[:, 1])
        by = p[1] - (s * off[:, 0] + c * off[:, 1])
        return np.stack([bx, by, yaw], axis=1)

    # ------------------------------------------------------------------ persistence
    def save(self, path: str | Path) -> Path:
        """Write ``rm.npz`` (grids, directions, mount, settings and stats as JSON)."""
        path = Path(path)
        meta = {"format": FORMAT, "settings": self.settings, "stats": self.stats, "n_yaw": self.n_yaw}
        arrays = {f"ri_{k}": v for k, v in self.ri.items()}
        arrays.update({f"directions_{k}": v for k, v in self.directions.items()})
        with path.open("wb") as f:
            np.savez_compressed(
                f, origin_m=self.origin_m, resolution_m=np.array(self.resolution_m), base2arm=self.base2arm,
                meta=np.array(json.dumps(meta, sort_keys=True)), **arrays,
            )
        return path

    @classmethod
    def load(cls, path: str | Path) -> ReachabilityMap:
        """Read a map written by :meth:`save`.

        Raises
        ------
        InputError
            If the file is missing or is not a map of this format.
        """
        path = Path(path)
        try:
            with open_npz(path, cls.WHAT) as d:
                data = {k: d[k] for k in d.files}
        except FileNotFoundError as exc:
            raise InputError("reachability map file does not exist", file=path) from exc
        except ValueError as exc:
            raise InputError(f"not a reachability map: {exc}", file=path) from exc
        try:
            meta = json.loads(str(data["meta"]))
        except KeyError as exc:
            raise InputError("not a reachability map (no meta)", file=path) from exc
        if meta.get("format") != FORMAT:
            raise InputError(f"expected format {FORMAT!r}, got {meta.get('format')!r}", file=path)
        return cls(
            origin_m=data["origin_m"], resolution_m=float(data["resolution_m"]),
            ri={k[3:]: v for k, v in data.items() if k.startswith("ri_")},
            base2arm=data["base2arm"],
            directions={k[len("directions_"):]: v for k, v in data.items() if k.startswith("directions_")},
            n_yaw=meta["n_yaw"], settings=meta["settings"], stats=meta["stats"],
        )
