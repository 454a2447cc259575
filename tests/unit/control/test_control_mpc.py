"""The whole-body MPC: closed loop on real print segments, warm starts, the policy, failures."""

from __future__ import annotations

import numpy as np
import pytest
from control_helpers import settings_for, start_state
from control_loop import run_kinematic_loop
from control_synthetic import synthetic_reference

from armstone.control import ControlDiverged, MPCReference, WholeBodyMPC
from armstone.control.dynamics import integrate


@pytest.fixture(scope="module")
def corner():
    return synthetic_reference("corner", length_m=0.6, yaw_rad=0.3)


@pytest.mark.parametrize("mode", ["quadratic", "barrier", "hybrid"])
def test_closed_loop_meets_the_targets_on_a_corner(robot, kin, limits, corner, mode):
    """3 cm/s, a 90 degree corner, the base reference moving with it: the issue's MPC targets."""
    mpc = WholeBodyMPC(kin, limits, settings_for(mode))
    res = run_kinematic_loop(mpc, corner, start_state(robot, corner), -3.0, corner.t_end_s)
    m = res.metrics(t_from_s=0.0)
    assert m["ee_error_mean_m"] < 1e-3
    assert m["ee_error_max_m"] < 3e-3
    assert m["joint_limit_crossings"] == 0
    assert m["ee_tilt_mean_rad"] < 0.01
    if mode != "quadratic":
        assert m["outside_region_share"] <= 0.01
    # the nozzle really went round the corner: the far end of the path was reached
    T = kin.world2nozzle(res.x[-1, :3], res.x[-1, 3:])
    np.testing.assert_allclose(T[:2, 3], corner.ee_xyz_m[-1, :2], atol=3e-3)


def test_zigzag_infill_with_perpendicular_crossings(robot, kin, limits):
    ref = synthetic_reference("zigzag", length_m=0.15, hatch_angle_rad=np.pi / 2)
    mpc = WholeBodyMPC(kin, limits, settings_for("hybrid"))
    m = run_kinematic_loop(mpc, ref, start_state(robot, ref), -3.0, ref.t_end_s).metrics(0.0)
    assert m["ee_error_mean_m"] < 1e-3 and m["ee_error_max_m"] < 3e-3
    assert m["outside_region_share"] <= 0.01


def test_barrier_mode_keeps_the_base_free_inside_its_region(robot, kin, limits):
    """Without C_b the base is not pulled onto its reference, yet stays inside the region."""
    ref = synthetic_reference("line", length_m=0.3, regions_r=(0.05, 0.05, 0.1))
    out = {}
    for mode in ("quadratic", "barrier"):
        mpc = WholeBodyMPC(kin, limits, settings_for(mode))
        res = run_kinematic_loop(mpc, ref, start_state(robot, ref), -3.0, ref.t_end_s)
        b = ref.sample(res.t_s).base_xyyaw
        out[mode] = (np.abs(res.x[:, :2] - b[:, :2]).max(), res.metrics(0.0)["outside_region_share"])
    assert out["barrier"][1] == 0.0
    assert out["barrier"][0] > out["quadratic"][0]


@pytest.mark.parametrize("mode", ["barrier", "hybrid"])
def test_a_one_sided_region_keeps_the_base_inside_where_eq7_symmetric_cannot(robot, kin, limits, mode):
    """The relaxed path on the RI bound: nothing is valid below the reference (r_minus = 0), 0.1 on
    the other side. The asymmetric barrier pushes the base into the free side and keeps it there;
    Eq. 7's symmetric region (the smaller side, r = 0) leaves the base no room at all: it is held
    near its reference and every micrometre either way counts as outside."""
    lopsided = synthetic_reference("corner", yaw_rad=0.3, regions_r_minus=(0.0, 0.0, 0.0),
                                   regions_r_plus=(0.1, 0.1, 0.1))
    symmetric = synthetic_reference("corner", yaw_rad=0.3, regions_r=(0.0, 0.0, 0.0))
    share = {}
    for name, ref in (("asymmetric", lopsided), ("symmetric", symmetric)):
        mpc = WholeBodyMPC(kin, limits, settings_for(mode))
        res = run_kinematic_loop(mpc, ref, start_state(robot, ref), -3.0, ref.t_end_s)
        m = res.metrics(0.0)
        assert m["ee_error_mean_m"] < 1e-3 and m["ee_error_max_m"] < 3e-3
        share[name] = m["outside_region_share"]
        if name == "asymmetric":
            on = res.t_s >= 0.0
            e = res.x[on, :3] - ref.sample(res.t_s[on]).base_xyyaw
            assert np.all(e > 0.0) and np.all(e < 0.1)  # strictly inside, on the free side
    assert share["asymmetric"] <= 0.01
    assert share["symmetric"] > 0.5


