"""Feasible regions around the base path (Sec. IV-B b, Eq. 7).

For a base state ``b = (x, y, theta, s)`` and each world axis ``x, y, theta``, step away from it
in increments ``epsilon`` while isValid holds::

    r_x = max N * epsilon  such that  isValid((x +- n epsilon, y, theta, s))  for all n <= N

The two sides are stepped separately: ``r_plus`` and ``r_minus`` are each side's largest valid
total increment, and Eq. 7's ``r`` (the "+-" inside "for all") is the smaller of the two. A cap per
axis bounds ``N`` (the authors: 0.25 m and 0.2 rad). The regions are computed at the path's nodes
and, optionally, at extra points along the reference, and interpolated in ``s`` onto the
reference's times.

The region handed on has one of two shapes:

- ``"symmetric"``, the paper's: ``|x - x_ref| <= r`` per axis (``r_minus = r_plus = r``);
- ``"asymmetric"``: ``x_ref - r_minus <= x <= x_ref + r_plus`` per axis, each side its own
  validated increment. Eq. 7's ``r`` is 0 wherever one side fails at the first step, which is
  where a relaxed path lies on the RI bound, though the other side may be free; each side's
  increments were validated on their own, so the box keeps the guarantee the symmetric one has.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from armstone.io.artifact_files import LayerFile, open_npz
from armstone.plan.regions_settings import SHAPES, RegionShape
from armstone.plan.validity import StateValidity

_FORMAT = "armstone.plan.FeasibleRegions/2"
_FORMAT_V1 = "armstone.plan.FeasibleRegions/1"  # symmetric only: no r_minus, r_plus, shape



def region_extents(
    states: np.ndarray,
    validity: StateValidity,
    epsilon_m: float,
    epsilon_rad: float,
    cap_m: float,
    cap_rad: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 7 on each side of each axis.

    Parameters
    ----------
    states : array-like, shape (n, 4)
        Base states ``x, y, theta, s``.
    validity : StateValidity
    epsilon_m, epsilon_rad : float
        Increments along ``x, y`` and along ``theta``.
    cap_m, cap_rad : float
        Largest extent along ``x, y`` and along ``theta``.

    Returns
    -------
    r_plus, r_minus : ndarray, shape (n, 3)
        Largest valid total increment ``N * epsilon`` towards ``+`` and ``-`` of ``x, y, theta``.
    """
    states = np.asarray(states, dtype=float).reshape(-1, 4)
    n = len(states)
    r_plus = np.zeros((n, 3))
    r_minus = np.zeros((n, 3))
    for axis in range(3):
        eps, cap = (epsilon_m, cap_m) if axis < 2 else (epsilon_rad, cap_rad)
        steps = int(np.floor(cap / eps + 1e-9))
        if steps == 0 or n == 0:
            continue
        for sign, out in ((1.0, r_plus), (-1.0, r_minus)):
            probe = np.repeat(states[:, None, :], steps, axis=1)
            probe[:, :, axis] += sign * eps * np.arange(1, steps + 1)[None, :]
            ok = validity.valid_many(probe.reshape(-1, 4)).reshape(n, steps)
            # N = number of leading valid steps
            leading = np.where(ok.all(axis=1), steps, np.argmin(ok, axis=1))
            out[:, axis] = leading * eps
    return r_plus, r_minus


def _interp3(x: np.ndarray, xp: np.ndarray, fp: np.ndarray) -> np.ndarray:
    """Each of the three columns of ``fp`` (k, 3) interpolated from ``xp`` (k,) onto ``x`` (m,)."""
    return np.stack([np.interp(x, xp, fp[:, k]) for k in range(3)], axis=-1)


