"""Re-plan the rest of a layer from where the robot is (a recovery after a fault, issue 18).

The same machinery as the plan: TCPP's RRT* (:func:`armstone.plan.tcpp.plan_layer`) over the
layer's chart from ``s_from`` to the layer's end, rooted at the robot's actual base pose; shortcut,
relax and time-stamping (:func:`armstone.plan.smoothing.smooth_layer`); Eq. 7's regions
(:func:`armstone.plan.regions.feasible_regions`). isValid is the plan's with one change: the
material already printed, the layer up to ``s_printed`` (beyond ``s_from`` when the print resumes
with an overlap), is an obstacle at every ``s`` (:class:`PrintedUpTo`).

When the actual pose is not a valid start (the fault pushed the base out of reach of ``p(s_from)``
or onto the print), the roots are the valid states at ``s_from`` nearest to it, and the caller
drives the base there before printing resumes.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import numpy as np

from armstone.plan.chart import valid_at
from armstone.plan.problem import LayerProblem
from armstone.plan.reference import BaseReference
from armstone.plan.regions import FeasibleRegions, feasible_regions
from armstone.plan.smooth_settings import SmoothSettings
from armstone.plan.smoothing import smooth_layer, smoothing_rng
from armstone.plan.tcpp_settings import TcppSettings
from armstone.plan.validity import MotionChecker, TaskValidity


class PrintedUpTo:
    """isValid of a layer whose material is printed up to ``s_printed``: the plan's
    :class:`~armstone.plan.validity.TaskValidity`, with the footprint kept off material printed
    before ``max(s, s_printed)`` instead of ``s``."""

    def __init__(self, validity: TaskValidity, s_printed: float) -> None:
        self.v, self.s_printed = validity, float(s_printed)
        self.track = validity.track

    def _need(self, s):
        return self.v.order_at_s0 + np.maximum(s, self.s_printed)

    def is_valid(self, x: float, y: float, theta: float, s: float) -> bool:
        if not self.v.is_valid(x, y, theta, s):
            return False
        if s >= self.s_printed:
            return True
        need = self.v.order_at_s0 + self.s_printed
        fo = self.v._fo
        if fo(x, y, theta) < need:
            return False
        c, sn = math.cos(theta), math.sin(theta)
        return all(fo(x + c * dx - sn * dy, y + sn * dx + c * dy, theta + dyaw) >= need
                   for dx, dy, dyaw in self.v._probes)

    def valid_many(self, states: np.ndarray) -> np.ndarray:
        states = np.asarray(states, dtype=float).reshape(-1, 4)
        ok = self.v.valid_many(states)
        idx = np.flatnonzero(ok & (states[:, 3] < self.s_printed))
        if len(idx):
            ok[idx] = self.v._first_order(states[idx]) >= self._need(states[idx, 3])
        return ok

    def reasons(self, states: np.ndarray) -> np.ndarray:
        from armstone.plan.validity import COLLISION

        states = np.asarray(states, dtype=float).reshape(-1, 4)
        out = self.v.reasons(states)
        if len(states):
            out[self.v._first_order(states) < self._need(states[:, 3])] |= COLLISION
        return out

    def ri(self, states: np.ndarray) -> np.ndarray:
        return self.v.ri(states)

    def clearance(self, states: np.ndarray, max_m: float) -> np.ndarray:
        return self.v.clearance(states, max_m)


@dataclass(frozen=True)
class RegionParams:
    """Eq. 7's increments, caps, extra spacing and shape, as the layer's regions were made."""

    epsilon_m: float
    epsilon_rad: float
    cap_m: float
    cap_rad: float
    extra_spacing_m: float
    shape: str


@dataclass
class Replanned:
    """The rest of a layer, re-planned.

    Attributes
    ----------
    reference : BaseReference
        Time-stamped on the task layer's clock from ``s_from`` (the caller shifts it in time).
    regions : FeasibleRegions
        On the reference's times.
    start_xyyaw : ndarray, shape (3,)
        The path's first pose: the actual pose, or the nearest valid start (``start_moved_m`` away).
    stats : dict of str to float
    timings : dict of str to float
        Wall-clock seconds: ``plan_s``, ``smooth_s``, ``regions_s``, ``replan_s`` (all of it).
    """

    reference: BaseReference
    regions: FeasibleRegions
    start_xyyaw: np.ndarray
    stats: dict[str, float] = field(default_factory=dict)
    timings: dict[str, float] = field(default_factory=dict)


def _roots(problem: LayerProblem, validity, s_from: float, pose: np.ndarray, settings: TcppSettings,
           rng: np.random.Generator) -> tuple[np.ndarray, float]:
    """Chart roots at ``s_from``: the actual pose when it is valid and inside the chart's box, else
    the valid samples nearest to it; and how far the nearest root is from the pose, m (0: the pose)."""
    track, b = problem.track, problem.bounds
    state = np.array([pose[0], pose[1], pose[2], s_from])
    chart = track.chart_from_world(state[None, :])[0]
    inside = b.q_lo[0] <= chart[1] <= b.q_hi[0] and b.q_lo[1] <= chart[2] <= b.q_hi[1]
    if inside and validity.is_valid(*state):
        return chart[None, :], 0.0
    pool = valid_at(track, b, validity, s_from, settings.start_samples * 8, rng, settings.sample_batch,
                    settings.sample_batches)
    if len(pool) == 0:
        return pool, math.inf
    world = track.world_from_chart(pool)
    dyaw = (world[:, 2] - pose[2] + math.pi) % (2 * math.pi) - math.pi
    cost = np.hypot(world[:, 0] - pose[0], world[:, 1] - pose[1]) + 0.3 * np.abs(dyaw)
    order = np.argsort(cost, kind="stable")[: settings.start_samples]
    return pool[order], float(np.hypot(*(world[order[0], :2] - pose[:2])))


def replan_rest(problem: LayerProblem, resolution_m: float, resolution_rad: float, s_from: float, s_printed: float,
                pose_xyyaw: np.ndarray, layer_s_m: np.ndarray, layer_t_s: np.ndarray, planner: TcppSettings,
                smooth: SmoothSettings, regions: RegionParams, seed: int) -> Replanned:
    """Re-plan layer ``problem.layer`` from ``s_from`` with the robot at ``pose_xyyaw``.

    Parameters
    ----------
    problem : LayerProblem
        The layer's problem as the plan made it (task, reachability map, footprint of the print).
    resolution_m, resolution_rad : float
        The plan's dense motion-check steps (its ``validity.json``).
    s_from : float
        Where the print resumes, m of the layer's path.
    s_printed : float
        How far the layer is printed, m (>= ``s_from``; the overlap between them is printed twice).
    pose_xyyaw : ndarray, shape (3,)
        The robot's base pose now.
    layer_s_m, layer_t_s : ndarray, shape (n,)
        The task layer's arc length and clock (the reference is time-stamped on it from ``s_from``).
    planner, smooth : TcppSettings, SmoothSettings
    regions : RegionParams
    seed : int
        With ``(seed, layer, s_from)`` the same re-plan in any process.

    Raises
    ------
    armstone.plan.diagnose.PlanningStuck
        No path to the layer's end from ``s_from`` (no valid start nearby, or the time limit).
    """
    from armstone.plan.diagnose import PlanningStuck
    from armstone.plan.tcpp import plan_layer

    t0 = time.perf_counter()
    pose = np.asarray(pose_xyyaw, dtype=float)
    validity = PrintedUpTo(problem.validity, s_printed)
    sub = replace(problem, bounds=replace(problem.bounds, s_lo=float(s_from)), validity=validity)
    checker = MotionChecker(validity, resolution_m, resolution_rad)
    tag = int(round(s_from * 1e4))
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), int(problem.layer), tag, 0x2E91]))
    starts, moved = _roots(sub, validity, s_from, pose, planner, rng)
    if len(starts) == 0:
        raise PlanningStuck(f"layer {problem.layer}: no valid base pose at s = {s_from:.3f} m to resume from",
                            layer=problem.layer, s_m=float(s_from), reason="reach",
                            point_xyz=problem.track.point(np.array([s_from]))[0], samples=np.zeros((0, 4)),
                            flags=np.zeros(0, np.uint8))
    path = plan_layer(sub, checker, planner, int(seed) * 1_000_003 + tag, starts=starts)
    nodes = path.nodes.copy()
    # the first node's yaw on the robot's own (unwrapped) yaw: the reference starts where it is
    nodes[:, 2] += 2 * math.pi * round((pose[2] - nodes[0, 2]) / (2 * math.pi))
    if moved > 0.0:  # RRT* chose one of the nearest valid roots
        moved = float(np.hypot(*(nodes[0, :2] - pose[:2])))
    t1 = time.perf_counter()
    s = np.asarray(layer_s_m, dtype=float)
    t = np.asarray(layer_t_s, dtype=float)
    keep = s > s_from + 1e-9
    s_rest = np.concatenate([[s_from], s[keep]])
    t_rest = np.concatenate([[np.interp(s_from, s, t)], t[keep]])
    ref, smooth_t = smooth_layer(problem.layer, nodes, s_rest, t_rest, checker, smooth,
                                 smoothing_rng(seed, problem.layer * 7919 + tag))
    t2 = time.perf_counter()
    reg = feasible_regions(problem.layer, ref.nodes, ref.t_s, ref.s_m, ref.xyyaw, validity, regions.epsilon_m,
                           regions.epsilon_rad, regions.cap_m, regions.cap_rad, regions.extra_spacing_m,
                           regions.shape)
    t3 = time.perf_counter()
    stats = {"start_moved_m": moved, "nodes_tcpp": float(len(nodes)), "nodes": float(len(ref.nodes)),
             "graph_vertices": path.stats["graph_vertices"], "region_zero_width_fraction":
             reg.stats["region_zero_width_fraction"]}
    return Replanned(ref, reg, ref.nodes[0, :3].copy(), stats,
                     {"plan_s": t1 - t0, "smooth_s": t2 - t1, "regions_s": t3 - t2, "replan_s": t3 - t0,
                      "shortcut_s": smooth_t["shortcut_time_s"], "relax_s": smooth_t["relax_time_s"]})
