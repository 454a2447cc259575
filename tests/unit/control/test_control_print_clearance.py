"""The MPC's clearance to the print (armstone.control.print_clearance): the height map, the clipped
barrier, its Gauss-Newton terms, the compiled kernel against numpy, and what it does to a plan."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from armstone.control import kernels
from armstone.control.dynamics import rollout
from armstone.control.print_clearance import PrintHeightMap, clearance_terms, clipped_barrier


def _surface_under(p, rng, above_mm=(-2.0, 8.0), clearance=0.004, cell=0.005):
    """A random height map whose height at the points ``p`` (m, 3) leaves them ``above_mm`` over
    the clearance (so some nodes are past the activation, some inside, some violated)."""
    lo = p[:, :2].min(axis=0) - 0.0512  # no point on a grid line (the bilinear map's kinks)
    shape = tuple(int(v) for v in np.ceil((p[:, :2].max(axis=0) + 0.05 - lo) / cell))
    base = float(np.median(p[:, 2])) - clearance
    H = base - 1e-3 * rng.uniform(*above_mm, shape)
    return PrintHeightMap(lo, cell, H)


def test_height_map_is_bilinear_with_its_gradient():
    rng = np.random.default_rng(0)
    hm = PrintHeightMap(np.array([0.1, -0.2]), 0.01, rng.uniform(0, 0.02, (7, 9)))
    x, y = rng.uniform(0.1, 0.16, 50), rng.uniform(-0.2, -0.12, 50)
    h, hx, hy = hm.sample(x, y)
    i, j = 3, 4  # a grid point: the stored value
    assert hm.sample(np.array([0.1 + 0.01 * i]), np.array([-0.2 + 0.01 * j]))[0][0] == pytest.approx(hm.heights[i, j])
    e = 1e-7
    np.testing.assert_allclose(hx, (hm.sample(x + e, y)[0] - hm.sample(x - e, y)[0]) / (2 * e), atol=1e-5)
    np.testing.assert_allclose(hy, (hm.sample(x, y + e)[0] - hm.sample(x, y - e)[0]) / (2 * e), atol=1e-5)
    far = hm.sample(np.array([5.0]), np.array([5.0]))
    assert far[0][0] == pytest.approx(hm.heights[-1, -1]) and far[1][0] == 0 and far[2][0] == 0


def test_clipped_barrier_is_zero_past_activation_and_continuous_there():
    z = np.linspace(-0.002, 0.01, 2001)
    f, df, ddf = clipped_barrier(z, 5e-3, 1e-4, 0.003)
    assert np.all(f[z >= 0.003] == 0) and np.all(f[z < 0.003] > 0)
    assert np.all(np.diff(f) <= 1e-15)  # non-increasing: more margin never costs more
    a = 0.003 - 1e-9
    fa, dfa, _ = clipped_barrier(np.array([a]), 5e-3, 1e-4, 0.003)
    assert abs(fa[0]) < 1e-12 and abs(dfa[0]) < 1e-5  # C1 at the activation distance
    e = 1e-9
    fd = (clipped_barrier(z + e, 5e-3, 1e-4, 0.003)[0] - clipped_barrier(z - e, 5e-3, 1e-4, 0.003)[0]) / (2 * e)
    inner = np.abs(z - 0.003) > 2 * e
    np.testing.assert_allclose(df[inner], fd[inner], rtol=1e-5, atol=1e-4)


@pytest.mark.parametrize("seed", range(4))
def test_gauss_newton_gradient_matches_finite_differences(kin, limits, seed):
    rng = np.random.default_rng(seed)
    N, nx = 8, 9
    X = np.column_stack([rng.uniform(-0.5, 0.5, (N + 1, 2)), rng.uniform(-np.pi, np.pi, N + 1),
                         rng.uniform(limits.q_lower * 0.5, limits.q_upper * 0.5, (N + 1, 6))])
    dts = rng.uniform(0.03, 0.2, N)
    T, J = kin.world2nozzle_jacobian(X[:, :3], X[:, 3:])
    hm = _surface_under(T[:, :3, 3], rng)
    g, Q = np.zeros((N, nx)), np.zeros((N, nx, nx))
    total, _, _ = clearance_terms(T, J, dts, hm, 0.004, 0.003, 5e-3, 1e-4, g, Q)
    e = 1e-7
    for k in range(1, N + 1):
        for a in range(nx):
            Xp, Xm = X.copy(), X.copy()
            Xp[k, a] += e
            Xm[k, a] -= e
            fp = clearance_terms(kin.world2nozzle(Xp[:, :3], Xp[:, 3:]), None, dts, hm, 0.004, 0.003, 5e-3, 1e-4)[0]
            fm = clearance_terms(kin.world2nozzle(Xm[:, :3], Xm[:, 3:]), None, dts, hm, 0.004, 0.003, 5e-3, 1e-4)[0]
            noise = 1e-15 * abs(total) / e  # the difference's rounding: other nodes sit deep in the quadratic branch
            assert g[k - 1, a] == pytest.approx((fp - fm) / (2 * e), rel=1e-4, abs=max(noise, 1e-6)), (k, a)
    assert total > 0 and np.count_nonzero(g) > 0  # some nodes are inside the activation distance
    assert np.all(np.linalg.eigvalsh(Q) > -1e-12 * max(1.0, float(np.abs(Q).max())))  # the model is convex


@pytest.mark.parametrize("seed", range(4))
def test_cost_with_clearance_agrees_between_numba_and_numpy(kin, limits, seed):
    from armstone.control.costs import WholeBodyCost
    from armstone.control.reference import ReferenceSample
    from control_helpers import settings_for

    rng = np.random.default_rng(seed)
    N = 15
    x0 = np.concatenate([rng.uniform(-0.3, 0.3, 2), [0.2], np.zeros(6)])
    U = rng.normal(scale=[0.03, 0.03, 0.1] + [0.2] * 6, size=(N, 9))
    dts = rng.uniform(0.03, 0.2, N)
    X = rollout(x0, U, dts)
    T = kin.world2nozzle(X[:, :3], X[:, 3:])
    # a surface whose height puts the nodes from 2 mm inside the clearance to 8 mm past it
    hm = PrintHeightMap(T[:, :2, 3].min(axis=0) - 0.2, 0.005,
                        float(T[:, 2, 3].mean()) - 0.004 - 1e-3 * rng.uniform(-2.0, 8.0, (200, 200)))
    m = N + 1
    quat = np.tile([0.0, 1.0, 0.0, 0.0], (m, 1))
    r = np.full((m, 3), 0.1)
    ref = ReferenceSample(t_s=np.arange(m) * 0.1, ee_xyz_m=T[:, :3, 3] + rng.normal(0, 0.01, (m, 3)),
                          ee_quat_wxyz=quat, base_xyyaw=X[:, :3], regions_r_minus=r, regions_r_plus=r)
    s = settings_for("hybrid")
    slow = WholeBodyCost(kin, limits, replace(s, kernels="numpy"), hm)
    fast = WholeBodyCost(kernels.CompiledKinematics(kin), limits, replace(s, kernels="numba"), hm)
    (qa, ea), (qb, eb) = fast.quadratize(X, U, ref, dts), slow.quadratize(X, U, ref, dts)
    assert eb.terms["print_clearance"] > 0  # some nodes are inside the activation distance
    assert set(ea.node0) == set(eb.node0) and "print_clearance_margin_m" in eb.node0
    for k in eb.terms:
        assert ea.terms[k] == pytest.approx(eb.terms[k], rel=1e-9, abs=1e-12), k
    for k in eb.node0:
        assert ea.node0[k] == pytest.approx(eb.node0[k], rel=1e-9, abs=1e-12), k
    for name in ("Q", "q", "R", "r"):
        a, b = getattr(qa, name), getattr(qb, name)
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-9 * max(1.0, float(np.max(np.abs(b)))), err_msg=name)
    assert fast.evaluate(X, U, ref, dts).total == pytest.approx(slow.evaluate(X, U, ref, dts).total, rel=1e-9)
    off = WholeBodyCost(kin, limits, replace(s, kernels="numpy", print_clearance=False), hm)
    assert off.evaluate(X, U, ref, dts).terms["print_clearance"] == 0.0


def test_the_plan_keeps_the_nozzle_over_a_surface_the_reference_dips_into(robot, kin, limits):
    """A reference 2 mm above a flat print: with the term the plan rides above the clearance (6 mm by
    default); without it on the reference (so the test fails if the term does nothing)."""
    from armstone.control.mpc import WholeBodyMPC
    from armstone.control.reference import MPCReference
    from control_helpers import settings_for

    t = np.linspace(0.0, 4.0, 81)
    top = 0.02
    xyz = np.column_stack([0.9 + 0.02 * np.sin(t), 0.03 * t, np.full(len(t), top + 0.002)])
    quat = np.tile([0.0, 1.0, 0.0, 0.0], (len(t), 1))
    base = np.column_stack([0.03 * t, 0.03 * t, np.zeros(len(t))])
    ref = MPCReference.from_arrays(t, xyz, quat, t, base, t, regions_r_minus=np.full((len(t), 3), 0.1),
                                   regions_r_plus=np.full((len(t), 3), 0.1))
    hm = PrintHeightMap(np.array([-1.0, -1.0]), 0.01, np.full((300, 300), top))
    lift = {}
    for on in (True, False):
        s = replace(settings_for("hybrid"), print_clearance=on)
        mpc = WholeBodyMPC(kin, limits, s, print_heights=hm)
        x = np.concatenate([base[0], robot.q_home])
        for k in range(8):
            p = mpc.update(0.1 * k, x, ref)
            x = p.nominal_state(0.1 * k + 0.1)
        T = kin.world2nozzle(p.x_nom[:, :3], p.x_nom[:, 3:])
        lift[on] = float(np.median(T[:, 2, 3] - top))
    assert lift[False] == pytest.approx(0.002, abs=0.0005)
    clearance = settings_for("hybrid").print_clearance_m
    assert clearance > 0.002 and lift[True] > clearance  # past the clearance: the barrier's margin on top