@dataclass
class FeasibleRegions(LayerFile):
    """Feasible regions of one layer, per node and on the reference's times.

    Attributes
    ----------
    layer : int
    node_s : ndarray, shape (k,)
        ``s`` of the points where Eq. 7 was evaluated (the path's nodes, plus any extra points
        along the reference), increasing.
    node_r : ndarray, shape (k, 3)
        ``r_x, r_y`` (m) and ``r_theta`` (rad) there, symmetric (the smaller side; Eq. 7).
    node_r_plus, node_r_minus : ndarray, shape (k, 3)
        Each side separately (whatever the shape).
    node_is_path_node : ndarray, shape (k,) bool
        True where the point is a node of the base path.
    t_s : ndarray, shape (m,)
        The base reference's times.
    r : ndarray, shape (m, 3)
        Eq. 7's symmetric ``r_x, r_y, r_theta`` interpolated in ``s`` onto ``t_s``.
    r_minus, r_plus : ndarray, shape (m, 3)
        The region's bounds on ``t_s``: ``x_ref - r_minus <= x <= x_ref + r_plus`` per axis.
        ``"asymmetric"``: ``node_r_minus``, ``node_r_plus`` interpolated like ``r``, so never
        smaller than ``r``; ``"symmetric"``: both equal to ``r``.
    shape : {"asymmetric", "symmetric"}
        Which region the bounds describe (see the module doc).
    epsilon : tuple of 2 floats
        Increments used (m, rad).
    cap : tuple of 2 floats
        Caps used (m, rad).
    stats : dict of str to float
    """

    FILE = "regions.npz"
    WHAT = "the feasible regions"

    layer: int
    node_s: np.ndarray
    node_r: np.ndarray
    node_r_plus: np.ndarray
    node_r_minus: np.ndarray
    node_is_path_node: np.ndarray
    t_s: np.ndarray
    r: np.ndarray
    r_minus: np.ndarray
    r_plus: np.ndarray
    shape: RegionShape
    epsilon: tuple[float, float]
    cap: tuple[float, float]
    stats: dict[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.shape not in SHAPES:
            raise ValueError(f"shape is 'asymmetric' or 'symmetric', got {self.shape!r}")
        m = (len(np.asarray(self.t_s)), 3)
        for name in ("r", "r_minus", "r_plus"):
            arr = np.asarray(getattr(self, name), dtype=float)
            if arr.shape != m:
                raise ValueError(f"FeasibleRegions.{name} must have shape {m}, got {arr.shape}")
            setattr(self, name, arr)
        if self.shape == "symmetric" and not (np.array_equal(self.r_minus, self.r)
                                              and np.array_equal(self.r_plus, self.r)):
            raise ValueError("symmetric regions need r_minus == r_plus == r")

    def at(self, t_s: np.ndarray) -> np.ndarray:
        """Eq. 7's symmetric ``r_x, r_y, r_theta`` (n, 3) at times ``t_s`` (n,), linear between samples."""
        return _interp3(np.asarray(t_s, dtype=float), self.t_s, self.r)

    def bounds_at(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The region's bounds ``(r_minus, r_plus)``, each (n, 3), at times ``t_s`` (n,), whatever the shape."""
        t = np.asarray(t_s, dtype=float)
        return _interp3(t, self.t_s, self.r_minus), _interp3(t, self.t_s, self.r_plus)

    def save(self, path: str | Path) -> None:
        with Path(path).open("wb") as f:
            np.savez(
                f,
                format=np.array(_FORMAT),
                layer=np.array(self.layer),
                node_s=self.node_s,
                node_r=self.node_r,
                node_r_plus=self.node_r_plus,
                node_r_minus=self.node_r_minus,
                node_is_path_node=self.node_is_path_node,
                t_s=self.t_s,
                r=self.r,
                r_minus=self.r_minus,
                r_plus=self.r_plus,
                shape=np.array(self.shape),
                epsilon=np.array(self.epsilon),
                cap=np.array(self.cap),
                stats=np.array(json.dumps(self.stats, sort_keys=True)),
            )

    @classmethod
    def load(cls, path: str | Path) -> FeasibleRegions:
        """Read a file written by :meth:`save` (a ``/1`` file, symmetric only, reads as ``"symmetric"``)."""
        with open_npz(path, cls.WHAT) as d:
            fmt = str(d["format"])
            if fmt not in (_FORMAT, _FORMAT_V1):
                raise ValueError(f"{path}: not a {_FORMAT} file")
            r = d["r"]
            old = fmt == _FORMAT_V1
            return cls(
                layer=int(d["layer"]),
                node_s=d["node_s"],
                node_r=d["node_r"],
                node_r_plus=d["node_r_plus"],
                node_r_minus=d["node_r_minus"],
                node_is_path_node=d["node_is_path_node"],
                t_s=d["t_s"],
                r=r,
                r_minus=r if old else d["r_minus"],
                r_plus=r if old else d["r_plus"],
                shape="symmetric" if old else str(d["shape"]),
                epsilon=tuple(float(v) for v in d["epsilon"]),
                cap=tuple(float(v) for v in d["cap"]),
                stats=json.loads(str(d["stats"])),
            )


def feasible_regions(
    layer: int,
    nodes: np.ndarray,
    ref_t_s: np.ndarray,
    ref_s_m: np.ndarray,
    ref_xyyaw: np.ndarray,
    validity: StateValidity,
    epsilon_m: float,
    epsilon_rad: float,
    cap_m: float,
    cap_rad: float,
    extra_spacing_m: float = 0.0,
    shape: RegionShape = "asymmetric",
) -> FeasibleRegions:
    """Eq. 7 at the nodes (and every ``extra_spacing_m`` of ``s`` along the reference), onto its times.

    Parameters
    ----------
    layer : int
    nodes : array-like, shape (k, 4)
        The base path the reference interpolates.
    ref_t_s, ref_s_m : array-like, shape (m,)
        The reference's times and arc lengths.
    ref_xyyaw : array-like, shape (m, 3)
        The reference's poses.
    validity : StateValidity
    epsilon_m, epsilon_rad, cap_m, cap_rad : float
        See :func:`region_extents`.
    extra_spacing_m : float
        Also evaluate at reference points this far apart in ``s``; 0 evaluates at the nodes only
        (the paper).
    shape : {"asymmetric", "symmetric"}
        The region's bounds: each side's own increment, or Eq. 7's smaller side on both (the
        paper). ``node_r`` and ``r`` are Eq. 7's either way.
    """
    if shape not in SHAPES:
        raise ValueError(f"shape is 'asymmetric' or 'symmetric', got {shape!r}")
    nodes = np.asarray(nodes, dtype=float)
    ref_s = np.asarray(ref_s_m, dtype=float)
    ref_pose = np.asarray(ref_xyyaw, dtype=float)
    points = [nodes]
    if extra_spacing_m > 0.0:
        s_extra = np.arange(ref_s[0], ref_s[-1], extra_spacing_m)[1:]
        s_extra = s_extra[~np.isin(np.round(s_extra, 9), np.round(nodes[:, 3], 9))]
        pose = np.stack([np.interp(s_extra, ref_s, ref_pose[:, k]) for k in range(3)], axis=1)
        points.append(np.concatenate([pose, s_extra[:, None]], axis=1))
    is_node = np.concatenate([np.ones(len(nodes), bool)] + [np.zeros(len(p), bool) for p in points[1:]])
    pts = np.concatenate(points, axis=0)
    order = np.argsort(pts[:, 3], kind="stable")
    pts, is_node = pts[order], is_node[order]
    r_plus, r_minus = region_extents(pts, validity, epsilon_m, epsilon_rad, cap_m, cap_rad)
    r_sym = np.minimum(r_plus, r_minus)
    r_ref = _interp3(ref_s, pts[:, 3], r_sym)
    if shape == "asymmetric":
        lo, hi = _interp3(ref_s, pts[:, 3], r_minus), _interp3(ref_s, pts[:, 3], r_plus)
        node_lo, node_hi = r_minus, r_plus
    else:
        lo, hi = r_ref, r_ref.copy()
        node_lo = node_hi = r_sym
    stats = {
        "region_mean_rx_m": float(r_ref[:, 0].mean()),
        "region_mean_ry_m": float(r_ref[:, 1].mean()),
        "region_mean_rtheta_rad": float(r_ref[:, 2].mean()),
        "region_min_rx_m": float(r_ref[:, 0].min()),
        "region_min_ry_m": float(r_ref[:, 1].min()),
        "region_min_rtheta_rad": float(r_ref[:, 2].min()),
        "region_points": float(len(pts)),
        "region_zero_fraction": float(np.mean(np.any(r_sym == 0.0, axis=1))),
        # the bounds handed on (the shape's): the region's full width and where it has none
        "region_mean_width_x_m": float((lo[:, 0] + hi[:, 0]).mean()),
        "region_mean_width_y_m": float((lo[:, 1] + hi[:, 1]).mean()),
        "region_mean_width_theta_rad": float((lo[:, 2] + hi[:, 2]).mean()),
        "region_zero_width_fraction": float(np.mean(np.any((node_lo == 0.0) & (node_hi == 0.0), axis=1))),
    }
    return FeasibleRegions(
        layer=layer,
        node_s=pts[:, 3],
        node_r=r_sym,
        node_r_plus=r_plus,
        node_r_minus=r_minus,
        node_is_path_node=is_node,
        t_s=np.asarray(ref_t_s, dtype=float),
        r=r_ref,
        r_minus=lo,
        r_plus=hi,
        shape=shape,
        epsilon=(float(epsilon_m), float(epsilon_rad)),
        cap=(float(cap_m), float(cap_rad)),
        stats=stats,
    )
