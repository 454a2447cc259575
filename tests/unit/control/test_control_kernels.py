"""The compiled kernels against their numpy references, to 1e-9 on random states (issue 16)."""

from __future__ import annotations

import numpy as np
import pytest

from armstone.control import kernels
from armstone.control.dynamics import linearize, rollout
from armstone.control.gauss_newton import GNSubproblem, solve_banded, solve_banded_compiled


def _random_plan(rng, N=12, nx=9):
    x0 = np.concatenate([rng.uniform(-3, 3, 2), rng.uniform(-np.pi, np.pi, 1), rng.uniform(-2, 2, nx - 3)])
    U = rng.normal(scale=[0.05, 0.05, 0.3] + [0.5] * (nx - 3), size=(N, nx))
    U[rng.random(N) < 0.3, 2] = 0.0  # omega = 0 exactly: the series branch
    dts = rng.uniform(0.01, 0.2, N)
    return x0, U, dts


@pytest.mark.parametrize("seed", range(5))
def test_rollout_and_linearisation_agree_with_numpy(seed):
    rng = np.random.default_rng(seed)
    x0, U, dts = _random_plan(rng)
    X = rollout(x0, U, dts)
    np.testing.assert_allclose(kernels.rollout(x0, U, dts), X, rtol=0, atol=1e-9)
    for a, b in zip(kernels.linearize(np.ascontiguousarray(X[:-1]), U, dts), linearize(X[:-1], U, dts)):
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("seed", range(5))
def test_whole_body_kinematics_agree_with_numpy(kin, limits, seed):
    rng = np.random.default_rng(seed)
    m = 40
    base = np.column_stack([rng.uniform(-3, 3, (m, 2)), rng.uniform(-np.pi, np.pi, m)])
    q = rng.uniform(limits.q_lower, limits.q_upper, (m, len(limits.q_lower)))
    T0, J0 = kin.world2nozzle_jacobian(base, q)
    T1, J1 = kernels.CompiledKinematics(kin).world2nozzle_jacobian(base, q)
    np.testing.assert_allclose(T1, T0, rtol=0, atol=1e-9)
    np.testing.assert_allclose(J1, J0, rtol=0, atol=1e-9)


