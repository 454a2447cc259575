"""The authors' distance: infinite backwards in s, a weighted norm forwards."""

from __future__ import annotations

import numpy as np
import pytest

from armstone.plan.distance import path_length, tcpp_distance
from armstone.plan.distance_weights import AUTHORS_NODE_WEIGHTS, AUTHORS_WEIGHTS


@pytest.mark.parametrize("seed", range(5))
def test_infinite_exactly_when_s_does_not_increase(seed):
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(500, 4))
    b = rng.normal(size=(500, 4))
    b[:50, 3] = a[:50, 3]  # equal s
    d = tcpp_distance(a, b)
    assert np.all(np.isinf(d) == (b[:, 3] <= a[:, 3]))


@pytest.mark.parametrize("seed", range(5))
def test_forward_distance_is_the_weighted_norm_of_the_embedding(seed):
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(200, 4))
    b = a + np.abs(rng.normal(size=(200, 4)))
    w = np.array(AUTHORS_NODE_WEIGHTS)
    emb = lambda q: np.stack([q[:, 0], q[:, 1], np.cos(q[:, 2]), np.sin(q[:, 2]), q[:, 3]], axis=1)  # noqa: E731
    want = np.sqrt(np.sum(w * (emb(b) - emb(a)) ** 2, axis=1))  # TCPPBasic +RRT/Node.m dist
    assert np.allclose(tcpp_distance(a, b), want)
    assert np.allclose(tcpp_distance(a, b, tuple(w)), np.linalg.norm(w * (emb(b) - emb(a)), axis=1))
    # a full turn of yaw costs nothing; the distance of a pure s step is sqrt(0.1) * ds
    c = b.copy()
    c[:, 2] += 2 * np.pi
    assert np.allclose(tcpp_distance(a, c), tcpp_distance(a, b))
    pure = a.copy()
    pure[:, 3] += 2.0
    assert np.allclose(tcpp_distance(a, pure), 2.0 * np.sqrt(0.1))


def test_triangle_inequality_forwards():
    rng = np.random.default_rng(7)
    a = rng.normal(size=(300, 4))
    b = a + np.abs(rng.normal(size=(300, 4)))
    c = b + np.abs(rng.normal(size=(300, 4)))
    assert np.all(tcpp_distance(a, c) <= tcpp_distance(a, b) + tcpp_distance(b, c) + 1e-12)


def test_path_length_sums_edges_and_is_infinite_when_s_stalls():
    nodes = np.array([[0, 0, 0, 0], [1, 0, 0, 1], [1, 1, 0, 2.0]])
    assert path_length(nodes) == pytest.approx(2 * np.sqrt(1.0 + 0.1))  # sqrt(1 * 1^2 + 0.1 * 1^2) an edge
    nodes[2, 3] = 1.0
    assert np.isinf(path_length(nodes))
    with pytest.raises(ValueError):
        tcpp_distance(nodes[0], nodes[1], weights=(1, 1, 1))


def test_stage_defaults_are_the_authors_distance():
    from armstone.stages.smooth import SmoothConfig
    from armstone.stages.tcpp import TcppConfig

    assert np.allclose(TcppConfig().planner.distance_weights, AUTHORS_WEIGHTS)
    assert np.allclose(SmoothConfig().distance_weights, AUTHORS_WEIGHTS)
