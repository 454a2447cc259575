"""Time-matched end-effector errors: ``p_ref(t)`` against ``p_true(t)`` at the same instant.

This is the paper's "mean (std)" and "max" columns of Table I (Sec. VI-A): the translational
error ``||p_ref - p_true||_2`` with both poses taken at the same time stamp. The error is also
split along the reference path (a lag or a lead, what a badly synchronised measurement shows as)
and across it (what the print shows), which is how the paper's own question — steady-state error
or synchronisation? — can be answered in simulation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def _as_points(p: np.ndarray, name: str) -> np.ndarray:
    arr = np.asarray(p, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(f"{name} must have shape (n, 3), got {arr.shape}")
    return arr


def monotone_support(s: np.ndarray) -> np.ndarray:
    """Indices of the samples at which ``s`` strictly increases over everything before it.

    A reference that waits (``s`` constant) or a noisy ``s`` gives repeated values; keeping the
    first sample of each new maximum makes ``s`` usable as an interpolation abscissa.

    Parameters
    ----------
    s : array-like, shape (n,)

    Returns
    -------
    idx : ndarray of int, shape (k,)
        ``s[idx]`` is strictly increasing and ``idx[0] == 0`` when ``n > 0``.
    """
    s = np.asarray(s, dtype=np.float64)
    if s.size == 0:
        return np.zeros(0, dtype=np.int64)
    prev_max = np.concatenate([[-np.inf], np.maximum.accumulate(s)[:-1]])
    return np.flatnonzero(s > prev_max)


def resample_at(x_query: np.ndarray, x: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Linear interpolation of ``values`` (n, d) given at increasing ``x`` (n,) onto ``x_query``.

    Parameters
    ----------
    x_query : array-like, shape (m,)
        Abscissae inside ``[x[0], x[-1]]`` (outside, the end values are held).
    x : array-like, shape (n,)
        Strictly increasing abscissae (see :func:`monotone_support`).
    values : array-like, shape (n, d) or (n,)

    Returns
    -------
    ndarray, shape (m, d) or (m,)
    """
    x = np.asarray(x, dtype=np.float64)
    v = np.asarray(values, dtype=np.float64)
    if v.shape[0] != x.shape[0]:
        raise ValueError(f"values has {v.shape[0]} rows for {x.shape[0]} abscissae")
    if x.size > 1 and np.any(np.diff(x) <= 0):
        raise ValueError("x must be strictly increasing; pass x[monotone_support(x)]")
    q = np.asarray(x_query, dtype=np.float64)
    if v.ndim == 1:
        return np.interp(q, x, v)
    return np.column_stack([np.interp(q, x, v[:, k]) for k in range(v.shape[1])])


