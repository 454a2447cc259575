"""Batched DLS IK: converges on reachable targets, respects limits, agrees with FK."""

from __future__ import annotations

import numpy as np

from armstone.robot.batch_ik import solve_axis_ik
from armstone.robot.kinematics import ArmKinematics


def test_converges_from_nearby_seeds_and_reports_honestly(model):
    kin = ArmKinematics.from_model(model)
    rng = np.random.default_rng(0)
    qt = rng.uniform(model.q_lower, model.q_upper, (2000, kin.n))
    T = kin.fk(qt)
    q0 = qt + rng.normal(0.0, 0.1, qt.shape)
    q, ok = solve_axis_ik(kin, T[:, :3, 3], T[:, :3, 2], q0, model.q_lower, model.q_upper)
    assert ok.mean() > 0.97
    T2 = kin.fk(q)
    assert np.all(np.linalg.norm(T2[ok, :3, 3] - T[ok, :3, 3], axis=1) < 1e-4)
    assert np.all(np.sum(T2[ok, :3, 2] * T[ok, :3, 2], axis=1) > np.cos(1e-3))
    assert np.all(q >= model.q_lower) and np.all(q <= model.q_upper)
    # what it calls failures really are: none of them is within tolerance
    bad = ~ok
    if bad.any():
        err = np.linalg.norm(T2[bad, :3, 3] - T[bad, :3, 3], axis=1)
        cosang = np.sum(T2[bad, :3, 2] * T[bad, :3, 2], axis=1)
        assert np.all((err >= 1e-4) | (cosang <= np.cos(1e-3)))


def test_yaw_is_left_free(model):
    kin = ArmKinematics.from_model(model)
    rng = np.random.default_rng(1)
    qt = rng.uniform(model.q_lower, model.q_upper, (300, kin.n))
    T = kin.fk(qt)
    q0 = qt.copy()
    q0[:, -1] += 1.0  # a different yaw only: already solved
    q, ok = solve_axis_ik(kin, T[:, :3, 3], T[:, :3, 2], q0, model.q_lower, model.q_upper)
    inside = np.abs(q0[:, -1]) <= model.q_upper[-1]
    assert ok[inside].all() and np.allclose(q[inside, -1], q0[inside, -1])


def test_unreachable_targets_fail(model):
    kin = ArmKinematics.from_model(model)
    p = np.tile([2.0, 0.0, 0.2], (20, 1))
    z = np.tile([0.0, 0.0, -1.0], (20, 1))
    q0 = np.random.default_rng(2).uniform(model.q_lower, model.q_upper, (20, kin.n))
    _, ok = solve_axis_ik(kin, p, z, q0, model.q_lower, model.q_upper)
    assert not ok.any()
