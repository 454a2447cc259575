"""Re-planning the rest of a layer from the robot's pose (armstone.plan.replan) with OMPL's RRT*."""

from __future__ import annotations

import numpy as np
import pytest

from armstone.plan.replan import PrintedUpTo, RegionParams, replan_rest
from armstone.plan.smooth_settings import SmoothSettings
from armstone.plan.tcpp import TcppSettings, plan_layer

FAST = TcppSettings(range=0.3, time_limit_s=30, graph_growth=1.0)
REGIONS = RegionParams(0.03, 0.03, 0.25, 0.2, 0.25, "asymmetric")
SMOOTH = SmoothSettings(relax_passes=2)


@pytest.fixture(scope="module")
def planned(corridor):
    problem, checker = corridor
    return plan_layer(problem, checker, FAST, seed=0).nodes


def _pose_at(nodes, s):
    return np.array([np.interp(s, nodes[:, 3], nodes[:, k]) for k in range(3)])


@pytest.mark.parametrize("seed", range(3))
def test_the_rest_starts_where_the_robot_is_and_is_densely_valid(corridor, planned, seed):
    problem, checker = corridor
    s_from = 0.4 * problem.bounds.s_hi
    pose = _pose_at(planned, s_from) + np.array([0.0, 0.03, 0.05])  # knocked 3 cm aside and turned
    assert problem.validity.is_valid(*pose, s_from)
    s_task = np.linspace(problem.bounds.s_lo, problem.bounds.s_hi, 400)
    out = replan_rest(problem, 0.02, 0.02, s_from, s_from + 0.01, pose, s_task, s_task / 0.03, FAST, SMOOTH,
                      REGIONS, seed)
    ref = out.reference
    assert np.allclose(ref.xyyaw[0], pose) and out.stats["start_moved_m"] == 0.0
    assert ref.s_m[0] == pytest.approx(s_from) and ref.s_m[-1] == pytest.approx(problem.bounds.s_hi)
    assert ref.t_s[0] == pytest.approx(s_from / 0.03)
    validity = PrintedUpTo(problem.validity, s_from + 0.01)
    assert checker.__class__(validity, 0.02, 0.02).check_path(ref.nodes)
    assert out.regions.t_s.shape == ref.t_s.shape and np.all(out.regions.r_plus >= 0)
    assert 0 < out.timings["plan_s"] <= out.timings["replan_s"]


def test_an_invalid_pose_resumes_from_the_nearest_valid_start(corridor, planned):
    problem, _ = corridor
    s_from = 0.5 * problem.bounds.s_hi
    pose = _pose_at(planned, s_from) + np.array([0.0, 0.0, np.pi])  # facing away: the arm cannot reach
    assert not problem.validity.is_valid(*pose, s_from)
    s_task = np.linspace(problem.bounds.s_lo, problem.bounds.s_hi, 400)
    out = replan_rest(problem, 0.02, 0.02, s_from, s_from, pose, s_task, s_task / 0.03, FAST, SMOOTH, REGIONS, 0)
    assert problem.validity.is_valid(*out.start_xyyaw, s_from)
    assert out.stats["start_moved_m"] == pytest.approx(float(np.hypot(*(out.start_xyyaw[:2] - pose[:2]))))


def test_printed_material_counts_as_printed_up_to_s_printed(corridor):
    problem, _ = corridor
    v = problem.validity
    rng = np.random.default_rng(3)
    s = rng.uniform(0.2, 1.8, 4000)
    chart = problem.bounds.sample(4000, rng)
    chart[:, 0] = s
    states = problem.track.world_from_chart(chart)
    later = PrintedUpTo(v, 1.9)
    plain, more = v.valid_many(states), later.valid_many(states)
    assert not np.any(more & ~plain)  # printing more only ever removes valid states
    assert np.array_equal(more, [later.is_valid(*st) for st in states])
    assert np.array_equal(PrintedUpTo(v, 0.0).valid_many(states), plain)  # nothing extra printed: the plan's
    assert np.array_equal(later.reasons(states) == 0, more)
