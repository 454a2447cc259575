"""The drive between two layers: SE(2) planning with the whole print so far as obstacle.

From the last base pose of layer ``L`` to the first of layer ``L + 1``, with the footprint off all
material printed before layer ``L + 1`` starts. Nothing is printed on the way, so there is no
reach condition and ``s`` does not move. A straight drive is tried first; otherwise OMPL's
RRT-Connect finds a path, which the paper's shortcut then trims.
"""

from __future__ import annotations

import math
import time

import numpy as np

from armstone.errors import InputError
from armstone.plan.path import Transit
from armstone.plan.shortcut import shortcut
from armstone.plan.transit_settings import TransitSettings
from armstone.plan.validity import COLLISION, FootprintLookup, MotionChecker


class FootprintClear:
    """isValid of a transit: the footprint covers no material printed before ``order``.

    States are ``(x, y, theta, s)``; ``s`` is ignored.
    """

    def __init__(self, footprint: FootprintLookup, order: float) -> None:
        self.footprint = footprint
        self.order = float(order)
        self._fo = footprint.first_order_scalar

    def is_valid(self, x: float, y: float, theta: float, s: float = 0.0) -> bool:
        return self._fo(x, y, theta) >= self.order

    def valid_many(self, states: np.ndarray) -> np.ndarray:
        states = np.asarray(states, dtype=float).reshape(-1, 4)
        return self.footprint.first_order(states[:, 0], states[:, 1], states[:, 2]) >= self.order

    def reasons(self, states: np.ndarray) -> np.ndarray:
        return np.where(self.valid_many(states), 0, COLLISION).astype(np.uint8)


def plan_transit(
    from_layer: int,
    start_xyyaw: np.ndarray,
    goal_xyyaw: np.ndarray,
    validity: FootprintClear,
    print_lo_xy: np.ndarray,
    print_hi_xy: np.ndarray,
    settings: TransitSettings,
    ompl_seed: int,
    rng: np.random.Generator,
) -> Transit:
    """Plan the drive from the end of layer ``from_layer`` to the start of the next.

    Parameters
    ----------
    from_layer : int
    start_xyyaw, goal_xyyaw : array-like, shape (3,)
    validity : FootprintClear
    print_lo_xy, print_hi_xy : array-like, shape (2,)
        Bounding box of the print.
    settings : TransitSettings
    ompl_seed : int
        Seed of OMPL's generator (see :func:`armstone.plan.space.seed_ompl`).
    rng : numpy.random.Generator
        For the shortcut's visiting order.

    Raises
    ------
    InputError
        No collision-free drive was found.
    """
    start = np.array([*np.asarray(start_xyyaw, float), 0.0])
    goal = np.array([*np.asarray(goal_xyyaw, float), 0.0])
    checker = MotionChecker(validity, settings.resolution_m, settings.resolution_rad, require_progress=False)
    where = f"the drive from the end of layer {from_layer} to the start of layer {from_layer + 1}"
    for name, st in (("end", start), ("start", goal)):
        if not validity.is_valid(*st):
            raise InputError(f"{where}: the base pose at the {name} stands on printed material")
    t0 = time.perf_counter()
    if checker.check(start, goal):
        path = np.stack([start, goal])
        stats = {"direct": 1.0}
    else:
        path = _rrt_connect(start, goal, validity, checker, print_lo_xy, print_hi_xy, settings, ompl_seed)
        if path is None:
            raise InputError(
                f"{where}: no collision-free drive found in {settings.time_limit_s:.0f} s; the print may enclose "
                "the base (raise the transit time limit, or change where layers start)"
            )
        path = shortcut(path, checker, rng, passes=settings.shortcut_passes)
        stats = {"direct": 0.0}
    xy = path[:, :2]
    stats["length_m"] = float(np.sum(np.linalg.norm(np.diff(xy, axis=0), axis=1)))
    stats["waypoints"] = float(len(path))
    return Transit(from_layer, from_layer + 1, path[:, :3], stats, {"planning_time_s": time.perf_counter() - t0})


def _rrt_connect(start, goal, validity, checker, lo, hi, settings: TransitSettings, ompl_seed: int):
    import ompl.base as ob
    import ompl.geometric as og
    import ompl.util as ou

    from armstone.plan.space import seed_ompl

    lo = np.minimum(np.minimum(lo, start[:2]), goal[:2]) - settings.margin_m
    hi = np.maximum(np.maximum(hi, start[:2]), goal[:2]) + settings.margin_m
    level = ou.getLogLevel()
    ou.setLogLevel(ou.LOG_WARN)
    try:
        seed_ompl(ompl_seed)
        space = ob.SE2StateSpace()
        b = ob.RealVectorBounds(2)
        for k in range(2):
            b.setLow(k, float(lo[k]))
            b.setHigh(k, float(hi[k]))
        space.setBounds(b)
        si = ob.SpaceInformation(space)
        si.setStateValidityChecker(lambda st: validity.is_valid(st.getX(), st.getY(), st.getYaw()))

        class _Motion(ob.MotionValidator):
            def checkMotion(self, a, b):  # noqa: N802
                return checker.check(
                    np.array((a.getX(), a.getY(), a.getYaw(), 0.0)), np.array((b.getX(), b.getY(), b.getYaw(), 0.0))
                )

        mv = _Motion(si)
        si.setMotionValidator(mv)
        si.setup()
        pdef = ob.ProblemDefinition(si)
        s0, s1 = si.allocState(), si.allocState()
        for st, v in ((s0, start), (s1, goal)):
            st.setX(float(v[0]))
            st.setY(float(v[1]))
            st.setYaw(float(math.remainder(v[2], 2 * math.pi)))
        pdef.setStartAndGoalStates(s0, s1)
        planner = og.RRTConnect(si)
        planner.setRange(settings.range_m)
        planner.setProblemDefinition(pdef)
        planner.setup()
        planner.solve(ob.timedPlannerTerminationCondition(settings.time_limit_s))
        if not pdef.hasExactSolution():
            return None
        p = pdef.getSolutionPath()
        pts = np.array([(p.getState(i).getX(), p.getState(i).getY(), p.getState(i).getYaw(), 0.0)
                        for i in range(p.getStateCount())])
    finally:
        ou.setLogLevel(level)
    pts[0], pts[-1] = start, goal
    for i in range(1, len(pts)):  # unwrap yaw, the short way as the motions were checked
        pts[i, 2] = pts[i - 1, 2] + math.remainder(pts[i, 2] - pts[i - 1, 2], 2 * math.pi)
    return pts
