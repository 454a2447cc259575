"""isValid and the dense motion checks, on the analytic corridor and on analytic sets."""

from __future__ import annotations

import math

import numpy as np
import pytest

from armstone.plan.validity import COLLISION, REACH, MotionChecker, unwrap_nodes, wrap_angle


class HalfPlane:
    """Valid where x <= limit (a validity whose answer is known everywhere)."""

    def __init__(self, limit: float) -> None:
        self.limit = limit

    def is_valid(self, x, y, theta, s):
        return x <= self.limit

    def valid_many(self, states):
        return np.asarray(states)[:, 0] <= self.limit

    def reasons(self, states):
        return np.where(self.valid_many(states), 0, COLLISION).astype(np.uint8)


def _random_states(problem, rng, n):
    chart = problem.bounds.sample(n, rng)
    return problem.track.world_from_chart(chart)


def test_scalar_and_vectorised_validity_agree(corridor):
    problem, _ = corridor
    rng = np.random.default_rng(0)
    states = _random_states(problem, rng, 2000)
    vec = problem.validity.valid_many(states)
    scalar = np.array([problem.validity.is_valid(*b) for b in states])
    assert np.array_equal(vec, scalar)
    assert 0.05 < vec.mean() < 0.95  # both outcomes are exercised
    flags = problem.validity.reasons(states)
    assert np.array_equal(flags == 0, vec)
    ri = problem.validity.ri(states)
    assert np.array_equal((flags & REACH) != 0, ri < problem.validity.ri_bound)


def test_collision_means_material_printed_before_s(corridor):
    problem, _ = corridor
    v = problem.validity
    rng = np.random.default_rng(1)
    states = _random_states(problem, rng, 3000)
    first = v.footprint.first_order(states[:, 0], states[:, 1], states[:, 2])
    flags = v.reasons(states)
    assert np.array_equal((flags & COLLISION) != 0, first < states[:, 3])
    # the same pose is free earlier in the print than the material under it
    hit = np.flatnonzero(np.isfinite(first))[:50]
    earlier = states[hit].copy()
    earlier[:, 3] = first[hit] * 0.999
    assert not np.any(v.reasons(earlier) & COLLISION)


@pytest.mark.parametrize("seed", range(5))
def test_motion_states_are_dense_and_end_at_b(seed):
    rng = np.random.default_rng(seed)
    checker = MotionChecker(HalfPlane(10.0), resolution_m=0.02, resolution_rad=0.03)
    for _ in range(50):
        a = rng.normal(size=4)
        b = a + rng.normal(size=4)
        st = checker.states(a, b)
        assert np.allclose(st[-1, [0, 1, 3]], b[[0, 1, 3]])
        assert math.isclose(math.cos(st[-1, 2] - b[2]), 1.0, abs_tol=1e-12)
        full = np.vstack([a, st])
        step = np.diff(full, axis=0)
        assert np.all(np.hypot(step[:, 0], step[:, 1]) <= 0.02 + 1e-12)
        assert np.all(np.abs(step[:, 3]) <= 0.02 + 1e-12)
        assert np.all(np.abs(step[:, 2]) <= 0.03 + 1e-12)
        assert np.all(np.abs(step[:, 2]) <= math.pi / len(step) + 1e-12)  # the short way round


@pytest.mark.parametrize("seed", range(5))
def test_check_is_all_of_the_checked_states(seed):
    rng = np.random.default_rng(seed)
    limit = 0.3
    checker = MotionChecker(HalfPlane(limit), 0.01, 0.01, require_progress=False)
    for _ in range(100):
        a = np.array([rng.uniform(-1, limit), *rng.normal(size=3)])
        b = a + rng.normal(scale=[0.5, 0.2, 0.5, 0.2])
        want = bool(np.all(checker.states(a, b)[:, 0] <= limit))
        assert checker.check(a, b) == want


def test_progress_is_required_in_tcpp():
    checker = MotionChecker(HalfPlane(1.0), 0.01, 0.01)
    a = np.zeros(4)
    assert checker.check(a, np.array([0.1, 0.0, 0.0, 0.1]))
    assert not checker.check(a, np.array([0.1, 0.0, 0.0, 0.0]))
    assert not checker.check(a, np.array([0.1, 0.0, 0.0, -0.1]))


def test_unwrap_takes_the_short_way():
    nodes = np.array([[0, 0, 3.0, 0], [0, 0, -3.0, 1], [0, 0, 3.1, 2], [0, 0, 0.0, 3]])
    out = unwrap_nodes(nodes)
    assert np.all(np.abs(np.diff(out[:, 2])) < math.pi)
    assert np.allclose(np.cos(out[:, 2] - nodes[:, 2]), 1.0)
    assert wrap_angle(math.pi) == pytest.approx(-math.pi)


def test_footprint_probes_shrink_the_valid_set_to_states_whose_probes_are_free(corridor):
    from armstone.plan.problem import ValiditySpec
    from armstone.plan.validity import TaskValidity

    problem, _ = corridor
    v = problem.validity
    probes = ValiditySpec(footprint_probe_m=0.03, footprint_probe_rad=0.03).probes()
    assert probes.shape == (6, 3) and ValiditySpec().probes().shape == (0, 3)
    probed = TaskValidity(v.track, v.reach, v.footprint, v.order_at_s0, v.ri_bound, probes)
    rng = np.random.default_rng(5)
    states = _random_states(problem, rng, 3000)
    plain, with_probes = v.valid_many(states), probed.valid_many(states)
    assert np.array_equal(with_probes, [probed.is_valid(*b) for b in states])
    assert not np.any(with_probes & ~plain)  # a subset
    assert np.any(plain & ~with_probes)  # and a strict one near the material
    flags = probed.reasons(states)
    assert np.array_equal(flags == 0, with_probes)
    ok = states[with_probes]
    c, s = np.cos(ok[:, 2]), np.sin(ok[:, 2])
    for dx, dy, dyaw in probes:  # every probe pose of a valid state is off earlier material
        first = v.footprint.first_order(ok[:, 0] + c * dx - s * dy, ok[:, 1] + s * dx + c * dy, ok[:, 2] + dyaw)
        assert np.all(first >= v.order_at_s0 + ok[:, 3])
