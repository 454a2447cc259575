"""A band of constant width along a centreline, and the coordinates ``(u, v)`` that span it.

``u`` is arc length along the centreline, ``v`` the signed offset to its left; the point is
``c(u) + v n(u)``. Infill patterns are drawn in ``(u, v)`` and mapped to the world here. The map is
exact for a polyline centreline (normals at vertices are mitred so every offset curve is the
polyline's parallel); sharp corners are first rounded by :func:`fillet` so that the band's inner
edge does not fold.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from armstone.task.outline import Outline
from armstone.task.resample import arc_length


class BandError(ValueError):
    """The band cannot follow the centreline (a turn too tight); ``xy`` locates the problem."""

    def __init__(self, message: str, xy: np.ndarray) -> None:
        super().__init__(message)
        self.xy = np.asarray(xy, dtype=float)


def _turns(points: np.ndarray, closed: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Unit directions of segments, their lengths and the signed turn at each interior vertex."""
    pts = np.vstack([points, points[:1]]) if closed else points
    d = np.diff(pts, axis=0)
    lengths = np.linalg.norm(d, axis=1)
    t = d / lengths[:, None]
    if closed:
        t_in, t_out = np.roll(t, 1, axis=0), t
    else:
        t_in, t_out = t[:-1], t[1:]
    cross = t_in[:, 0] * t_out[:, 1] - t_in[:, 1] * t_out[:, 0]
    dot = np.sum(t_in * t_out, axis=1)
    return t, lengths, np.arctan2(cross, dot)


@dataclass(frozen=True)
class CornerReport:
    """How the corners of one outline were rounded.

    Attributes
    ----------
    corners : int
        Vertices that turn by more than one arc step (the rest are a densely sampled curve).
    reduced : int
        Corners rounded with less than the configured radius (no room for it).
    min_radius_m : float
        Smallest radius used, metres (``inf`` when there is no corner).
    tight_xy : ndarray, shape (k, 2)
        Corners that would need less than the minimum radius, where they are.
    tight_convex : ndarray of bool, shape (k,)
        Whether each of those turns left (convex for a counter-clockwise outline).
    """

    corners: int
    reduced: int
    min_radius_m: float
    tight_xy: np.ndarray
    tight_convex: np.ndarray


