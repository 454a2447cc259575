"""Parametric outlines: the curve a print band follows, as a dense 2-D polyline in the task frame.

Every builder returns an :class:`Outline`. Curved pieces are sampled finely (``max_step_m``); the
corners of polylines stay sharp here and are rounded by :func:`armstone.task.band.fillet`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from armstone.task.resample import arc_length

#: Most samples an outline may have (chosen here: 1 km of outline at the 1 mm step; a longer one is
#: a mistyped number, and sampling it would take all the memory there is).
MAX_SAMPLES = 1_000_000


def _check_samples(n: float, what: str, length_m: float) -> int:
    if not math.isfinite(n) or n > MAX_SAMPLES:
        raise ValueError(f"the {what} is {length_m:.4g} m long, beyond any print (at most {MAX_SAMPLES // 1000} km of outline)")
    return int(n)


@dataclass(frozen=True)
class Outline:
    """A planar curve.

    Attributes
    ----------
    points : ndarray, shape (m, 2)
        Vertices in the task frame, metres. A closed outline does not repeat its first vertex.
    closed : bool
        The curve returns to its first vertex.
    """

    points: np.ndarray
    closed: bool

    @property
    def length_m(self) -> float:
        pts = np.vstack([self.points, self.points[:1]]) if self.closed else self.points
        return float(arc_length(pts)[-1])

    def start(self) -> np.ndarray:
        return self.points[0]

    def end(self) -> np.ndarray:
        return self.points[0] if self.closed else self.points[-1]


def _dedupe(points: np.ndarray, closed: bool, tol: float = 1e-9) -> np.ndarray:
    keep = np.concatenate([[True], np.linalg.norm(np.diff(points, axis=0), axis=1) > tol])
    points = points[keep]
    if closed and len(points) > 1 and np.linalg.norm(points[-1] - points[0]) <= tol:
        points = points[:-1]
    return points


def polyline(points: Sequence[Sequence[float]], closed: bool = False) -> Outline:
    """Straight segments through ``points`` (shape (m, 2), metres)."""
    pts = _dedupe(np.asarray(points, dtype=float).reshape(-1, 2), closed)
    if len(pts) < (3 if closed else 2):
        raise ValueError(f"a {'closed' if closed else 'open'} polyline needs at least {3 if closed else 2} distinct points")
    return Outline(pts, closed)


def arc(
    centre_m: Sequence[float], radius_m: float, start_rad: float, sweep_rad: float, max_step_m: float = 1e-3
) -> Outline:
    """A circular arc; a sweep of +-2 pi gives a closed circle.

    Parameters
    ----------
    centre_m : (2,)
    radius_m : float
    start_rad : float
        Angle of the first point from +x, radians.
    sweep_rad : float
        Signed sweep (positive: counter-clockwise), radians.
    max_step_m : float
        Longest chord between samples, metres.
    """
    if radius_m <= 0 or sweep_rad == 0:
        raise ValueError("an arc needs a positive radius and a non-zero sweep")
    closed = abs(abs(sweep_rad) - 2 * math.pi) < 1e-12
    n = max(8, _check_samples(math.ceil(abs(sweep_rad) * radius_m / max_step_m), "arc", abs(sweep_rad) * radius_m))
    ang = start_rad + sweep_rad * np.arange(n + (0 if closed else 1)) / n
    pts = np.asarray(centre_m, dtype=float) + radius_m * np.stack([np.cos(ang), np.sin(ang)], axis=1)
    return Outline(pts, closed)


def sine(
    length_m: float, amplitude_m: float, periods: float, phase_rad: float = 0.0, max_step_m: float = 1e-3
) -> Outline:
    """``y = A sin(2 pi periods (x + L/2) / L + phase)`` for ``x`` from ``-L/2`` to ``L/2`` (left to right).

    Sampled so that no chord exceeds ``max_step_m``.
    """
    if length_m <= 0 or periods <= 0:
        raise ValueError("a sine needs a positive length and number of periods")
    k = 2 * math.pi * periods / length_m
    # arc length per unit x is at most sqrt(1 + (A k)^2)
    span = length_m * math.sqrt(1 + (amplitude_m * k) ** 2)
    n = _check_samples(math.ceil(span / max_step_m), "sine", span)
    x = np.linspace(-length_m / 2, length_m / 2, n + 1)
    y = amplitude_m * np.sin(k * (x + length_m / 2) + phase_rad)
    return Outline(np.stack([x, y], axis=1), False)


def bowtie(
    size_m: Sequence[float],
    waist_height_m: float,
    knot_size_m: Sequence[float] = (0.0, 0.0),
) -> Outline:
    """A bowtie: two wings tapering from the ends to a waist, optionally joined by a central knot.

    The outline is the closed polygon (counter-clockwise, starting at the middle of the left
    end, heading down) through the wing tips ``(+-X/2, +-Y/2)``, the waist ``(+-k/2, +-w/2)``
    and, when the knot is taller than the waist, the knot's corners ``(+-k/2, +-h/2)``:
    outside corners at the wing tips and the knot, inside corners where the wings meet the knot.

    Parameters
    ----------
    size_m : (2,)
        ``(X, Y)``: overall extent of the outline, metres.
    waist_height_m : float
        ``w``: height of the wings where they meet the knot (or each other), metres.
    knot_size_m : (2,)
        ``(k, h)``: width and height of the central knot, metres. ``k = 0`` gives the plain
        six-sided bowtie whose wings meet at the waist.
    """
    big_x, big_y = (float(v) for v in size_m)
    k, h = (float(v) for v in knot_size_m)
    w = float(waist_height_m)
    if not (0 < w < big_y and big_x > 0):
        raise ValueError("a bowtie needs 0 < waist height < height and a positive width")
    if not (0 <= k < big_x) or (k > 0 and not (w <= h < big_y + 1e-12)):
        raise ValueError("the knot must be narrower than the bowtie and between the waist and the full height")
    hx, hy, hk, hw, hh = big_x / 2, big_y / 2, k / 2, w / 2, h / 2
    # counter-clockwise from the middle of the left end, going down it
    lower = [(-hx, 0.0), (-hx, -hy), (-hk, -hw)]
    if k > 0:
        lower += [(-hk, -hh), (hk, -hh), (hk, -hw)] if h > w else [(hk, -hw)]
    lower += [(hx, -hy), (hx, hy)]
    upper = [(hk, hw)]
    if k > 0:
        upper += [(hk, hh), (-hk, hh), (-hk, hw)] if h > w else [(-hk, hw)]
    upper += [(-hx, hy)]
    return polyline(lower + upper, closed=True)


def compose(parts: Sequence[Outline], closed: bool, tol_m: float = 1e-3) -> Outline:
    """Chain open outlines end to start into one curve.

    Parameters
    ----------
    parts : sequence of Outline
        Open outlines; each must start within ``tol_m`` of where the previous one ends.
    closed : bool
        The composed curve closes: the last part must end within ``tol_m`` of the first start.

    Raises
    ------
    ValueError
        ``"part i ..."`` naming the first part that does not connect.
    """
    if not parts:
        raise ValueError("compose needs at least one part")
    pieces = []
    for i, part in enumerate(parts):
        if part.closed:
            raise ValueError(f"part {i} is closed; only open outlines can be chained")
        if i > 0:
            gap = float(np.linalg.norm(part.start() - pieces[-1][-1]))
            if gap > tol_m:
                raise ValueError(
                    f"part {i} starts {gap * 1000:.1f} mm from where part {i - 1} ends "
                    f"({pieces[-1][-1].round(4).tolist()} vs {part.start().round(4).tolist()})"
                )
            pieces.append(part.points[1:])
        else:
            pieces.append(part.points)
    pts = np.concatenate(pieces)
    if closed:
        gap = float(np.linalg.norm(pts[-1] - pts[0]))
        if gap > tol_m:
            raise ValueError(f"the last part ends {gap * 1000:.1f} mm from the first start; it does not close")
    return Outline(_dedupe(pts, closed, tol=1e-9), closed)


def transformed(outline: Outline, xy_m: Sequence[float] = (0.0, 0.0), yaw_rad: float = 0.0) -> Outline:
    """The outline rotated by ``yaw_rad`` about the origin, then moved by ``xy_m``."""
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    rot = np.array([[c, -s], [s, c]])
    return Outline(outline.points @ rot.T + np.asarray(xy_m, dtype=float), outline.closed)
