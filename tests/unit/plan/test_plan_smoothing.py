"""Shortcut and relax (Sec. IV-A, Eq. 5) keep the path valid; their own properties."""

from __future__ import annotations

import numpy as np
import pytest

from armstone.plan.distance import tcpp_distance
from armstone.plan.relax import relax, relax_cost
from armstone.plan.shortcut import shortcut
from armstone.plan.tcpp import TcppSettings, plan_layer


@pytest.fixture(scope="module")
def planned(corridor):
    problem, checker = corridor
    return plan_layer(problem, checker, TcppSettings(range=0.3, time_limit_s=60), seed=3)


def _jagged(problem, checker, rng, k=40):
    """A valid path with many nodes: the planned path resampled and jittered where still valid."""
    s = np.linspace(problem.bounds.s_lo, problem.bounds.s_hi, k)
    good = None
    for _ in range(200):
        chart = np.stack([s, np.full(k, 0.85), np.zeros(k), np.full(k, -np.pi / 2)], axis=1)
        chart[1:-1, 1:3] += rng.normal(scale=0.02, size=(k - 2, 2))
        nodes = problem.track.world_from_chart(chart)
        if checker.check_path(nodes):
            good = nodes
            break
    assert good is not None
    return good


def test_shortcut_keeps_the_ends_and_validity(corridor):
    problem, checker = corridor
    rng = np.random.default_rng(0)
    nodes = _jagged(problem, checker, rng)
    out = shortcut(nodes, checker, np.random.default_rng(1))
    assert len(out) < len(nodes)
    assert np.allclose(out[[0, -1]][:, [0, 1, 3]], nodes[[0, -1]][:, [0, 1, 3]])
    assert checker.check_path(out)
    # every kept node is one of the input nodes
    assert all(np.any(np.all(np.isclose(nodes[:, [0, 1, 3]], n[[0, 1, 3]]), axis=1)) for n in out)


def test_shortcut_is_seeded(corridor):
    problem, checker = corridor
    nodes = _jagged(problem, checker, np.random.default_rng(2))
    a = shortcut(nodes, checker, np.random.default_rng(5))
    b = shortcut(nodes, checker, np.random.default_rng(5))
    assert np.array_equal(a, b)


def test_relax_keeps_validity_order_and_ends(corridor):
    problem, checker = corridor
    nodes = _jagged(problem, checker, np.random.default_rng(3), k=25)
    out, info = relax(nodes, checker, np.random.default_rng(4), radius=0.05, samples=15, passes=10)
    assert info["moves"] > 0
    assert np.array_equal(out[[0, -1]], nodes[[0, -1]])
    assert np.all(np.diff(out[:, 3]) > 0)
    assert checker.check_path(out)
    assert np.all(np.linalg.norm(out - nodes, axis=1) <= 10 * 0.05 + 1e-9)  # at most one radius per pass
    assert info["cost_after"] < info["cost_before"]


def test_each_relax_move_lowers_the_node_cost(corridor):
    """One node, one pass: the kept candidate has the lowest Eq. 5 cost among the valid ones."""
    problem, checker = corridor
    nodes = _jagged(problem, checker, np.random.default_rng(6), k=3)
    before = relax_cost(nodes[0], nodes[1], nodes[2])[0]
    out, info = relax(nodes, checker, np.random.default_rng(7), passes=1)
    after = relax_cost(out[0], out[1], out[2])[0]
    assert after <= before
    assert (info["moves"] == 1) == (after < before)


@pytest.mark.parametrize("seed", range(3))
def test_relax_cost_of_a_uniform_straight_motion(seed):
    rng = np.random.default_rng(seed)
    a = rng.normal(size=4)
    step = np.abs(rng.normal(size=4))
    step[2] = 0.0
    b, c = a + step, a + 2 * step
    d = tcpp_distance(a, b)
    # first term: speed over the segment; second: change of speed, zero here
    assert relax_cost(a, b, c)[0] == pytest.approx(2 * d / (2 * step[3]))
    # a candidate outside (s_prev, s_next) is never chosen: infinite cost
    bad = b.copy()
    bad[3] = c[3] + 0.1
    assert np.isinf(relax_cost(a, bad, c)[0])


def test_planned_path_smooths_into_a_valid_shorter_path(corridor, planned):
    problem, checker = corridor
    from armstone.plan.distance import path_length

    out = shortcut(planned.nodes, checker, np.random.default_rng(0))
    out, _ = relax(out, checker, np.random.default_rng(0))
    assert checker.check_path(out)
    assert path_length(out) <= path_length(planned.nodes) + 1e-9


def test_the_authors_relax_samples_s_over_the_whole_gap_and_leaves_s_out_of_the_cost(corridor):
    from armstone.plan.relax import _gaussian_gap

    rng = np.random.default_rng(11)
    centre = np.array([1.0, 2.0, 0.3, 5.0])
    pts = _gaussian_gap(centre, 0.05, 4.0, 7.0, 4000, rng)
    assert np.all((pts[:, 3] > 4.0) & (pts[:, 3] < 7.0))
    assert pts[:, 3].min() < 4.05 and pts[:, 3].max() > 6.95  # the whole gap, not a ball about s_i
    assert np.allclose(pts[:, :3].std(axis=0), 0.05, rtol=0.1)
    assert np.allclose(pts[:, :3].mean(axis=0), centre[:3], atol=0.005)
    # without the s term, a pure s shift of the middle node costs nothing in the velocity term
    a, b, c = np.zeros(4), np.array([0.1, 0.0, 0.0, 1.0]), np.array([0.2, 0.0, 0.0, 2.0])
    w = (1.0, 1.0, 0.3, 0.3, 0.1)
    assert relax_cost(a, b, c, w, s_in_cost=False)[0] == pytest.approx(2 * 0.1 / 2.0)
    assert relax_cost(a, b, c, w, s_in_cost=True)[0] > relax_cost(a, b, c, w, s_in_cost=False)[0]
    assert relax_cost(a, b, c, w, s_in_cost=False)[0] == pytest.approx(relax_cost(a, b, c, (1, 1, 0.3, 0.3, 0.0))[0])
    # and the whole pass keeps TCPP's guarantees
    problem, checker = corridor
    nodes = _jagged(problem, checker, np.random.default_rng(3), k=25)
    out, info = relax(nodes, checker, np.random.default_rng(4), radius=0.05, samples=15, passes=10,
                      sampling="gaussian_gap", s_in_cost=False)
    assert info["moves"] > 0 and info["cost_after"] < info["cost_before"]
    assert np.array_equal(out[[0, -1]], nodes[[0, -1]]) and np.all(np.diff(out[:, 3]) > 0)
    assert checker.check_path(out)
    with pytest.raises(ValueError, match="sampling"):
        relax(nodes, checker, np.random.default_rng(4), sampling="cube")
