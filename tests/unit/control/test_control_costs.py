"""The cost of Eq. 1 and its Gauss-Newton model: gradients exact, Hessians as documented."""

from __future__ import annotations

import numpy as np
import pytest
from control_helpers import settings_for
from control_synthetic import synthetic_reference

from armstone.control.costs import WholeBodyCost
from armstone.control.orientation_error import nozzle_frame_quat_error

CASES = [
    ("quadratic", "two_sided", "world"),
    ("barrier", "two_sided", "world"),
    ("barrier", "abs", "world"),
    ("hybrid", "two_sided", "reference"),
    ("hybrid", "abs", "reference"),
    ("barrier", "two_sided", "world/asymmetric"),
    ("hybrid", "two_sided", "reference/asymmetric"),
]


def _setup(robot, kin, limits, mode, form, frame, seed=0, **kw):
    """``frame`` is the region frame, with ``/asymmetric``: bounds drawn apart on each side."""
    from armstone.control.reference import MPCReference

    frame, _, shape = frame.partition("/")
    settings = settings_for(mode, region_form=form, **kw)
    cost = WholeBodyCost(kin, limits, settings)
    base = synthetic_reference("corner", yaw_rad=0.4)
    lo, hi = base.regions_r_minus, base.regions_r_plus
    if shape == "asymmetric":  # each side its own width, all wider than the states' 2 cm spread (finite
        # differences of a violated barrier's huge values lose their digits)
        lopsided = np.random.default_rng(seed + 100).uniform(0.6, 1.6, (2,) + lo.shape)
        lo, hi = lo * lopsided[0], hi * lopsided[1]
    ref = MPCReference.from_arrays(
        base.t_ee_s, base.ee_xyz_m, base.ee_quat_wxyz, base.t_base_s, base.base_xyyaw, base.t_regions_s,
        region_frame=frame, regions_r_minus=lo, regions_r_plus=hi,
    )
    rng = np.random.default_rng(seed)
    dts = settings.interval_lengths()
    t = 5.0 + np.concatenate([[0.0], np.cumsum(dts)])
    sample = ref.sample(t)
    # states need not follow the model here: the base near its reference, the arm near home
    X = np.concatenate([sample.base_xyyaw + rng.normal(0, 0.02, (len(t), 3)),
                        robot.q_home + rng.normal(0, 0.2, (len(t), 6))], axis=1)
    U = rng.normal(0, 0.05, (len(dts), 9))
    return cost, sample, X, U, dts


@pytest.mark.parametrize("mode, form, frame", CASES)
def test_gradient_matches_finite_differences(robot, kin, limits, mode, form, frame):
    cost, ref, X, U, dts = _setup(robot, kin, limits, mode, form, frame)
    quad, ev = cost.quadratize(X, U, ref, dts)
    assert ev.total == pytest.approx(cost.evaluate(X, U, ref, dts).total, rel=1e-12)
    h = 1e-6
    rng = np.random.default_rng(5)
    for k in rng.choice(np.arange(1, len(dts) + 1), 4, replace=False):
        for i in range(9):
            Xp, Xm = X.copy(), X.copy()
            Xp[k, i] += h
            Xm[k, i] -= h
            fd = (cost.evaluate(Xp, U, ref, dts).total - cost.evaluate(Xm, U, ref, dts).total) / (2 * h)
            assert fd == pytest.approx(quad.q[k - 1, i], rel=1e-5, abs=1e-7)
    for k in rng.choice(len(dts), 4, replace=False):
        for i in range(9):
            Up, Um = U.copy(), U.copy()
            Up[k, i] += h
            Um[k, i] -= h
            fd = (cost.evaluate(X, Up, ref, dts).total - cost.evaluate(X, Um, ref, dts).total) / (2 * h)
            assert fd == pytest.approx(quad.r[k, i], rel=1e-5, abs=1e-7)


@pytest.mark.parametrize("mode, form, frame", CASES)
def test_hessian_of_barriers_and_base_terms_is_exact(robot, kin, limits, mode, form, frame):
    """With the end-effector weights at 0 every remaining term has its exact Hessian."""
    cost, ref, X, U, dts = _setup(
        robot, kin, limits, mode, form, frame, ee_position_weight=0.0, ee_roll_pitch_weight=0.0, ee_yaw_weight=0.0
    )
    quad, _ = cost.quadratize(X, U, ref, dts)
    h = 1e-5
    k = 7
    H = np.empty((9, 9))
    for i in range(9):
        Xp, Xm = X.copy(), X.copy()
        Xp[k, i] += h
        Xm[k, i] -= h
        H[:, i] = (cost.quadratize(Xp, U, ref, dts)[0].q[k - 1] - cost.quadratize(Xm, U, ref, dts)[0].q[k - 1]) / (2 * h)
    np.testing.assert_allclose(quad.Q[k - 1], H, rtol=1e-5, atol=1e-6)
    assert np.allclose(quad.R, np.swapaxes(quad.R, 1, 2)) and np.all(np.linalg.eigvalsh(quad.R) > 0)


