"""Post-processing of a TCPP path (Sec. IV-A, IV-B): shortcut, relax, then time-stamp through s."""

from __future__ import annotations

from typing import Literal

import time
from dataclasses import dataclass

import numpy as np

from armstone.plan.distance import AUTHORS_WEIGHTS, path_length
from armstone.plan.reference import BaseReference, motion_stats, time_stamp
from armstone.plan.relax import relax
from armstone.plan.shortcut import shortcut
from armstone.plan.validity import MotionChecker
from armstone.settings import check_settings, setting


@dataclass(frozen=True)
class SmoothSettings:
    """Tunables of smoothing, each documented below; the smooth stage's config is derived from them.

    Attributes
    ----------
    shortcut_passes : int
    relax_radius : float
    relax_samples : int
    relax_passes : int
    rate_hz : float
        Rate of the time-stamped reference.
    distance_weights : tuple of 5 floats
    relax_sampling : {"ball", "gaussian_gap"}
    relax_s_in_cost : bool
        See :func:`armstone.plan.relax.relax`.
    """

    shortcut_passes: int = setting(1, ge=0, doc='random sweeps of the shortcut (paper Sec. IV-A: one)')
    relax_radius: float = setting(0.05, gt=0,
            doc='relax sampling radius about each node, in m for x, y, s and rad for theta (paper Sec. IV-A: 0.05)')
    relax_samples: int = setting(15, ge=1, doc='m, relax candidates per node and pass (paper Sec. IV-A: 15)')
    relax_passes: int = setting(10, ge=0, doc='relax passes (paper Sec. IV-A: ten)')
    rate_hz: float = setting(30.0, unit="Hz", gt=0,
            doc='rate of the time-stamped base reference, Hz (paper Sec. III-B: the MPC runs at 30 Hz)')
    distance_weights: tuple[float, float, float, float, float] = setting(AUTHORS_WEIGHTS,
            doc="the planner's distance in Eq. 5: || w * difference || with weights w on x, y, cos theta, sin theta, s; "
                "the default, the square roots of the authors' (1, 1, 0.3, 0.3, 0.1), gives the authors' "
                "sqrt(sum w d^2) (TCPPBasic +RRT/Node.m)")
    relax_sampling: Literal["ball", "gaussian_gap"] = setting("ball",
            doc="relax candidates: 'ball', uniform in the 4-ball of radius relax_radius about the node with "
                "s_{i-1} < s* < s_{i+1} (paper Sec. IV-A's text), or 'gaussian_gap', x, y, theta normal with std "
                "relax_radius and s* uniform over the whole gap (the authors' code, TCPPBasic "
                "+RRT/teb_like_smooth.m). Chosen here: the paper's text, which the paper's results are described by")
    relax_s_in_cost: bool = setting(True,
            doc="whether the distances in Eq. 5's cost include the s term (the paper's dist); the authors' code "
                "drops it (teb_like_smooth.m get_costs: sqrt(dist^2 - w_s ds^2))")

    def __post_init__(self) -> None:
        check_settings(self)


def smoothing_rng(seed: int, layer: int) -> np.random.Generator:
    """The generator of one layer's shortcut and relax, from ``(seed, layer)`` only."""
    return np.random.default_rng(np.random.SeedSequence([int(seed), int(layer), 0x5300]))


def smooth_layer(
    layer: int,
    nodes: np.ndarray,
    layer_s_m: np.ndarray,
    layer_t_s: np.ndarray,
    checker: MotionChecker,
    settings: SmoothSettings,
    rng: np.random.Generator,
) -> tuple[BaseReference, dict[str, float]]:
    """Shortcut and relax a layer's base path, then time-stamp it on the layer's clock.

    Parameters
    ----------
    layer : int
    nodes : ndarray, shape (k, 4)
        TCPP path ``x, y, theta, s``.
    layer_s_m, layer_t_s : ndarray, shape (n,)
        The task layer's arc length and time per sample.
    checker : MotionChecker
        Dense check over the layer's isValid (``require_progress=True``).
    settings : SmoothSettings
    rng : numpy.random.Generator

    Returns
    -------
    reference : BaseReference
        With ``stats``: node counts, lengths before and after, relax moves, speeds.
    timings : dict
        Wall-clock seconds of shortcut, relax and the whole (not part of the reference's file).
    """
    t0 = time.perf_counter()
    short = shortcut(nodes, checker, rng, passes=settings.shortcut_passes)
    t1 = time.perf_counter()
    relaxed, info = relax(short, checker, rng, settings.relax_radius, settings.relax_samples, settings.relax_passes,
                          settings.distance_weights, settings.relax_sampling, settings.relax_s_in_cost)
    t2 = time.perf_counter()
    w = settings.distance_weights
    stats = {
        "nodes_tcpp": float(len(nodes)),
        "nodes_shortcut": float(len(short)),
        "nodes": float(len(relaxed)),
        "path_length_tcpp": path_length(nodes, w),
        "path_length_shortcut": path_length(short, w),
        "path_length": path_length(relaxed, w),
        "relax_moves": info["moves"],
        "relax_cost_before": info["cost_before"],
        "relax_cost_after": info["cost_after"],
    }
    ref = time_stamp(layer, relaxed, layer_s_m, layer_t_s, settings.rate_hz, nodes_shortcut=short, stats=stats)
    ref.stats.update(motion_stats(ref))
    return ref, {"shortcut_time_s": t1 - t0, "relax_time_s": t2 - t1, "smooth_time_s": time.perf_counter() - t0}