def _fitted_trims(want: np.ndarray, lengths: np.ndarray, closed: bool) -> np.ndarray:
    """Largest trims ``<= want`` whose two ends fit on every segment.

    A segment that is too short scales the trims at both its ends down until they fill it; the
    slack left where a corner was held back by its other segment is then shared out again (half
    to each end, a few rounds), so a corner is never cut more than its neighbours force.
    """

    def ends(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:  # trims at the start and end of each segment
        if closed:
            return t, np.roll(t, -1)
        tr = np.concatenate([[0.0], t, [0.0]])
        return tr[:-1], tr[1:]

    def seg_of(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:  # per vertex: its incoming, outgoing segment
        if closed:
            return np.roll(v, 1), v
        return v[:-1], v[1:]

    a, b = ends(want)
    need = a + b
    scale = np.where(need > lengths, lengths / np.maximum(need, 1e-300), 1.0)
    s_in, s_out = seg_of(scale)
    trim = want * np.minimum(s_in, s_out)
    for _ in range(8):
        a, b = ends(trim)
        slack = np.maximum(lengths - a - b, 0.0)
        g_in, g_out = seg_of(slack / 2)
        grown = np.minimum(want, trim + np.minimum(g_in, g_out))
        if np.allclose(grown, trim, rtol=0, atol=1e-12):
            break
        trim = grown
    return trim


def round_corners(
    outline: Outline, radius_m: float, tol_m: float = 1e-5, min_radius_m: float | None = None
) -> tuple[Outline, CornerReport]:
    """Round every corner of a polyline with a circular arc of ``radius_m``, or less where it must.

    Vertices that turn by less than one arc step (the chord tolerance ``tol_m`` at this radius)
    are left as they are; densely sampled curves pass through unchanged. Where two corners are
    too close for ``radius_m``, each gets the largest radius that fits (:func:`_fitted_trims`).

    Parameters
    ----------
    outline : Outline
    radius_m : float
        Fillet radius, metres.
    tol_m : float
        Largest distance between the sampled arc and the true one, metres.
    min_radius_m : float, optional
        Smallest radius allowed. ``None``: the configured radius or nothing (a corner without room
        for it raises). Corners that would need less are rounded as far as they fit and listed in
        the report's ``tight_xy``; the caller decides what to do with them.

    Returns
    -------
    Outline, CornerReport

    Raises
    ------
    BandError
        Only when ``min_radius_m`` is None: two neighbouring fillets do not fit on the segment
        between them.
    """
    empty = CornerReport(0, 0, math.inf, np.zeros((0, 2)), np.zeros(0, dtype=bool))
    if radius_m <= 0:
        return outline, empty
    pts = outline.points
    closed = outline.closed
    t, lengths, turn = _turns(pts, closed)
    step = max(2.0 * math.acos(max(-1.0, 1.0 - tol_m / radius_m)), 1e-9)  # a huge radius: any real turn
    vidx = np.arange(len(pts)) if closed else np.arange(1, len(pts) - 1)
    do = np.abs(turn) >= step
    half_tan = np.tan(np.abs(turn) / 2.0)
    want = np.where(do, radius_m * half_tan, 0.0)
    if min_radius_m is None:
        if closed:
            need = want + np.roll(want, -1)  # segment j runs from vertex j to j+1
        else:
            tr = np.concatenate([[0.0], want, [0.0]])
            need = tr[:-1] + tr[1:]
        bad = np.flatnonzero(need > lengths + 1e-12)
        if len(bad):
            j = int(bad[0])
            raise BandError(
                f"corners too close for a {radius_m * 1000:.1f} mm fillet: a {lengths[j] * 1000:.1f} mm "
                f"segment needs {need[j] * 1000:.1f} mm",
                pts[j],
            )
        trim = want
    else:
        trim = _fitted_trims(want, lengths, closed)
    radius = np.where(do, trim / np.where(do, half_tan, 1.0), math.inf)
    reduced = do & (radius < radius_m * (1 - 1e-9))
    tight = do & (radius < (min_radius_m or 0.0) * (1 - 1e-9))
    report = CornerReport(
        corners=int(do.sum()),
        reduced=int(reduced.sum()),
        min_radius_m=float(radius[do].min()) if do.any() else math.inf,
        tight_xy=pts[vidx[tight]],
        tight_convex=turn[tight] > 0,
    )
    out: list[np.ndarray] = [] if closed else [pts[:1]]
    for k, vi in enumerate(vidx):
        if not do[k] or trim[k] <= 1e-12:
            out.append(pts[vi : vi + 1])
            continue
        r = float(radius[k])
        t_in = t[(vi - 1) % len(t)]
        a = pts[vi] - trim[k] * t_in
        sgn = 1.0 if turn[k] > 0 else -1.0
        normal_in = sgn * np.array([-t_in[1], t_in[0]])
        centre = a + r * normal_in
        arc_step = max(2.0 * math.acos(max(-1.0, 1.0 - tol_m / r)), 1e-9)
        n_arc = int(math.ceil(abs(turn[k]) / arc_step))
        ang0 = math.atan2(a[1] - centre[1], a[0] - centre[0])
        ang = ang0 + turn[k] * np.arange(n_arc + 1) / n_arc
        out.append(centre + r * np.stack([np.cos(ang), np.sin(ang)], axis=1))
    if not closed:
        out.append(pts[-1:])
    new = np.concatenate(out)
    keep = np.concatenate([[True], np.linalg.norm(np.diff(new, axis=0), axis=1) > 1e-12])
    new = new[keep]
    if closed and np.linalg.norm(new[-1] - new[0]) < 1e-12:
        new = new[:-1]
    return Outline(new, closed), report


def fillet(outline: Outline, radius_m: float, tol_m: float = 1e-5) -> Outline:
    """Round every corner of a polyline with a circular arc of ``radius_m`` (no less).

    Raises
    ------
    BandError
        When two neighbouring fillets do not fit on the segment between them.
    """
    return round_corners(outline, radius_m, tol_m)[0]


@dataclass(frozen=True)
class Band:
    """Band coordinates along a centreline.

    Attributes
    ----------
    centre : ndarray, shape (m, 2)
        Centreline vertices (a closed one repeats its first vertex at the end).
    u : ndarray, shape (m,)
        Arc length at each vertex.
    normal : ndarray, shape (m, 2)
        Mitred left normal at each vertex: ``centre + v * normal`` is the offset polyline at ``v``.
    closed : bool
    """

    centre: np.ndarray
    u: np.ndarray
    normal: np.ndarray
    closed: bool

    @property
    def length_m(self) -> float:
        return float(self.u[-1])

    @classmethod
    def along(cls, outline: Outline) -> Band:
        """Band coordinates along ``outline`` (use :func:`fillet` first for sharp corners)."""
        pts = outline.points
        closed = outline.closed
        t, _, turn = _turns(pts, closed)
        left = np.stack([-t[:, 1], t[:, 0]], axis=1)
        if closed:
            n_in, n_out = np.roll(left, 1, axis=0), left
            bis = n_in + n_out
            normal = bis / np.sum(bis * n_out, axis=1)[:, None]  # |normal . n_out| = 1: mitre
            centre = np.vstack([pts, pts[:1]])
            normal = np.vstack([normal, normal[:1]])
        else:
            bis = left[:-1] + left[1:]
            inner = bis / np.sum(bis * left[1:], axis=1)[:, None]
            normal = np.vstack([left[:1], inner, left[-1:]])
            centre = pts
        if np.any(np.abs(turn) > math.radians(170)):
            i = int(np.argmax(np.abs(turn)))
            raise BandError("the centreline doubles back on itself", pts[i])
        return cls(centre=centre, u=arc_length(centre), normal=normal, closed=closed)

    def folds(self, half_width_m: float) -> np.ndarray:
        """Indices of centreline segments whose offset at ``+-half_width_m`` reverses (the band folds)."""
        d = np.diff(self.centre, axis=0)
        bad = np.zeros(len(d), dtype=bool)
        for v in (-half_width_m, half_width_m):
            off = self.centre + v * self.normal
            bad |= np.sum(np.diff(off, axis=0) * d, axis=1) <= 0.0
        return np.flatnonzero(bad)

    def check(self, half_width_m: float) -> None:
        """Raise :class:`BandError` if a band of this half-width folds anywhere."""
        bad = self.folds(half_width_m)
        if len(bad):
            raise BandError(
                f"the outline turns tighter than the band's half-width ({half_width_m * 1000:.1f} mm)",
                self.centre[int(bad[0])],
            )

    def to_world(self, uv: np.ndarray) -> np.ndarray:
        """Map band coordinates to the plane.

        Parameters
        ----------
        uv : ndarray, shape (k, 2)
            ``u`` (wrapped onto ``[0, length)`` for a closed band) and ``v``, metres.

        Returns
        -------
        ndarray, shape (k, 2)
        """
        u = np.asarray(uv[:, 0], dtype=float)
        if self.closed:
            u = np.mod(u, self.u[-1])
        i = np.clip(np.searchsorted(self.u, u, side="right") - 1, 0, len(self.u) - 2)
        du = self.u[i + 1] - self.u[i]
        f = ((u - self.u[i]) / du)[:, None]
        c = self.centre[i] * (1 - f) + self.centre[i + 1] * f
        n = self.normal[i] * (1 - f) + self.normal[i + 1] * f
        return c + uv[:, 1:2] * n
