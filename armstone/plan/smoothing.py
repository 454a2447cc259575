"""Post-processing of a TCPP path (Sec. IV-A, IV-B): shortcut, relax, then time-stamp through s."""

from __future__ import annotations

import time

import numpy as np

from armstone.plan.distance import path_length
from armstone.plan.reference import BaseReference, motion_stats, time_stamp
from armstone.plan.relax import relax
from armstone.plan.shortcut import shortcut
from armstone.plan.smooth_settings import SmoothSettings
from armstone.plan.validity import MotionChecker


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