def test_end_effector_hessian_is_gauss_newton(robot, kin, limits):
    cost, ref, X, U, dts = _setup(robot, kin, limits, "barrier", "two_sided", "world")
    s = cost.s
    quad, _ = cost.quadratize(X, U, ref, dts)
    k = 11

    def residual(x):
        T = kin.world2nozzle(x[None, :3], x[None, 3:])
        e_q, _ = nozzle_frame_quat_error(T[:, :3, :3], ref.ee_R[k : k + 1], jacobian=False)
        return np.concatenate([T[0, :3, 3] - ref.ee_xyz_m[k], e_q[0]])

    h = 1e-6
    J = np.column_stack([(residual(X[k] + h * e) - residual(X[k] - h * e)) / (2 * h) for e in np.eye(9)])
    w = np.r_[[s.ee_position_weight] * 3, [s.ee_roll_pitch_weight] * 2, s.ee_yaw_weight]
    gn = 2 * dts[k - 1] * J.T @ (w[:, None] * J)
    # the rest of Q at node k: joint barriers (diagonal on q) and the region barrier (diagonal on x, y, yaw)
    rest = quad.Q[k - 1] - gn
    np.testing.assert_allclose(rest - np.diag(np.diag(rest)), 0.0, atol=1e-6 * np.abs(gn).max())


def test_yaw_about_the_nozzle_costs_nothing(robot, kin, limits):
    """Turning the last joint (the xArm's joint 6 turns about the flange axis, which is the nozzle axis)
    leaves the end-effector cost unchanged when the yaw weight is 0."""
    cost, ref, X, U, dts = _setup(robot, kin, limits, "barrier", "two_sided", "world")
    X2 = X.copy()
    X2[:, 8] += 0.7
    a, b = cost.evaluate(X, U, ref, dts), cost.evaluate(X2, U, ref, dts)
    assert a.terms["ee_position"] == pytest.approx(b.terms["ee_position"], rel=1e-9)
    assert a.terms["ee_orientation"] == pytest.approx(b.terms["ee_orientation"], rel=1e-9)


def test_missing_base_reference_is_an_error(robot, kin, limits):
    from armstone.control.reference import MPCReference

    cost = WholeBodyCost(kin, limits, settings_for("hybrid"))
    bare = synthetic_reference("line")
    ref = MPCReference.from_arrays(bare.t_ee_s, bare.ee_xyz_m, bare.ee_quat_wxyz)
    X = np.tile(np.r_[0, 0, 0, robot.q_home], (4, 1))
    with pytest.raises(ValueError, match="needs a base reference"):
        cost.evaluate(X, np.zeros((3, 9)), ref.sample(np.arange(4.0)), np.ones(3))


@pytest.mark.parametrize("seed", range(3))
def test_two_sided_margins_are_the_distances_to_each_bound(robot, kin, limits, seed):
    """The base-region margin at node 0 is the distance to the nearer of x_ref - r_minus, x_ref + r_plus."""
    cost, ref, X, U, dts = _setup(robot, kin, limits, "barrier", "two_sided", "world/asymmetric", seed=seed)
    e = X[0, :3] - ref.base_xyyaw[0]
    want = np.min(np.minimum(ref.regions_r_plus[0] - e, ref.regions_r_minus[0] + e))
    assert cost.evaluate(X, U, ref, dts).node0["base_region_margin"] == pytest.approx(want, abs=1e-12)


def test_eq8_abs_form_refuses_asymmetric_regions(robot, kin, limits):
    cost, ref, X, U, dts = _setup(robot, kin, limits, "hybrid", "abs", "world/asymmetric")
    assert not ref.regions_symmetric
    with pytest.raises(ValueError, match="needs symmetric regions"):
        cost.evaluate(X, U, ref, dts)
    quad = WholeBodyCost(kin, limits, settings_for("quadratic", region_form="abs"))
    assert np.isfinite(quad.evaluate(X, U, ref, dts).total)  # without the barrier, the regions are unused
