"""Infill patterns drawn in band coordinates ``(u, v)`` (see :mod:`armstone.task.band`).

Each function returns the vertices of one continuous path in ``(u, v)``, shape (k, 2); map them
with :meth:`Band.to_world` after :func:`armstone.task.resample.densify`.

- ``cross_hatch``: the paper's step-like infill (Fig. 7): straight lines across the band, tilted by
  ``tilt_rad`` from the band's normal and ``pitch_m`` apart, joined by steps along the band's edges.
- ``zig_zag``: lines across the band joined apex to apex (a triangle wave).
- ``contour``: passes parallel to the centreline, joined by short steps across the band.
"""

from __future__ import annotations

import math

import numpy as np


#: Most lines a band's pattern may have (chosen here: a 1000 m layer, the longest a task allows,
#: at a 1 mm pitch; more is a mistyped pitch, and drawing it would take all the memory there is).
MAX_LINES = 1_000_000


def _count(length_m: float, step_m: float, closed: bool, span_m: float, even: bool) -> tuple[int, float, float]:
    """Number of lines, their spacing along u and the first one's u."""
    if not length_m / step_m <= MAX_LINES:
        raise ValueError(
            f"the pattern would draw {length_m / step_m:.3g} lines along a {length_m:.4g} m band (at most "
            f"{MAX_LINES:.0e}); raise its pitch_m"
        )
    if closed:
        if even:  # the nearest even count: an even number of lines returns to the start edge
            n = max(2, 2 * int(round(length_m / (2 * step_m))))
        else:
            n = max(2, int(round(length_m / step_m)))
        return n, length_m / n, 0.0
    usable = length_m - span_m
    if usable < 0:
        raise ValueError(f"the band is {length_m * 1000:.0f} mm long, too short for one line of the pattern")
    n = int(math.floor(usable / step_m + 1e-9)) + 1
    du = step_m
    return n, du, span_m / 2 + (usable - (n - 1) * du) / 2


def cross_hatch(
    length_m: float, closed: bool, width_m: float, pitch_m: float, tilt_rad: float
) -> np.ndarray:
    """Step-like cross-hatching.

    Parameters
    ----------
    length_m : float
        Length of the band's centreline, metres.
    closed : bool
        Closed band: the path ends where it starts, with an even number of lines spaced so
        that the pattern closes (within ``pitch / (2 length)`` of ``pitch_m``).
    width_m : float
        Distance across the band between the lines' ends, metres.
    pitch_m : float
        Distance between neighbouring lines, measured square to them, metres.
    tilt_rad : float
        Angle of the lines from the band's normal; its sign sets the direction of the tilt.

    Returns
    -------
    ndarray, shape (k, 2)
        ``(u, v)`` vertices.
    """
    if not (0 < width_m and 0 < pitch_m and abs(tilt_rad) < math.radians(80)):
        raise ValueError("cross-hatch needs positive width and pitch and |tilt| < 80 deg")
    du_line = pitch_m / math.cos(tilt_rad)
    lean = 0.5 * width_m * math.tan(tilt_rad)  # u offset of the v = +w/2 end from the line's centre
    n, du, u0 = _count(length_m, du_line, closed, 2 * abs(lean), even=True)
    uc = u0 + du * np.arange(n)
    lo = np.stack([uc - lean, np.full(n, -width_m / 2)], axis=1)
    hi = np.stack([uc + lean, np.full(n, width_m / 2)], axis=1)
    # even lines go up (lo -> hi), odd lines come down; steps join them along the edges
    first = np.where((np.arange(n) % 2 == 0)[:, None], lo, hi)
    second = np.where((np.arange(n) % 2 == 0)[:, None], hi, lo)
    path = np.empty((2 * n, 2))
    path[0::2] = first
    path[1::2] = second
    if closed:
        path = np.vstack([path, path[:1] + [length_m, 0.0]])
    return path


def zig_zag(length_m: float, closed: bool, width_m: float, pitch_m: float, phase: int = 0) -> np.ndarray:
    """A triangle wave across the band: apexes alternate edges, ``pitch_m`` apart along ``u``.

    ``phase = 1`` swaps the edges (the mirrored pattern, for alternating layers).
    """
    if not (0 < width_m and 0 < pitch_m):
        raise ValueError("zig-zag needs positive width and pitch")
    n, du, u0 = _count(length_m, pitch_m, closed, 0.0, even=True)
    u = u0 + du * np.arange(n)
    side = ((np.arange(n) + phase) % 2) * 2 - 1
    path = np.stack([u, side * width_m / 2], axis=1)
    if closed:
        path = np.vstack([path, path[:1] + [length_m, 0.0]])
    return path


def contour(length_m: float, closed: bool, width_m: float, passes: int) -> np.ndarray:
    """``passes`` lines parallel to the centreline, evenly spread over the band's width.

    One pass follows the centreline itself. An open band is covered back and forth; a closed one
    loop after loop, each loop joined to the next by a step across the band.
    """
    if passes < 1:
        raise ValueError("contour needs at least one pass")
    vs = np.zeros(1) if passes == 1 else np.linspace(-width_m / 2, width_m / 2, passes)
    pts: list[list[float]] = []
    for k, v in enumerate(vs):
        if closed:
            u0 = k * length_m
            pts += [[u0, v], [u0 + length_m, v]]
        else:
            ends = (0.0, length_m) if k % 2 == 0 else (length_m, 0.0)
            pts += [[ends[0], v], [ends[1], v]]
    return np.asarray(pts, dtype=float)
