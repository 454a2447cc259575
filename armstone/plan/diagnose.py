"""Where and why a layer cannot be planned: the print point with no valid base pose.

Two checks, both by sampling the chart at fixed ``s`` (the same distribution the planner uses):

- before planning, every ``precheck_step_m`` along the layer: a print point from which no sampled
  base pose is valid stops the layer before any RRT* time is spent;
- after a planning time-out, forward from the farthest ``s`` the tree reached.

The reason is ``"reach"`` when no sampled pose reaches the print point with enough RI,
``"collision"`` when every pose that reaches it stands on material printed before, and ``"time"``
when valid poses exist beyond the tree's front but the planner found no way to them in time.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from armstone.errors import InputError
from armstone.plan.chart import ChartBounds
from armstone.plan.track import LayerTrack
from armstone.plan.validity import COLLISION, REACH, StateValidity

if TYPE_CHECKING:
    from armstone.plan.tcpp_settings import TcppSettings


class PlanningStuck(InputError):
    """A layer the robot cannot follow.

    Attributes
    ----------
    layer : int
        0-based layer index.
    s_m : float
        Arc length where it got stuck.
    reason : str
        ``"reach"``, ``"collision"`` or ``"time"``.
    point_xyz : ndarray, shape (3,)
        The print point at ``s_m``.
    samples : ndarray, shape (n, 4)
        Base states ``(x, y, theta, s)`` sampled at ``s_m``.
    flags : ndarray, shape (n,)
        Why each sample is invalid (``REACH | COLLISION`` bits; 0 valid), or empty if unknown.
    """

    def __init__(
        self,
        message: str,
        *,
        layer: int,
        s_m: float,
        reason: str,
        point_xyz: np.ndarray,
        samples: np.ndarray,
        flags: np.ndarray,
    ) -> None:
        super().__init__(message)
        self.layer = layer
        self.s_m = float(s_m)
        self.reason = reason
        self.point_xyz = np.asarray(point_xyz, dtype=float)
        self.samples = np.asarray(samples, dtype=float)
        self.flags = np.asarray(flags)

    def __reduce__(self):
        # keyword-only arguments: rebuild explicitly so the error crosses process boundaries
        return (_rebuild, (self.message, self.layer, self.s_m, self.reason, self.point_xyz, self.samples, self.flags))


def _rebuild(message, layer, s_m, reason, point_xyz, samples, flags) -> PlanningStuck:
    return PlanningStuck(message, layer=layer, s_m=s_m, reason=reason, point_xyz=point_xyz, samples=samples,
                         flags=flags)


def _scan(
    track: LayerTrack,
    bounds: ChartBounds,
    validity: StateValidity,
    s_values: np.ndarray,
    rng: np.random.Generator,
    batch: int,
    batches: int,
    wanted: int,
) -> int | None:
    """Index of the first ``s`` with fewer than ``wanted`` valid samples after ``batches`` rounds."""
    found = np.zeros(len(s_values), dtype=int)
    todo = np.arange(len(s_values))
    for _ in range(batches):
        if len(todo) == 0:
            return None
        chart = np.concatenate([bounds.sample(batch, rng, s=s_values[i]) for i in todo], axis=0)
        ok = validity.valid_many(track.world_from_chart(chart)).reshape(len(todo), batch)
        found[todo] += ok.sum(axis=1)
        todo = todo[found[todo] < wanted]
    return int(todo[0]) if len(todo) else None


def find_stuck(
    layer: int,
    track: LayerTrack,
    bounds: ChartBounds,
    validity: StateValidity,
    settings: TcppSettings,
    step_m: float,
    rng: np.random.Generator,
    mode: str,
    s_from: float | None = None,
    elapsed_s: float = 0.0,
) -> None:
    """Raise :class:`PlanningStuck` naming where and why the layer gets stuck.

    Parameters
    ----------
    step_m : float
        Spacing in ``s`` of the scan beyond the frontier (the motion resolution).
    mode : str
        ``"precheck"``: scan the whole layer (returns if nothing is found). ``"ends"``: no valid
        start or goal state was found at ``s_from`` (the layer's first or last ``s``).
        ``"frontier"``: the planner timed out with its front at ``s_from``. These two always raise.
    """
    batch, batches = settings.sample_batch, settings.sample_batches
    if mode == "precheck":
        n = max(2, int(np.ceil((bounds.s_hi - bounds.s_lo) / settings.precheck_step_m)) + 1)
        s_values = np.linspace(bounds.s_lo, bounds.s_hi, n)
        wanted = settings.precheck_samples
    elif mode == "ends":
        assert s_from is not None
        s_values = np.array([s_from])
        wanted = 1
    elif mode == "frontier":
        assert s_from is not None
        s_values = np.arange(s_from, bounds.s_hi, step_m)
        s_values = np.append(s_values[: int(np.ceil(settings.frontier_scan_m / step_m))], bounds.s_hi)
        wanted = 1
    else:
        raise ValueError(f"unknown mode {mode!r}")
    first = _scan(track, bounds, validity, s_values, rng, batch, batches, wanted)
    if first is None:
        if mode == "precheck":
            return
        s = float(s_from)
        # "ends": the start or goal pool came out empty, valid states there are too rare to use
        reason = "time" if mode == "frontier" else ""
    else:
        s = float(s_values[first])
        reason = ""
    chart = np.concatenate([bounds.sample(batch, rng, s=s) for _ in range(batches)], axis=0)
    samples = track.world_from_chart(chart)
    flags = validity.reasons(samples)
    if reason == "":
        reason = "reach" if np.all(flags & REACH) else "collision"
    p = track.point(np.array([s]))[0]
    where = (f"layer {layer} (reported as layer {layer + 1}) at s = {s:.3f} m, "
             f"print point ({p[0]:.3f}, {p[1]:.3f}, {p[2]:.3f}) m")
    n = len(samples)
    if reason == "reach":
        why = (f"reach: none of {n} base poses sampled around the print point reaches it with RI >= the bound. "
               "Move the print point closer to where the base can stand, lower the RI bound, or use a robot "
               "with more reach")
    elif reason == "collision":
        n_reach = int(np.sum((flags & REACH) == 0))
        n_hit = int(np.sum(((flags & REACH) == 0) & ((flags & COLLISION) != 0)))
        why = (f"collision: {n_hit} of the {n_reach} (of {n}) sampled base poses that reach the print point "
               "stand on material printed before it (earlier layers, or this layer up to s). The task boxes "
               "the robot in here: change the print order or the shape so the base has free floor beside the path")
    else:
        why = (f"time: the planner's tree got no further than s = {s:.3f} m in {elapsed_s:.1f} s although valid "
               "base poses exist beyond it; either the way on is cut off by printed material (boxed in) or "
               "the planning time limit is too short for this layer: raise it")
    raise PlanningStuck(
        f"cannot plan the base path of {where}: {why}.",
        layer=layer, s_m=s, reason=reason, point_xyz=p, samples=samples, flags=flags,
    )