@pytest.mark.parametrize("seed", range(5))
def test_banded_assembly_and_gains_agree_with_numpy(seed):
    rng = np.random.default_rng(seed)
    x0, U, dts = _random_plan(rng)
    X = rollout(x0, U, dts)
    A, B, B_inv = linearize(X[:-1], U, dts)
    N, nx = U.shape
    G = rng.normal(size=(N, nx, nx))
    Q = G @ np.swapaxes(G, 1, 2) + 0.1 * np.eye(nx)
    R = np.zeros((N, nx, nx))
    R[:, range(nx), range(nx)] = rng.uniform(0.01, 2.0, (N, nx))
    sub = GNSubproblem(A, B, B_inv, Q, rng.normal(size=(N, nx)), R, rng.normal(size=(N, nx)))
    ref, got = solve_banded(sub), solve_banded_compiled(sub)
    scale = max(1.0, float(np.max(np.abs(ref.K))))
    for name in ("dx", "du"):
        np.testing.assert_allclose(getattr(got, name), getattr(ref, name), rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(got.K, ref.K, rtol=0, atol=1e-9 * scale)
    assert got.model_change == pytest.approx(ref.model_change, rel=1e-9)


def test_an_mpc_update_agrees_with_the_numpy_one(robot, kin, limits):
    """A cold start (30 Gauss-Newton iterations) and warm updates: the same plan and gains."""
    from dataclasses import replace

    from armstone.control.mpc import WholeBodyMPC
    from armstone.control.reference import MPCReference
    from control_helpers import settings_for

    t = np.linspace(0.0, 4.0, 81)
    xyz = np.column_stack([0.9 + 0.02 * np.sin(t), 0.03 * t, np.full(len(t), 0.02)])
    quat = np.tile([0.0, 1.0, 0.0, 0.0], (len(t), 1))
    base = np.column_stack([0.03 * t, 0.03 * t, np.zeros(len(t))])
    ref = MPCReference.from_arrays(t, xyz, quat, t, base, t, regions_r_minus=np.full((len(t), 3), 0.1),
                                   regions_r_plus=np.full((len(t), 3), 0.1))
    s = settings_for("hybrid")
    fast = WholeBodyMPC(kin, limits, replace(s, kernels="numba"))
    slow = WholeBodyMPC(kin, limits, replace(s, kernels="numpy"))
    assert fast.jit_time_s > 0 and slow.jit_time_s == 0
    x = np.concatenate([base[0], robot.q_home])
    for k in range(4):
        a, b = fast.update(0.1 * k, x, ref), slow.update(0.1 * k, x, ref)
        np.testing.assert_allclose(a.x_nom, b.x_nom, rtol=0, atol=1e-9)
        np.testing.assert_allclose(a.u_ff, b.u_ff, rtol=0, atol=1e-9)
        np.testing.assert_allclose(a.K, b.K, rtol=0, atol=1e-9 * max(1.0, float(np.max(np.abs(b.K)))))
        x = b.nominal_state(0.1 * k + 0.1)  # the next reading: on the plan


@pytest.mark.parametrize("mode,form,frame", [("quadratic", "two_sided", "world"), ("barrier", "two_sided", "reference"),
                                             ("hybrid", "two_sided", "world"), ("hybrid", "abs", "reference")])
@pytest.mark.parametrize("seed", range(3))
def test_cost_model_agrees_with_numpy(kin, limits, mode, form, frame, seed):
    """Value, terms, node-0 figures and the Gauss-Newton model, at random states (some joints
    and the base beyond their margins, so both barrier branches are taken)."""
    from dataclasses import replace

    from armstone.control.costs import WholeBodyCost
    from armstone.control.reference import ReferenceSample
    from armstone.robot.rotations import matrix_from_quat_wxyz
    from control_helpers import settings_for

    rng = np.random.default_rng(seed)
    x0, U, dts = _random_plan(rng, N=15)
    U[:, 3:] *= 6.0  # some joint speeds past their limits
    X = rollout(x0, U, dts)
    X[:, 3:] = rng.uniform(limits.q_lower - 0.05, limits.q_upper + 0.05, X[:, 3:].shape)
    m = X.shape[0]
    quat = rng.normal(size=(m, 4))
    quat /= np.linalg.norm(quat, axis=1, keepdims=True)
    r = np.abs(rng.normal(0.05, 0.05, (m, 3)))
    ref = ReferenceSample(t_s=np.arange(m) * 0.1, ee_xyz_m=kin.world2nozzle(X[:, :3], X[:, 3:])[:, :3, 3]
                          + rng.normal(0, 0.01, (m, 3)), ee_quat_wxyz=quat,
                          base_xyyaw=X[:, :3] + rng.normal(0, 0.06, (m, 3)), regions_r_minus=r,
                          regions_r_plus=r if form == "abs" else r * rng.uniform(0.5, 2.0, (m, 3)),
                          region_frame=frame, ee_R=matrix_from_quat_wxyz(quat), regions_symmetric=form == "abs")
    s = settings_for(mode, region_form=form)
    slow = WholeBodyCost(kin, limits, replace(s, kernels="numpy"))
    fast = WholeBodyCost(kernels.CompiledKinematics(kin), limits, replace(s, kernels="numba"))
    (qa, ea), (qb, eb) = fast.quadratize(X, U, ref, dts), slow.quadratize(X, U, ref, dts)
    assert ea.total == pytest.approx(eb.total, rel=1e-9)
    assert set(ea.node0) == set(eb.node0) and set(ea.terms) == set(eb.terms)
    for k in eb.terms:
        assert ea.terms[k] == pytest.approx(eb.terms[k], rel=1e-9, abs=1e-12), k
    for k in eb.node0:
        assert ea.node0[k] == pytest.approx(eb.node0[k], rel=1e-9, abs=1e-12), k
    np.testing.assert_allclose(ea.ee_error_m, eb.ee_error_m, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(ea.ee_tilt_error, eb.ee_tilt_error, rtol=1e-9, atol=1e-12)
    for name in ("Q", "q", "R", "r"):
        a, b = getattr(qa, name), getattr(qb, name)
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-9 * max(1.0, float(np.max(np.abs(b)))), err_msg=name)
    va, vb = fast.evaluate(X, U, ref, dts), slow.evaluate(X, U, ref, dts)
    assert va.total == pytest.approx(vb.total, rel=1e-9)


@pytest.mark.parametrize("seed", range(3))
def test_reference_sampling_agrees_with_numpy(seed):
    """Nodes inside the reference, before it and past its end (held), on separate clocks."""
    from armstone.control.reference import MPCReference

    rng = np.random.default_rng(seed)
    t = np.cumsum(rng.uniform(0.05, 0.2, 60))
    tb = np.cumsum(rng.uniform(0.05, 0.3, 40))
    xyz = rng.normal(size=(60, 3))
    quat = np.tile([0.0, 1.0, 0.0, 0.0], (60, 1))
    base = rng.normal(size=(40, 3))
    r = np.abs(rng.normal(0.1, 0.02, (40, 3)))
    ref = MPCReference.from_arrays(t, xyz, quat, tb, base, tb, regions_r_minus=r, regions_r_plus=1.5 * r)
    tq = np.sort(rng.uniform(t[0] - 1.0, t[-1] + 1.0, 31))
    a, b = ref.sample(tq, compiled=True), ref.sample(tq)
    for name in ("ee_xyz_m", "ee_quat_wxyz", "base_xyyaw", "regions_r_minus", "regions_r_plus", "ee_R"):
        np.testing.assert_allclose(getattr(a, name), getattr(b, name), rtol=0, atol=1e-12, err_msg=name)
    assert a.regions_symmetric == b.regions_symmetric and a.region_frame == b.region_frame


@pytest.mark.parametrize("seed", range(3))
def test_policy_evaluation_agrees_with_numpy(seed):
    """Inside the horizon, before it and past it (held), across the yaw wrap, clipped or not."""
    from armstone.control.policy import Policy

    rng = np.random.default_rng(seed)
    x0, U, dts = _random_plan(rng, N=10)
    X = rollout(x0, U, dts)
    X[:, 2] = np.pi - 0.01  # the yaw difference wraps
    t_nodes = 3.0 + np.concatenate([[0.0], np.cumsum(dts)])
    K = rng.normal(size=(10, 9, 9))
    lo, hi = -np.full(9, 0.4), np.full(9, 0.4)
    a = Policy(t_nodes, X, U, K, lo, hi, None, compiled=True)
    b = Policy(t_nodes, X, U, K, lo, hi, None)
    for t in np.concatenate([rng.uniform(t_nodes[0] - 0.5, t_nodes[-1] + 0.5, 40), t_nodes]):
        x = X[min(int(rng.integers(0, 11)), 10)] + rng.normal(0, 0.02, 9)
        np.testing.assert_allclose(a.evaluate(t, x), b.evaluate(t, x), rtol=0, atol=1e-12)


@pytest.mark.parametrize("seed", range(3))
def test_the_warm_start_kernel_is_the_numpy_one(seed):
    rng = np.random.default_rng(seed)
    prev_t = 3.0 + np.concatenate([[0.0], np.cumsum(rng.uniform(0.02, 0.3, 12))])
    prev_u = rng.normal(size=(12, 9))
    t_nodes = 3.0 + rng.uniform(-0.2, 0.5) + np.concatenate([[0.0], np.cumsum(rng.uniform(0.02, 0.3, 15))])
    mid = 0.5 * (t_nodes[:-1] + t_nodes[1:])
    k = np.clip(np.searchsorted(prev_t, mid, side="right") - 1, 0, 11)  # WholeBodyMPC._warm_start's numpy
    np.testing.assert_array_equal(kernels.warm_start(prev_t, prev_u, t_nodes), prev_u[k])