def test_cold_start_settles_and_warm_start_continues(robot, kin, limits, corner):
    mpc = WholeBodyMPC(kin, limits, settings_for("hybrid"))
    x0 = start_state(robot, corner)
    mpc.reset(0.0, x0)
    p0 = mpc.update(0.0, x0, corner)
    assert p0.stats.iterations > 1
    assert p0.stats.ee_error_m > 0.1  # the arm starts at home, 0.14 m above the path
    # the cold plan brings the nozzle onto the path within the horizon
    late = p0.t_nodes_s > 1.5
    T = kin.world2nozzle(p0.x_nom[late, :3], p0.x_nom[late, 3:])
    err = np.linalg.norm(T[:, :3, 3] - corner.sample(p0.t_nodes_s[late]).ee_xyz_m, axis=1)
    assert err.max() < 2e-3
    # warm: an update 1/30 s later from the plan's own state changes the plan little
    t1 = 1.0 / 30.0
    x1 = p0.nominal_state(t1)
    p1 = mpc.update(t1, x1, corner)
    assert p1.stats.iterations == 1
    np.testing.assert_allclose(p1.nominal_state(t1), x1)
    ahead = np.linspace(0.2, 2.0, 10)
    drift = np.abs(np.array([p1.feedforward(t) - p0.feedforward(t) for t in ahead]))
    assert drift.max() < 0.05 * np.abs(p0.u_ff).max()


def test_policy_feedforward_feedback_and_clipping(robot, kin, limits, corner):
    mpc = WholeBodyMPC(kin, limits, settings_for("hybrid"))
    x0 = start_state(robot, corner)
    res = run_kinematic_loop(mpc, corner, x0, -2.0, 1.0)
    x = res.x[-1]
    pol = mpc.update(1.0, x, corner)
    np.testing.assert_allclose(pol.evaluate(1.0, x), np.clip(pol.u_ff[0], pol.u_lower, pol.u_upper))
    # a 2 mm push of the base: feedback steers the nozzle back; feed-forward alone does not
    pushed = x + np.r_[0.002, -0.002, 0.0, np.zeros(6)]

    def nozzle_error(feedback: bool, ticks: int) -> float:
        xs = pushed.copy()
        for k in range(ticks):  # at 100 Hz without a new solve
            t = 1.0 + 0.01 * k
            u = pol.evaluate(t, xs) if feedback else np.clip(pol.feedforward(t), pol.u_lower, pol.u_upper)
            xs = integrate(xs, u, 0.01)
        T = kin.world2nozzle(xs[:3], xs[3:])
        return float(np.linalg.norm(T[:3, 3] - corner.sample(np.array([1.0 + 0.01 * ticks])).ee_xyz_m[0]))

    assert nozzle_error(True, 3) < 0.8 * nozzle_error(False, 3)  # by the next update (30 ms)
    assert nozzle_error(True, 20) < 0.2 * nozzle_error(False, 20)  # had the update not come
    far = x + np.r_[0.0, 0.0, 0.0, np.full(6, 5.0)]
    u = pol.evaluate(1.0, far)
    assert np.all(u <= pol.u_upper + 1e-12) and np.all(u >= pol.u_lower - 1e-12)
    assert np.any(np.isclose(np.abs(u), pol.u_upper))


def test_nan_state_is_reported(kin, limits, robot, corner):
    mpc = WholeBodyMPC(kin, limits, settings_for("hybrid"))
    x0 = start_state(robot, corner)
    bad = x0.copy()
    bad[4] = np.nan
    with pytest.raises(ControlDiverged) as exc:
        mpc.update(2.0, bad, corner)
    assert exc.value.what == "state" and exc.value.t_s == 2.0
    pol = mpc.update(2.0, x0, corner)
    with pytest.raises(ControlDiverged, match="state"):
        pol.evaluate(2.01, bad)


