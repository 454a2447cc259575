"""The TCPP distance between base states, as in the authors' planner (Sec. IV-A).

A base state is ``b = (x, y, theta, s)``. The authors' MATLAB planner embeds it as
``(x, y, cos theta, sin theta, s)``, weights the coordinates by ``(1, 1, 0.3, 0.3, 0.1)`` and makes
the distance infinite when ``s`` does not increase: the planner may only move forward along the
print. The paper gives the weights, not the norm; the authors' code (TCPPBasic +RRT/Node.m,
``dist``) takes ``sqrt(sum w_i d_i^2)``. This module computes ``|| w * (e(b) - e(a)) ||_2``, which is
the authors' distance for ``w = sqrt(w_authors)`` (:data:`AUTHORS_WEIGHTS`); weights
``(1, 1, 0.3, 0.3, 0.1)`` here would weigh ``s`` ten times less (0.01 against 0.1 on ``ds^2``).

This distance is what shortcut, relax (Eq. 5) and the reported path length use. The OMPL space
used to grow the tree has its own metric (see :mod:`armstone.plan.space`).
"""

from __future__ import annotations

import numpy as np

from armstone.plan.distance_weights import AUTHORS_WEIGHTS

def tcpp_distance(a: np.ndarray, b: np.ndarray, weights: tuple[float, ...] = AUTHORS_WEIGHTS) -> np.ndarray:
    """Distance from ``a`` to ``b``; ``inf`` where ``s_b <= s_a``.

    Parameters
    ----------
    a, b : array-like, shape (..., 4)
        Base states ``(x, y, theta, s)``; broadcast against each other.
    weights : tuple of 5 floats
        Weights on ``(x, y, cos theta, sin theta, s)``.

    Returns
    -------
    d : ndarray, shape (...)
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    w = np.asarray(weights, dtype=float)
    if w.shape != (5,):
        raise ValueError(f"weights must be 5 numbers (x, y, cos, sin, s), got {weights!r}")
    dx = b[..., 0] - a[..., 0]
    dy = b[..., 1] - a[..., 1]
    dc = np.cos(b[..., 2]) - np.cos(a[..., 2])
    dsn = np.sin(b[..., 2]) - np.sin(a[..., 2])
    ds = b[..., 3] - a[..., 3]
    d = np.sqrt((w[0] * dx) ** 2 + (w[1] * dy) ** 2 + (w[2] * dc) ** 2 + (w[3] * dsn) ** 2 + (w[4] * ds) ** 2)
    return np.where(ds > 0.0, d, np.inf)


def path_length(nodes: np.ndarray, weights: tuple[float, ...] = AUTHORS_WEIGHTS) -> float:
    """Sum of :func:`tcpp_distance` over consecutive nodes (k, 4); ``inf`` if ``s`` ever stalls."""
    nodes = np.asarray(nodes, dtype=float)
    if len(nodes) < 2:
        return 0.0
    return float(np.sum(tcpp_distance(nodes[:-1], nodes[1:], weights)))
