"""Task-consistent path planning (TCPP, Sec. IV-A) of one layer with OMPL's RRT*.

RRT* grows a tree over the chart space of :mod:`armstone.plan.space` from a set of valid start
states at the layer's first ``s`` until a branch reaches its last ``s``; then it keeps running,
rewiring, until the tree has grown by ``graph_growth`` (2: "until the size of the underlying graph
has doubled"). Each edge is a straight base motion checked densely against isValid.

The result is a :class:`~armstone.plan.path.BasePath`: nodes ``(x, y, theta, s)`` in world
coordinates with ``theta`` unwrapped, and the planner's statistics.
"""

from __future__ import annotations

import math
import time

import numpy as np

from armstone.plan.chart import valid_at
from armstone.plan.diagnose import find_stuck
from armstone.plan.distance import path_length
from armstone.plan.path import BasePath
from armstone.plan.problem import LayerProblem
from armstone.plan.tcpp_settings import TcppSettings
from armstone.plan.validity import MotionChecker, unwrap_nodes


def seeds_for(seed: int, layer: int) -> tuple[int, np.random.Generator]:
    """OMPL seed (1 .. 2**32-1) and numpy generator of one layer, from ``(seed, layer)`` only."""
    ss = np.random.SeedSequence([int(seed), int(layer), 0x7C99])
    ompl_seed = int(ss.generate_state(1, dtype=np.uint32)[0]) or 1
    return ompl_seed, np.random.default_rng(ss.spawn(1)[0])


def plan_layer(problem: LayerProblem, checker: MotionChecker, settings: TcppSettings, seed: int,
               starts: np.ndarray | None = None) -> BasePath:
    """Plan the base path of one layer.

    Parameters
    ----------
    problem : LayerProblem
        The layer's print path, chart box and isValid.
    checker : MotionChecker
        Dense check of straight base motions over ``problem.validity`` (``require_progress``).
    settings : TcppSettings
    seed : int
        Same seed, same path (in this process or any other).
    starts : ndarray, shape (k, 4), optional
        RRT*'s roots as chart states ``(s, q_x, q_y, psi)`` at ``problem.bounds.s_lo`` (a re-plan
        from where the robot is, :mod:`armstone.plan.replan`); the first node then stays one of
        them. Default: ``settings.start_samples`` valid states drawn there.

    Returns
    -------
    BasePath

    Raises
    ------
    PlanningStuck
        A print point has no valid base pose, or the planner ran out of time; names the layer,
        ``s`` and the reason.
    """
    import ompl.base as ob
    import ompl.util as ou

    from armstone.plan import space as sp

    layer, track, bounds, validity = problem.layer, problem.track, problem.bounds, problem.validity
    t_begin = time.perf_counter()
    ompl_seed, rng = seeds_for(seed, layer)
    find_stuck(layer, track, bounds, validity, settings, checker.resolution_m, rng, mode="precheck")
    t_precheck = time.perf_counter() - t_begin
    fixed_start = starts is not None
    if starts is None:
        starts = valid_at(track, bounds, validity, bounds.s_lo, settings.start_samples, rng,
                          settings.sample_batch, settings.sample_batches)
    goals = valid_at(track, bounds, validity, bounds.s_hi, settings.goal_samples, rng,
                     settings.sample_batch, settings.sample_batches)
    for pool, s_end in ((starts, bounds.s_lo), (goals, bounds.s_hi)):
        if len(pool) == 0:
            find_stuck(layer, track, bounds, validity, settings, checker.resolution_m, rng, mode="ends", s_from=s_end)

    level = ou.getLogLevel()
    ou.setLogLevel(ou.LOG_WARN)
    try:
        sp.seed_ompl(ompl_seed)
        # goal and validator are Python objects OMPL holds: the names keep them alive while it plans
        si, pdef, goal, objective, planner, mv = _rrt_star(problem, checker, settings, starts, goals, rng)

        remaining = settings.time_limit_s - (time.perf_counter() - t_begin)
        t0 = time.perf_counter()
        planner.solve(ob.timedPlannerTerminationCondition(max(remaining, 1e-3)))
        t_first = time.perf_counter() - t0
        if not pdef.hasExactSolution():
            front = float(np.max(sp.vertex_s(planner, si)))
            find_stuck(layer, track, bounds, validity, settings, checker.resolution_m, rng, mode="frontier",
                       s_from=front, elapsed_s=time.perf_counter() - t_begin)
        n_first = sp.vertex_count(planner, si)
        it_first = planner.numIterations()
        cost_first = pdef.getSolutionPath().cost(objective).value()

        target = int(math.ceil(settings.graph_growth * n_first))
        grown = _grow(planner, si, target, settings.time_limit_s - (time.perf_counter() - t_begin))
        t_total = time.perf_counter() - t0
        path = pdef.getSolutionPath()
        chart = np.array([sp.read_chart(path.getState(i)) for i in range(path.getStateCount())])
        timings = {
            "time_to_first_s": t_first,
            "planning_time_s": t_total,
            "precheck_s": t_precheck,
            "total_s": time.perf_counter() - t_begin,
        }
        stats = {
            "success": 1.0,
            "graph_vertices_first": float(n_first),
            "graph_vertices": float(sp.vertex_count(planner, si)),
            "graph_doubled": float(grown),
            "iterations": float(planner.numIterations()),
            "iterations_first": float(it_first),
            "cost_first": float(cost_first),
            "cost": float(path.cost(objective).value()),
            "motion_checks": float(mv.calls),
            "states_checked": float(checker.checked_states),
            "start_states": float(len(starts)),
        }
    finally:
        ou.setLogLevel(level)
    # the scalar conversion, bit for bit the one the motion validator checked
    nodes = unwrap_nodes(np.array([(*track.world_from_chart_scalar(*c), c[0]) for c in chart]))
    nodes, stats["ends_settled"] = settle_ends(nodes, track, checker, settings.distance_weights,
                                               settle_start=not fixed_start)
    stats["path_length"] = path_length(nodes, settings.distance_weights)
    stats["nodes"] = float(len(nodes))
    return BasePath(layer=layer, nodes=nodes, stats=stats, timings=timings)


