"""Relax (Sec. IV-A, Eq. 5): nudge inner base poses towards lower, steadier base speed.

For an inner node ``b_i`` draw ``m`` tuples ``b_i*`` uniformly in the 4-ball of radius ``r``
around it (coordinates ``x, y`` in m, ``theta`` in rad, ``s`` in m) with
``s_{i-1} < s_i* < s_{i+1}``, and keep the one of ``{b_i*} U {b_i}`` that minimises::

    l(b_i) = (d_{i+1} + d_i) / (s_{i+1} - s_{i-1}) + | d_{i+1} / ds_{i+1} - d_i / ds_i |

with ``d_i = dist(b_{i-1}, b_i)`` the planner's distance (:func:`~armstone.plan.distance.tcpp_distance`)
and ``ds_i = s_i - s_{i-1}``. As the print speed is constant, the first term is the base speed
over the segment and the second its change. A candidate replaces ``b_i`` only if it is valid and
both motions to its neighbours are (densely checked), so the path keeps TCPP's guarantee. The
paper: ``r = 0.05``, ``m = 15``, ten passes, inner nodes in random order.

``sampling="gaussian_gap"`` and ``s_in_cost=False`` follow the authors' code instead
(TCPPBasic +RRT/teb_like_smooth.m): ``x, y, theta`` drawn from a normal of standard deviation
``r`` about the node, ``s*`` uniform over the whole gap ``(s_{i-1}, s_{i+1})``, and ``d`` the
distance without its ``s`` term (``sqrt(dist^2 - w_s ds^2)`` there). Their loop keeps the first
15 valid draws of at most 75 and takes the cheapest; here ``m`` draws are taken and checked
cheapest first, which finds the cheapest valid one of those ``m``.
"""

from __future__ import annotations

import numpy as np

from armstone.plan.distance import tcpp_distance
from armstone.plan.distance_weights import AUTHORS_WEIGHTS
from armstone.plan.validity import MotionChecker


def relax_cost(prev: np.ndarray, cand: np.ndarray, nxt: np.ndarray, weights=AUTHORS_WEIGHTS,
               s_in_cost: bool = True) -> np.ndarray:
    """Eq. 5's ``l`` of candidates (n, 4) between fixed neighbours ``prev`` and ``nxt`` (4,): (n,).

    ``s_in_cost=False`` drops the ``s`` term from the distances ``d`` (the authors' code).
    """
    cand = np.atleast_2d(cand)
    if not s_in_cost:
        weights = (*tuple(weights)[:4], 0.0)
    d_in = tcpp_distance(prev[None, :], cand, weights)
    d_out = tcpp_distance(cand, nxt[None, :], weights)
    ds_in = cand[:, 3] - prev[3]
    ds_out = nxt[3] - cand[:, 3]
    with np.errstate(divide="ignore", invalid="ignore"):
        cost = (d_out + d_in) / (nxt[3] - prev[3]) + np.abs(d_out / ds_out - d_in / ds_in)
    return np.where(np.isfinite(cost), cost, np.inf)


def _ball(centre: np.ndarray, radius: float, s_lo: float, s_hi: float, m: int, rng: np.random.Generator,
          max_rounds: int = 8) -> np.ndarray:
    """Up to ``m`` uniform samples (k, 4) of the 4-ball about ``centre`` with ``s_lo < s < s_hi``."""
    out: list[np.ndarray] = []
    total = 0
    for _ in range(max_rounds):
        g = rng.standard_normal((4 * m, 4))
        g /= np.linalg.norm(g, axis=1, keepdims=True)
        pts = centre[None, :] + radius * g * rng.random((4 * m, 1)) ** 0.25
        pts = pts[(pts[:, 3] > s_lo) & (pts[:, 3] < s_hi)]
        out.append(pts)
        total += len(pts)
        if total >= m:
            break
    return np.concatenate(out, axis=0)[:m]


def _gaussian_gap(centre: np.ndarray, sigma: float, s_lo: float, s_hi: float, m: int,
                  rng: np.random.Generator) -> np.ndarray:
    """``m`` samples (m, 4): ``x, y, theta`` normal about ``centre`` (std ``sigma``), ``s`` uniform in the gap."""
    pts = np.empty((m, 4))
    pts[:, :3] = centre[None, :3] + sigma * rng.standard_normal((m, 3))
    pts[:, 3] = s_lo + rng.random(m) * (s_hi - s_lo)
    return pts[(pts[:, 3] > s_lo) & (pts[:, 3] < s_hi)]


def relax(
    nodes: np.ndarray,
    checker: MotionChecker,
    rng: np.random.Generator,
    radius: float = 0.05,
    samples: int = 15,
    passes: int = 10,
    weights=AUTHORS_WEIGHTS,
    sampling: str = "ball",
    s_in_cost: bool = True,
) -> tuple[np.ndarray, dict[str, float]]:
    """Relax the inner nodes of a base path.

    Parameters
    ----------
    nodes : array-like, shape (k, 4)
        Valid base path ``(x, y, theta, s)`` (yaw unwrapped, ``s`` increasing).
    checker : MotionChecker
    rng : numpy.random.Generator
    radius : float
        Sampling radius about each node (m and rad alike, as the paper).
    samples : int
        ``m``, candidates per node and pass.
    passes : int
    weights : tuple of 5 floats
        Distance weights of :func:`tcpp_distance`.
    sampling : {"ball", "gaussian_gap"}
        Candidates uniform in the 4-ball (the paper's text), or the authors' code's draws.
    s_in_cost : bool
        Whether the distances in the cost include the ``s`` term (False: the authors' code).

    Returns
    -------
    nodes : ndarray, shape (k, 4)
        First and last node unchanged.
    info : dict
        ``moves`` (nodes replaced over all passes), ``cost_before``, ``cost_after`` (sum of ``l``).
    """
    nodes = np.array(nodes, dtype=float)
    k = len(nodes)
    before = _total(nodes, weights, s_in_cost)
    moves = 0
    for _ in range(passes):
        for i in rng.permutation(np.arange(1, k - 1)):
            prev, cur, nxt = nodes[i - 1], nodes[i], nodes[i + 1]
            if sampling == "ball":
                cand = _ball(cur, radius, prev[3], nxt[3], samples, rng)
            elif sampling == "gaussian_gap":
                cand = _gaussian_gap(cur, radius, prev[3], nxt[3], samples, rng)
            else:
                raise ValueError(f"unknown relax sampling {sampling!r}; use 'ball' or 'gaussian_gap'")
            if len(cand) == 0:
                continue
            l_cur = relax_cost(prev, cur, nxt, weights, s_in_cost)[0]
            l_cand = relax_cost(prev, cand, nxt, weights, s_in_cost)
            for j in np.argsort(l_cand, kind="stable"):
                if not l_cand[j] < l_cur:
                    break
                if checker.check(prev, cand[j]) and checker.check(cand[j], nxt):
                    nodes[i] = cand[j]
                    moves += 1
                    break
    return nodes, {"moves": float(moves), "cost_before": before, "cost_after": _total(nodes, weights, s_in_cost)}


def _total(nodes: np.ndarray, weights, s_in_cost: bool = True) -> float:
    if len(nodes) < 3:
        return 0.0
    return float(sum(relax_cost(nodes[i - 1], nodes[i], nodes[i + 1], weights, s_in_cost)[0]
                     for i in range(1, len(nodes) - 1)))