def path_tangents(p: np.ndarray, min_step_m: float) -> np.ndarray:
    """Unit tangents of a sampled path by central differences; NaN where it barely moves.

    Parameters
    ----------
    p : array-like, shape (n, 3)
    min_step_m : float
        A central difference shorter than this gives no direction (the reference waits), m.

    Returns
    -------
    ndarray, shape (n, 3)
    """
    p = _as_points(p, "p")
    if len(p) < 2:
        return np.full_like(p, np.nan)
    d = np.gradient(p, axis=0)
    n = np.linalg.norm(d, axis=1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        t = d / n
    t[n[:, 0] < 0.5 * min_step_m] = np.nan
    return t


@dataclass(frozen=True)
class TranslationErrors:
    """Per-sample translational errors ``p_true - p_ref``, m.

    Attributes
    ----------
    norm : ndarray, shape (n,)
        ``||p_true - p_ref||``.
    along : ndarray, shape (n,)
        Signed component along the reference's direction of travel (negative: behind). NaN where
        the reference does not move.
    cross : ndarray, shape (n,)
        Horizontal component across the path (unsigned). NaN where the reference does not move.
    vertical : ndarray, shape (n,)
        Signed ``z`` component (negative: below the reference).
    """

    norm: np.ndarray
    along: np.ndarray
    cross: np.ndarray
    vertical: np.ndarray


def translation_errors(p_ref: np.ndarray, p_true: np.ndarray, min_step_m: float = 1e-6) -> TranslationErrors:
    """Errors of ``p_true`` against ``p_ref`` sampled at the same instants.

    Parameters
    ----------
    p_ref, p_true : array-like, shape (n, 3)
        Reference and true positions at the same time stamps, m.
    min_step_m : float
        Below this per-sample motion of the reference no along/cross split is made, m.

    Returns
    -------
    TranslationErrors
    """
    p_ref = _as_points(p_ref, "p_ref")
    p_true = _as_points(p_true, "p_true")
    if p_ref.shape != p_true.shape:
        raise ValueError(f"p_ref {p_ref.shape} and p_true {p_true.shape} differ in shape")
    e = p_true - p_ref
    tan = path_tangents(p_ref, min_step_m)
    th = tan[:, :2]
    th_norm = np.linalg.norm(th, axis=1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        th = th / th_norm
    along = np.einsum("ij,ij->i", e[:, :2], th)
    cross = np.abs(e[:, 0] * th[:, 1] - e[:, 1] * th[:, 0])
    return TranslationErrors(norm=np.linalg.norm(e, axis=1), along=along, cross=cross, vertical=e[:, 2].copy())


def stats_mm(err_m: np.ndarray, prefix: str) -> dict[str, float]:
    """``{prefix}_mean_mm``, ``_std_mm``, ``_max_mm`` and ``_p95_mm`` of an error series in m.

    NaNs are left out; an empty series gives NaN. The std is the population std (``ddof=0``).
    """
    e = np.asarray(err_m, dtype=np.float64)
    e = e[np.isfinite(e)]
    if e.size == 0:
        nan = float("nan")
        return {f"{prefix}_mean_mm": nan, f"{prefix}_std_mm": nan, f"{prefix}_max_mm": nan, f"{prefix}_p95_mm": nan}
    return {
        f"{prefix}_mean_mm": float(1e3 * e.mean()),
        f"{prefix}_std_mm": float(1e3 * e.std()),
        f"{prefix}_max_mm": float(1e3 * e.max()),
        f"{prefix}_p95_mm": float(1e3 * np.percentile(e, 95)),
    }


@dataclass(frozen=True)
class BestShift:
    """The time-matched error after the time offset that minimises its mean.

    Attributes
    ----------
    shift_s : float
        Offset ``tau`` of the best match: ``p_true(t)`` is compared with ``p_ref(t - tau)``, so a
        positive value means the executed path runs ``tau`` behind its reference (or its clock does).
    norm : ndarray, shape (k,)
        ``||p_true(t) - p_ref(t - tau)||`` at the selected samples whose ``t - tau`` lies inside
        the recording, m.
    """

    shift_s: float
    norm: np.ndarray


def _shifted_errors(t: np.ndarray, ref: np.ndarray, true: np.ndarray, sel: np.ndarray, tau: float) -> np.ndarray:
    q = t[sel] - tau
    inside = (q >= t[0]) & (q <= t[-1])
    return np.linalg.norm(true[sel][inside] - resample_at(q[inside], t, ref), axis=1)


def best_time_shift(t_s: np.ndarray, p_ref: np.ndarray, p_true: np.ndarray, selected: np.ndarray,
                    max_shift_s: float, step_s: float) -> BestShift:
    """Search the time offset between reference and executed path that minimises the mean error.

    A grid of offsets in ``[-max_shift_s, max_shift_s]`` at ``step_s``, then a bounded scalar
    search between the grid neighbours of the best one. This tells a synchronisation offset (the
    error drops to the tracking error once shifted) from tracking error (it does not drop).

    Parameters
    ----------
    t_s : array-like, shape (n,)
        Sample times, s (made strictly increasing by keeping the first of repeated stamps).
    p_ref, p_true : array-like, shape (n, 3)
        Reference and true positions at those times, m.
    selected : array-like of bool, shape (n,)
        Samples whose error counts (while extruding).
    max_shift_s, step_s : float
        Search half-width and grid step, s (``step_s > 0``, ``max_shift_s >= 0``).

    Returns
    -------
    BestShift
        ``shift_s`` NaN and an empty ``norm`` when nothing is selected.
    """
    if step_s <= 0 or max_shift_s < 0:
        raise ValueError(f"need step_s > 0 and max_shift_s >= 0, got {step_s}, {max_shift_s}")
    t = np.asarray(t_s, dtype=np.float64)
    ref, true = _as_points(p_ref, "p_ref"), _as_points(p_true, "p_true")
    sel = np.asarray(selected, dtype=bool)
    keep = monotone_support(t)
    t, ref, true, sel = t[keep], ref[keep], true[keep], sel[keep]
    if not sel.any() or t.size < 2:
        return BestShift(float("nan"), np.zeros(0))

    def cost(tau: float) -> float:
        e = _shifted_errors(t, ref, true, sel, tau)
        return float(e.mean()) if e.size else float("inf")

    grid = np.arange(-max_shift_s, max_shift_s + 0.5 * step_s, step_s) if max_shift_s > 0 else np.zeros(1)
    costs = np.array([cost(float(tau)) for tau in grid])
    k = int(np.argmin(costs))
    best = float(grid[k])
    if grid.size > 1:
        from scipy.optimize import minimize_scalar

        lo, hi = float(grid[max(k - 1, 0)]), float(grid[min(k + 1, grid.size - 1)])
        res = minimize_scalar(cost, bounds=(lo, hi), method="bounded", options={"xatol": 1e-4})
        if res.success and float(res.fun) < costs[k]:
            best = float(res.x)
    return BestShift(best, _shifted_errors(t, ref, true, sel, best))