def test_base_path_leaving_reach_stops_with_its_time(robot, kin, limits):
    """From t = 4 s the base reference slides sideways at 5 cm/s with tight regions: the arm
    runs out of reach and the MPC reports the tracking failure and when it happened."""
    good = synthetic_reference("line", length_m=1.0, regions_r=(0.03, 0.03, 0.05))
    tb = good.t_base_s
    base = good.base_xyyaw.copy()
    base[:, 1] -= 0.05 * np.clip(tb - 4.0, 0.0, None)
    ref = MPCReference.from_arrays(good.t_ee_s, good.ee_xyz_m, good.ee_quat_wxyz, tb, base, tb,
                                   regions_r_minus=good.regions_r_minus, regions_r_plus=good.regions_r_plus)
    mpc = WholeBodyMPC(kin, limits, settings_for("barrier"))
    with pytest.raises(ControlDiverged) as exc:
        run_kinematic_loop(mpc, ref, start_state(robot, ref), -3.0, ref.t_end_s)
    assert exc.value.what == "tracking"
    assert 4.0 < exc.value.t_s < ref.t_end_s
    assert "mm" in exc.value.detail


class _PoisonedKinematics:
    """Real kinematics that start returning NaN after ``t_bad`` (set by the test)."""

    def __init__(self, kin):
        self.kin, self.poisoned = kin, False

    def world2nozzle(self, b, q):
        T = self.kin.world2nozzle(b, q)
        return T * np.nan if self.poisoned else T

    def world2nozzle_jacobian(self, b, q):
        T, J = self.kin.world2nozzle_jacobian(b, q)
        return (T, J * np.nan) if self.poisoned else (T, J)


def test_diverging_solve_is_reported(robot, kin, limits, corner):
    poisoned = _PoisonedKinematics(kin)
    mpc = WholeBodyMPC(poisoned, limits, settings_for("hybrid"))
    x0 = start_state(robot, corner)
    mpc.update(0.0, x0, corner)
    poisoned.poisoned = True
    with pytest.raises(ControlDiverged) as exc:
        mpc.update(1.0 / 30.0, x0, corner)
    assert exc.value.what == "solve" and exc.value.t_s == pytest.approx(1.0 / 30.0)


@pytest.mark.parametrize("solver", ["riccati", "qp"])
def test_solvers_give_the_same_policy(robot, kin, limits, corner, solver):
    x0 = start_state(robot, corner)
    a = WholeBodyMPC(kin, limits, settings_for("hybrid", reset_iterations=3))
    b = WholeBodyMPC(kin, limits, settings_for("hybrid", reset_iterations=3, solver=solver))
    pa, pb = a.update(0.5, x0, corner), b.update(0.5, x0, corner)
    tol = 1e-9 if solver == "riccati" else 1e-5
    np.testing.assert_allclose(pb.u_ff, pa.u_ff, atol=tol * np.abs(pa.u_ff).max())
    np.testing.assert_allclose(pb.K, pa.K, atol=1e-6 * np.abs(pa.K).max())


def test_zero_width_regions_clamp_the_base_and_the_arm_still_tracks(robot, kin, limits):
    """Eq. 7 can give r = 0 (no step of epsilon is valid): the barrier's quadratic extension then
    holds the base on its reference (stiffness mu sigma^2 / delta^2) while the arm tracks."""
    ref = synthetic_reference("corner", regions_r=(0.0, 0.0, 0.0))
    mpc = WholeBodyMPC(kin, limits, settings_for("barrier"))
    res = run_kinematic_loop(mpc, ref, start_state(robot, ref), -3.0, ref.t_end_s)
    m = res.metrics(0.0)
    assert m["ee_error_mean_m"] < 1e-3 and m["ee_error_max_m"] < 3e-3
    on = res.t_s >= 0.0
    assert np.abs(res.x[on, :3] - ref.sample(res.t_s[on]).base_xyyaw).max() < 1e-4


def test_yaw_wrapping_does_not_change_the_policy(robot, kin, limits):
    """A base heading near +-pi: the estimate's yaw given 2 pi apart gives the same inputs."""
    ref = synthetic_reference("line", yaw_rad=np.pi - 0.01)
    x0 = start_state(robot, ref)
    x0_wrapped = x0.copy()
    x0_wrapped[2] -= 2 * np.pi
    pols = []
    for x in (x0, x0_wrapped):
        mpc = WholeBodyMPC(kin, limits, settings_for("hybrid"))
        mpc.reset()
        pols.append(mpc.update(1.0, x, ref))
    np.testing.assert_allclose(pols[1].u_ff, pols[0].u_ff, atol=1e-9)
    x = x0 + np.r_[0.001, 0.0, 0.01, np.zeros(6)]
    xw = x.copy()
    xw[2] -= 2 * np.pi
    np.testing.assert_allclose(pols[0].evaluate(1.02, xw), pols[0].evaluate(1.02, x), atol=1e-9)