def _rrt_star(problem: LayerProblem, checker: MotionChecker, settings: TcppSettings, starts, goals, rng):
    """OMPL's RRT* over the layer's chart space, with isValid, the dense motion check, the start
    states, the end-of-layer goal and the objective; set up, not yet solved (OMPL seeded by the caller)."""
    import ompl.base as ob
    import ompl.geometric as og

    from armstone.plan import space as sp

    track, bounds, validity = problem.track, problem.bounds, problem.validity
    space = sp.chart_space(bounds, settings.weight_s, settings.weight_offset, settings.weight_yaw)
    si = ob.SpaceInformation(space)
    si.setStateValidityChecker(lambda st: validity.is_valid(*track.world_from_chart_scalar(*sp.read_chart(st)),
                                                               st[0][0]))
    checker.checked_states = 0
    mv = sp.TcppMotionValidator(si, track, checker)
    si.setMotionValidator(mv)
    si.setup()
    pdef = ob.ProblemDefinition(si)
    for chart in starts:
        st = si.allocState()
        sp.write_chart(st, chart)
        pdef.addStartState(st)
    goal = sp.EndOfLayerGoal(si, bounds.s_hi, settings.weight_s, goals, rng)
    pdef.setGoal(goal)
    if settings.objective == "tcpp":
        objective = sp.TcppObjective(si, track, settings.distance_weights)
    else:
        objective = ob.PathLengthOptimizationObjective(si)
    objective.setCostThreshold(ob.Cost(math.inf))  # phase 1: stop at the first solution
    pdef.setOptimizationObjective(objective)
    planner = og.RRTstar(si)
    planner.setRange(settings.range)
    planner.setGoalBias(settings.goal_bias)
    planner.setRewireFactor(settings.rewire_factor)
    planner.setProblemDefinition(pdef)
    planner.setup()
    return si, pdef, goal, objective, planner, mv


def _grow(planner, si, target: int, time_left_s: float) -> bool:
    """Continue RRT* until the graph has ``target`` vertices; False if the time ran out first."""
    import ompl.base as ob

    from armstone.plan import space as sp

    if time_left_s <= 0.0:
        return False
    pdef = planner.getProblemDefinition()
    pdef.getOptimizationObjective().setCostThreshold(ob.Cost(0.0))  # never "good enough": keep going
    state = {"count": sp.vertex_count(planner, si), "wait": 0}

    def reached() -> bool:
        # RRT* adds at most one vertex per iteration, so the graph cannot reach the target within
        # (target - count) iterations of the last poll: poll again only then.
        if state["wait"] > 0:
            state["wait"] -= 1
            return False
        state["count"] = sp.vertex_count(planner, si)
        if state["count"] >= target:
            return True
        state["wait"] = target - state["count"] - 1
        return False

    done = ob.PlannerTerminationCondition(reached)
    timed = ob.timedPlannerTerminationCondition(time_left_s)
    planner.solve(ob.plannerOrTerminationCondition(done, timed))
    return state["count"] >= target



def settle_ends(nodes: np.ndarray, track, checker: MotionChecker, weights,
                settle_start: bool = True) -> tuple[np.ndarray, float]:
    """Move the path's free ends next to their neighbours where that is valid and shorter.

    The layer's first and last base poses are free (any valid pose at the first and last ``s``),
    but RRT* picks them from a finite pool of samples, so the last edge often detours to a far
    goal sample. Each end is offered the pose that keeps its neighbour's place relative to the
    print (the neighbour's chart state ``(q, psi)`` at the end's ``s``); it is taken when the
    motion to it is valid and the authors' distance of that edge is smaller.

    Parameters
    ----------
    nodes : ndarray, shape (k, 4)
    track : LayerTrack
    checker : MotionChecker
    weights : tuple of 5 floats
    settle_start : bool
        Offer the first end too (False: it is where the robot is, and stays).

    Returns
    -------
    nodes : ndarray, shape (k, 4)
    moved : float
        How many ends moved (0, 1 or 2).
    """
    from armstone.plan.distance import tcpp_distance

    nodes = np.array(nodes, dtype=float)
    if len(nodes) < 3:
        return nodes, 0.0
    moved = 0
    for end, nb in ((len(nodes) - 1, len(nodes) - 2), (0, 1))[: 2 if settle_start else 1]:
        chart = track.chart_from_world(nodes[nb : nb + 1])[0]
        chart[0] = nodes[end, 3]
        cand = np.array([*track.world_from_chart_scalar(*chart), nodes[end, 3]])
        a, b = (nodes[nb], cand) if end > nb else (cand, nodes[nb])
        old = (nodes[nb], nodes[end]) if end > nb else (nodes[end], nodes[nb])
        if not checker.validity.is_valid(*cand) or not checker.check(a, b):
            continue
        if tcpp_distance(a, b, weights) < tcpp_distance(*old, weights):
            nodes[end] = cand
            moved += 1
    return unwrap_nodes(nodes), float(moved)
