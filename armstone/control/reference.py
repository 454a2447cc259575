"""The reference the MPC tracks, built from plain arrays and sampled at the horizon's nodes.

Three time series on the task layer's clock: the end-effector path (position and orientation),
the base reference ``(x, y, yaw)`` and the feasible regions (paper Sec. IV-B, Eqs. 7-8) as two
bounds per axis, ``x_ref - r_minus <= x <= x_ref + r_plus`` (Eq. 8's symmetric ``|x - x_ref| <= r``
is ``r_minus = r_plus = r``). Positions, the base pose and the bounds are interpolated linearly (yaw
after unwrapping), orientations by slerp; outside a series' time span its end value is held, so a
horizon that runs past the end of a layer sees the robot asked to stay at the last pose.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from armstone.control.settings import RegionFrame
from armstone.errors import InputError
from armstone.robot.rotations import matrix_from_quat_wxyz


def _check_series(t: np.ndarray, values: np.ndarray, width: int, name: str) -> tuple[np.ndarray, np.ndarray]:
    t = np.asarray(t, dtype=np.float64)
    v = np.asarray(values, dtype=np.float64)
    if t.ndim != 1 or t.shape[0] < 1:
        raise ValueError(f"{name}: times must have shape (m,) with m >= 1, got {t.shape}")
    if v.shape != (t.shape[0], width):
        raise ValueError(f"{name}: values must have shape ({t.shape[0]}, {width}), got {v.shape}")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(v))):
        raise InputError(f"{name}: the reference contains NaN or infinite values")
    if np.any(np.diff(t) < 0):
        raise InputError(f"{name}: times must be non-decreasing")
    return t, v


class _Series:
    """A time series prepared for fast interpolation: its intervals' inverse lengths cached."""

    def __init__(self, t: np.ndarray, v: np.ndarray) -> None:
        self.t, self.v = t, v
        span = np.diff(t)
        self.inv_span = np.where(span > 0, 1.0 / np.where(span > 0, span, 1.0), 0.0)
        self.dv = np.diff(v, axis=0)

    def bracket(self, tq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Index ``i`` of each query's interval ``[t[i], t[i+1]]`` and the weight of ``t[i+1]``."""
        if self.t.shape[0] == 1:
            return np.zeros(tq.shape, dtype=np.intp), np.zeros(tq.shape)
        i = np.searchsorted(self.t, tq, side="right") - 1
        np.clip(i, 0, self.t.shape[0] - 2, out=i)
        w = (tq - self.t[i]) * self.inv_span[i]
        return i, np.clip(w, 0.0, 1.0, out=w)

    def lerp(self, tq: np.ndarray, bracket: tuple[np.ndarray, np.ndarray] | None = None,
             compiled: bool = False) -> np.ndarray:
        if self.t.shape[0] == 1:
            return np.repeat(self.v, tq.shape[0], axis=0)
        if compiled:  # the same bracket and weights, in one compiled call (armstone.control.kernels)
            from armstone.control.kernels import lerp_series

            return lerp_series(self.t, self.inv_span, self.v, self.dv, tq)
        i, w = self.bracket(tq) if bracket is None else bracket
        return self.v[i] + w[:, None] * self.dv[i]

    def slerp(self, tq: np.ndarray, bracket: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
        """Spherical interpolation of unit quaternions (the shorter arc)."""
        if self.t.shape[0] == 1:
            return np.repeat(self.v, tq.shape[0], axis=0)
        i, w = self.bracket(tq) if bracket is None else bracket
        q0, q1 = self.v[i], self.v[i + 1]
        d = np.sum(q0 * q1, axis=-1)
        q1 = np.where(d[:, None] < 0, -q1, q1)
        theta = np.arccos(np.clip(np.abs(d), -1.0, 1.0))
        small = theta < 1e-6
        sin_t = np.where(small, 1.0, np.sin(theta))
        a = np.where(small, 1.0 - w, np.sin((1.0 - w) * theta) / sin_t)
        b = np.where(small, w, np.sin(w * theta) / sin_t)
        out = a[:, None] * q0 + b[:, None] * q1
        return out / np.linalg.norm(out, axis=-1, keepdims=True)


@dataclass(frozen=True)
class ReferenceSample:
    """The reference at the horizon's nodes.

    Attributes
    ----------
    t_s : ndarray, shape (m,)
    ee_xyz_m : ndarray, shape (m, 3)
    ee_quat_wxyz : ndarray, shape (m, 4)
    base_xyyaw : ndarray, shape (m, 3) or None
        Yaw unwrapped, rad.
    regions_r_minus, regions_r_plus : ndarray, shape (m, 3) or None
        The region's bounds below and above the reference per axis ``(x m, y m, theta rad)``:
        ``-r_minus <= e <= r_plus`` with ``e`` the base error in ``region_frame``.
    region_frame : {"world", "reference"}
        Frame of the regions' x and y bounds (see :class:`MPCReference`).
    ee_R : ndarray, shape (m, 3, 3)
        ``ee_quat_wxyz`` as rotation matrices.
    regions_symmetric : bool
        ``r_minus == r_plus`` everywhere in the reference (not just at these nodes).
    """

    t_s: np.ndarray
    ee_xyz_m: np.ndarray
    ee_quat_wxyz: np.ndarray
    base_xyyaw: np.ndarray | None
    regions_r_minus: np.ndarray | None
    regions_r_plus: np.ndarray | None = None
    region_frame: RegionFrame = "world"
    ee_R: np.ndarray | None = None
    regions_symmetric: bool = True

    def __post_init__(self) -> None:
        if self.ee_R is None:
            object.__setattr__(self, "ee_R", matrix_from_quat_wxyz(self.ee_quat_wxyz))


@dataclass(frozen=True)
class MPCReference:
    """End-effector path, base reference and feasible regions as time series.

    Build it with :meth:`from_arrays`. ``region_frame`` says in which frame the regions' x and y
    bounds are measured: ``"world"`` (Eq. 7 perturbs ``(x +- n eps, y, theta)``, the world axes,
    and :mod:`armstone.plan.regions` gives its two sides along them) or ``"reference"`` (along the
    reference base pose's own x and y axes; the bounds are then read as given, along those axes).
    """

    t_ee_s: np.ndarray
    ee_xyz_m: np.ndarray
    ee_quat_wxyz: np.ndarray
    t_base_s: np.ndarray | None = None
    base_xyyaw: np.ndarray | None = None
    t_regions_s: np.ndarray | None = None
    regions_r_minus: np.ndarray | None = None
    regions_r_plus: np.ndarray | None = None
    region_frame: RegionFrame = "world"
    _ee: _Series = field(init=False, repr=False, compare=False)
    _quat: _Series = field(init=False, repr=False, compare=False)
    _R_const: np.ndarray | None = field(init=False, repr=False, compare=False)
    _base: _Series | None = field(init=False, repr=False, compare=False)
    _regions: _Series | None = field(init=False, repr=False, compare=False)
    _shared_clock: bool = field(init=False, repr=False, compare=False)
    _symmetric: bool = field(init=False, repr=False, compare=False)
    _constant_rows: dict = field(init=False, repr=False, compare=False)  # m -> the constant orientation's rows

    def __post_init__(self) -> None:
        put = object.__setattr__
        put(self, "_constant_rows", {})
        put(self, "_ee", _Series(self.t_ee_s, self.ee_xyz_m))
        put(self, "_quat", _Series(self.t_ee_s, self.ee_quat_wxyz))
        q = self.ee_quat_wxyz
        constant = bool(np.all(np.abs(q - q[0]) < 1e-12))
        put(self, "_R_const", matrix_from_quat_wxyz(q[0]) if constant else None)
        put(self, "_base", None if self.t_base_s is None else _Series(self.t_base_s, self.base_xyyaw))
        has_regions = self.t_regions_s is not None
        put(self, "_regions", None if not has_regions else
            _Series(self.t_regions_s, np.concatenate([self.regions_r_minus, self.regions_r_plus], axis=1)))
        put(self, "_symmetric", not has_regions or bool(np.array_equal(self.regions_r_minus, self.regions_r_plus)))
        put(
            self,
            "_shared_clock",
            self.t_base_s is not None
            and self.t_regions_s is not None
            and self.t_base_s.shape == self.t_regions_s.shape
            and bool(np.array_equal(self.t_base_s, self.t_regions_s)),
        )

    @classmethod
    def from_arrays(
        cls,
        t_ee_s: np.ndarray,
        ee_xyz_m: np.ndarray,
        ee_quat_wxyz: np.ndarray,
        t_base_s: np.ndarray | None = None,
        base_xyyaw: np.ndarray | None = None,
        t_regions_s: np.ndarray | None = None,
        regions_r: np.ndarray | None = None,
        region_frame: RegionFrame = "world",
        regions_r_minus: np.ndarray | None = None,
        regions_r_plus: np.ndarray | None = None,
    ) -> MPCReference:
        """Validate and store the series.

        The regions come either symmetric, as ``regions_r`` (Eq. 7-8: ``|e| <= r``), or as two
        bounds ``regions_r_minus`` and ``regions_r_plus`` (``-r_minus <= e <= r_plus``), on the
        times ``t_regions_s``.

        Parameters
        ----------
        t_ee_s : ndarray, shape (n,)
            Times of the end-effector samples (the task layer's ``t_s``), s, non-decreasing.
        ee_xyz_m : ndarray, shape (n, 3)
            Nozzle tip positions in the world, m.
        ee_quat_wxyz : ndarray, shape (n, 4)
            Nozzle orientations ``(w, x, y, z)`` in the world (normalised here).
        t_base_s : ndarray, shape (m,), optional
            Times of the base reference (``BaseReference.t_s``), s.
        base_xyyaw : ndarray, shape (m, 3), optional
            Base reference ``(x, y, yaw)``, m and rad (unwrapped here).
        t_regions_s : ndarray, shape (k,), optional
            Times of the regions (``FeasibleRegions.t_s``), s.
        regions_r : ndarray, shape (k, 3), optional
            Symmetric half-widths ``(r_x, r_y, r_theta)``, m, m, rad; non-negative.
        region_frame : {"world", "reference"}
        regions_r_minus, regions_r_plus : ndarray, shape (k, 3), optional
            Bounds below and above the reference, m, m, rad; non-negative; give both (and not
            ``regions_r``).

        Raises
        ------
        ValueError
            On a shape mismatch (naming the shape received).
        InputError
            On non-finite values, decreasing times or negative regions.
        """
        t_ee, xyz = _check_series(t_ee_s, ee_xyz_m, 3, "end-effector path")
        _, quat = _check_series(t_ee_s, ee_quat_wxyz, 4, "end-effector orientation")
        norm = np.linalg.norm(quat, axis=-1, keepdims=True)
        if np.any(norm < 1e-9):
            raise InputError("end-effector orientation: a quaternion has zero norm")
        quat = quat / norm
        tb = b = tr = None
        if (t_base_s is None) != (base_xyyaw is None):
            raise ValueError("give both t_base_s and base_xyyaw, or neither")
        if t_base_s is not None:
            tb, b = _check_series(t_base_s, base_xyyaw, 3, "base reference")
            b = b.copy()
            b[:, 2] = np.unwrap(b[:, 2])
        r_lo = r_hi = None
        if (regions_r_minus is None) != (regions_r_plus is None):
            raise ValueError("give both regions_r_minus and regions_r_plus, or neither")
        if regions_r is not None and regions_r_minus is not None:
            raise ValueError("give the regions as regions_r (symmetric) or as regions_r_minus and regions_r_plus, "
                             "not both")
        given = regions_r is not None or regions_r_minus is not None
        if (t_regions_s is None) == given:
            raise ValueError("give t_regions_s with regions_r (or regions_r_minus and regions_r_plus), or none of them")
        if t_regions_s is not None:
            if regions_r is not None:
                tr, r_lo = _check_series(t_regions_s, regions_r, 3, "feasible regions")
                r_hi = r_lo
            else:
                tr, r_lo = _check_series(t_regions_s, regions_r_minus, 3, "feasible regions (r_minus)")
                _, r_hi = _check_series(t_regions_s, regions_r_plus, 3, "feasible regions (r_plus)")
            if np.any(r_lo < 0) or np.any(r_hi < 0):
                raise InputError("feasible regions: bounds r (r_minus, r_plus) must be >= 0")
        if region_frame not in ("world", "reference"):
            raise ValueError(f"region_frame is 'world' or 'reference', got {region_frame!r}")
        return cls(t_ee, xyz, quat, tb, b, tr, r_lo, r_hi, region_frame)

    @property
    def regions_symmetric(self) -> bool:
        """The bounds are equal on both sides everywhere (or there are no regions)."""
        return self._symmetric

    @property
    def t_end_s(self) -> float:
        """Last time of the end-effector path, s."""
        return float(self.t_ee_s[-1])

    def sample(self, t_s: np.ndarray, compiled: bool = False) -> ReferenceSample:
        """The reference at times ``t_s`` (shape (m,)), interpolated as described above; with
        ``compiled`` the linear interpolations run in a compiled kernel (the same values)."""
        tq = np.asarray(t_s, dtype=np.float64)
        if compiled and self._R_const is not None:
            base = regions = None
            if self._base is not None:
                base = self._base.lerp(tq, compiled=True)
            if self._regions is not None:
                regions = self._regions.lerp(tq, compiled=True)
            m = tq.shape[0]
            rows = self._constant_rows.get(m)
            if rows is None:  # read-only views, the same each update of a horizon's length
                rows = self._constant_rows[m] = (np.broadcast_to(self.ee_quat_wxyz[0], (m, 4)),
                                                 np.broadcast_to(self._R_const, (m, 3, 3)))
            return ReferenceSample(
                t_s=tq, ee_xyz_m=self._ee.lerp(tq, compiled=True), ee_quat_wxyz=rows[0], base_xyyaw=base,
                regions_r_minus=None if regions is None else regions[:, :3],
                regions_r_plus=None if regions is None else regions[:, 3:], region_frame=self.region_frame,
                ee_R=rows[1], regions_symmetric=self._symmetric)
        br = self._ee.bracket(tq)
        xyz = self._ee.lerp(tq, br)
        if self._R_const is not None:
            quat = np.broadcast_to(self.ee_quat_wxyz[0], (tq.shape[0], 4))
            ee_R = np.broadcast_to(self._R_const, (tq.shape[0], 3, 3))
        else:
            quat = self._quat.slerp(tq, br)
            ee_R = matrix_from_quat_wxyz(quat)
        base = regions = None
        if self._base is not None:
            bb = self._base.bracket(tq)
            base = self._base.lerp(tq, bb)
            if self._regions is not None:
                regions = self._regions.lerp(tq, bb if self._shared_clock else None)
        elif self._regions is not None:
            regions = self._regions.lerp(tq)
        return ReferenceSample(
            t_s=tq,
            ee_xyz_m=xyz,
            ee_quat_wxyz=quat,
            base_xyyaw=base,
            regions_r_minus=None if regions is None else regions[:, :3],
            regions_r_plus=None if regions is None else regions[:, 3:],
            region_frame=self.region_frame,
            ee_R=ee_R,
            regions_symmetric=self._symmetric,
        )
