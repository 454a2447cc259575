"""The closed loop with a differential-IK stand-in controller and with the real whole-body MPC."""

from __future__ import annotations

import numpy as np
import pytest
from sim_helpers import DiffIKController, load_robot, make_plant, straight_line

from armstone.control.errors import ControlDiverged
from armstone.errors import InputError
from armstone.robot import WholeBodyKinematics
from armstone.sim.errors import SimulationDiverged
from armstone.sim.localisation import ExternalTracking
from armstone.sim.loop import mpc_ticks, run_layer
from armstone.sim.start_pose import start_configuration


@pytest.fixture(scope="module")
def model():
    return load_robot()


def _run(model, tl, controller, rng, max_err=0.1, **errors):
    plant = make_plant(model, rng, **errors)
    q0 = start_configuration(model, tl.base_ref[0], tl.ee_ref[0, :3], tl.ee_ref[0, 3:])
    try:
        return run_layer(0, plant, ExternalTracking(0.0, 0.0, rng), controller, tl, tl.base_ref[0], q0,
                         mpc_rate_hz=30.0, max_ee_error_m=max_err, meta={"mode": "test"})
    finally:
        plant.close()


def test_mpc_ticks_are_thirty_a_second():
    t = np.arange(1001) * 0.01
    upd = mpc_ticks(t, 30.0)
    assert upd[0] and upd.sum() == 301
    gaps = np.diff(np.flatnonzero(upd))
    assert set(gaps.tolist()) <= {3, 4}


def test_ideal_plant_tracks_with_differential_ik(model):
    tl, _ = straight_line(6.0)
    kin = WholeBodyKinematics.from_model(model)
    tr = _run(model, tl, DiffIKController(kin, tl), np.random.default_rng(0))
    assert len(tr) == len(tl.t_s) and tr.meta["status"] == "complete"
    assert tr.ee_error_m().max() < 5e-4
    np.testing.assert_allclose(tr.base_true, tr.base_est)
    assert tr.mpc_update.sum() == 181 and np.isfinite(tr.solve_time_s[tr.mpc_update]).all()
    assert np.isnan(tr.solve_time_s[~tr.mpc_update]).all()


def test_error_sources_show_in_the_truth_but_stay_bounded(model):
    tl, _ = straight_line(6.0)
    kin = WholeBodyKinematics.from_model(model)
    tr = _run(model, tl, DiffIKController(kin, tl), np.random.default_rng(1), friction=True, sag=True,
              jitter=True, slip=True, response_time_s=0.05)
    e = tr.ee_error_m()
    assert 1e-4 < e.mean() < 3e-3 and e.max() < 6e-3
    assert np.abs(tr.base_vel_true[:-1, 1] - tr.u_cmd[:-1, 1]).max() > 1e-3  # lag, friction, slip


def test_unreachable_reference_stops_with_the_partial_trace(model):
    tl, _ = straight_line(8.0)
    # The base reference walks away from the print line at 10 cm/s: reach is lost within seconds.
    tl.base_ref[:, 0] -= 0.1 * tl.t_s
    kin = WholeBodyKinematics.from_model(model)
    with pytest.raises(SimulationDiverged) as info:
        _run(model, tl, DiffIKController(kin, tl, k_base=2.0), np.random.default_rng(2), max_err=0.05)
    exc = info.value
    assert exc.layer == 0 and 0.5 < exc.t_s < 8.0
    assert "cannot follow" in exc.what and f"t = {exc.t_s:.2f} s" in str(exc)
    tr = exc.trace
    assert tr.meta["status"] == "diverged" and tr.t_s[-1] == pytest.approx(exc.t_s)
    assert tr.ee_error_m()[-1] > 0.05 > tr.ee_error_m()[:-1].max()
    assert str(exc.located_at("/some/where")).endswith("the log up to that point is in /some/where")


class _NaNController(DiffIKController):
    def evaluate(self, t, x):
        u = super().evaluate(t, x)
        if t >= 1.0:
            u[4] = np.nan
        return u


class _FailingController(DiffIKController):
    def update(self, t, x):
        if t >= 0.5:
            raise ControlDiverged(t, "solve", "the optimised trajectory is not finite")
        return super().update(t, x)


def test_nan_input_and_controller_failures_are_reported(model):
    tl, _ = straight_line(3.0)
    kin = WholeBodyKinematics.from_model(model)
    with pytest.raises(SimulationDiverged, match="NaN or infinity in the commanded input") as info:
        _run(model, tl, _NaNController(kin, tl), np.random.default_rng(3))
    assert info.value.t_s == pytest.approx(1.0)
    assert np.isnan(info.value.trace.u_cmd[-1, 4]) and len(info.value.trace) == 101
    with pytest.raises(SimulationDiverged, match="MPC diverged.*not finite") as info:
        _run(model, tl, _FailingController(kin, tl), np.random.default_rng(3))
    assert 0.5 <= info.value.t_s < 0.55


def test_whole_body_mpc_in_the_loop(model):
    from armstone.control.settings import MPCSettings
    from armstone.sim.mpc_adapter import BARRIER_NAMES, mpc_controller_for_layer
    from armstone.sim.session import LayerReference

    tl, (lt, xyz, quat, s, extr, bt, base) = straight_line(4.0)
    r = np.tile([0.06, 0.06, 0.1], (len(lt), 1))
    ref = LayerReference(0, lt, s, xyz, quat, extr, bt, base, lt, r, r)
    ctl = mpc_controller_for_layer(model, MPCSettings(mode="hybrid"), ref)
    tr = _run(model, tl, ctl, np.random.default_rng(4))
    assert tr.barrier_names == list(BARRIER_NAMES)
    assert tr.ee_error_m().mean() < 1e-3 and tr.ee_error_m().max() < 3e-3
    assert not tr.outside_region().any()
    assert (tr.iterations[tr.mpc_update] >= 1).all()
    assert np.isfinite(tr.barrier[:, BARRIER_NAMES.index("joint_position")]).all()


def test_start_pose_reaches_the_point_and_keeps_joints_off_their_limits(model):
    from armstone.robot.rotations import matrix_from_quat_wxyz
    from armstone.sim.start_pose import centred_in_range

    kin = WholeBodyKinematics.from_model(model)
    base = np.array([0.2, -0.3, 0.7])
    target = kin.world2nozzle(base, model.q_home)[:3, 3] + np.array([0.05, -0.03, -0.05])
    q = start_configuration(model, base, target, np.array([0.0, 1.0, 0.0, 0.0]))
    T = kin.world2nozzle(base, q)
    np.testing.assert_allclose(T[:3, 3], target, atol=2e-4)
    assert matrix_from_quat_wxyz(np.array([0.0, 1.0, 0.0, 0.0]))[:, 2] @ T[:3, 2] > np.cos(2e-3)
    rng = np.random.default_rng(0)
    for _ in range(20):
        q = rng.uniform(model.q_lower, model.q_upper)
        c = centred_in_range(q, model.q_lower, model.q_upper)
        np.testing.assert_allclose(kin.world2nozzle(base, c), kin.world2nozzle(base, q), atol=1e-9)
        mid = 0.5 * (model.q_lower + model.q_upper)
        assert np.all(np.abs(c - mid) <= np.abs(q - mid) + 1e-12)
    with pytest.raises(InputError, match="cannot be reached"):
        start_configuration(model, base, target + np.array([3.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0, 0.0]))


def _mpc_run(model, seconds, latency, compensation, seed=4, **plant_errors):
    from armstone.control.settings import MPCSettings
    from armstone.sim.mpc_adapter import mpc_controller_for_layer
    from armstone.sim.session import LayerReference

    tl, (lt, xyz, quat, s, extr, bt, base) = straight_line(seconds)
    r = np.tile([0.06, 0.06, 0.1], (len(lt), 1))
    ref = LayerReference(0, lt, s, xyz, quat, extr, bt, base, lt, r, r)
    ctl = mpc_controller_for_layer(model, MPCSettings(mode="hybrid", delay_compensation=compensation), ref,
                                   latency=latency, base_rate_hz=50.0)
    rng = np.random.default_rng(seed)
    plant = make_plant(model, rng, **plant_errors)
    q0 = start_configuration(model, tl.base_ref[0], tl.ee_ref[0, :3], tl.ee_ref[0, 3:])
    try:
        return run_layer(0, plant, ExternalTracking(0.0, 0.0, rng), ctl, tl, tl.base_ref[0], q0, mpc_rate_hz=30.0,
                         max_ee_error_m=0.1, latency=latency)
    finally:
        plant.close()


def test_without_delays_the_compensated_loop_is_the_undelayed_one_bit_for_bit(model):
    from armstone.control.latency import LoopLatency

    plain = _mpc_run(model, 2.0, None, "none")
    zero = _mpc_run(model, 2.0, LoopLatency(0.01), "predict")
    for name in ("base_true", "q", "u_cmd", "ee_true"):
        np.testing.assert_array_equal(getattr(zero, name), getattr(plain, name), err_msg=name)


def test_sixty_ms_with_prediction_stays_bounded_and_a_long_delay_without_it_diverges(model):
    from armstone.control.latency import LoopLatency

    undelayed = _mpc_run(model, 6.0, None, "none").ee_error_m()
    # 60 ms sensing to acting, spread as on the robot: readings, compute, actuation (arm and base differ).
    lat = LoopLatency(0.01, arm_measurement=1, base_measurement=2, compute=3, arm_actuation=2, base_actuation=1)
    tr = _mpc_run(model, 6.0, lat, "predict")
    e = tr.ee_error_m()
    assert tr.meta["status"] == "complete" and tr.meta["delay_ticks"]["compute"] == 3
    # Past the start (where the first commands are still in flight) it tracks as the undelayed loop does.
    assert e[100:].mean() < 1.25 * undelayed[100:].mean() + 2e-5 and e.max() < 3e-3
    with pytest.raises(SimulationDiverged, match="cannot follow"):
        _mpc_run(model, 6.0, LoopLatency(0.01, arm_actuation=10, base_actuation=10), "none")


def test_a_compute_delay_longer_than_the_mpc_period_skips_solves(model):
    from armstone.control.latency import LoopLatency

    tr = _mpc_run(model, 2.0, LoopLatency(0.01, compute=5), "predict")
    solves = np.flatnonzero(tr.mpc_update)
    assert np.diff(solves[1:]).min() >= 5  # after the first (at once), no solve starts while one is pending
    assert len(solves) < mpc_ticks(tr.t_s, 30.0).sum()


class _NumberedPolicies(DiffIKController):
    """Each update a new policy, numbered; the planned speed it reports is its number."""

    def update(self, t, x):
        super().update(t, x)
        policy = _Numbered(self, self.updates)
        return policy

    def planned_nozzle_speed(self, policy, t):
        return (policy.number, policy.number + 0.5)


class _Numbered:
    def __init__(self, controller, number):
        self.controller, self.number = controller, number

    def evaluate(self, t, x):
        return self.controller.evaluate(t, x)


def test_the_planned_speed_recorded_is_that_of_the_policy_in_force(model):
    from armstone.control.latency import LoopLatency

    tl, _ = straight_line(1.0)
    kin = WholeBodyKinematics.from_model(model)
    rng = np.random.default_rng(5)
    plant = make_plant(model, rng)
    q0 = start_configuration(model, tl.base_ref[0], tl.ee_ref[0, :3], tl.ee_ref[0, 3:])
    try:
        tr = run_layer(0, plant, ExternalTracking(0.0, 0.0, rng), _NumberedPolicies(kin, tl), tl, tl.base_ref[0], q0,
                       mpc_rate_hz=30.0, max_ee_error_m=0.1, latency=LoopLatency(0.01, compute=2))
    finally:
        plant.close()
    solves = np.flatnonzero(tr.mpc_update)
    assert tr.nozzle_speed_plan[0].tolist() == [1.0, 1.5]  # the first acts at once
    for i, k in enumerate(solves[1:], start=2):  # later ones two ticks after their solve
        if k + 2 >= len(tr):
            break
        assert tr.nozzle_speed_plan[k + 1, 0] == i - 1 and tr.nozzle_speed_plan[k + 2, 0] == i
    np.testing.assert_array_equal(tr.nozzle_speed_plan[:, 1], tr.nozzle_speed_plan[:, 0] + 0.5)
    plain = _run(model, tl, DiffIKController(kin, tl), np.random.default_rng(5))
    assert np.isnan(plain.nozzle_speed_plan).all()  # a controller without a plan records none


def test_the_mpc_plans_the_nozzle_at_the_print_speed_ahead(model):
    from armstone.control.latency import LoopLatency
    from armstone.control.settings import MPCSettings
    from armstone.sim.mpc_adapter import mpc_controller_for_layer
    from armstone.sim.session import LayerReference

    tl, (lt, xyz, quat, s, extr, bt, base) = straight_line(3.0)
    r = np.tile([0.06, 0.06, 0.1], (len(lt), 1))
    ref = LayerReference(0, lt, s, xyz, quat, extr, bt, base, lt, r, r)
    lat = LoopLatency(0.01, compute=3, arm_actuation=1, base_actuation=1)
    ctl = mpc_controller_for_layer(model, MPCSettings(mode="hybrid"), ref, latency=lat, base_rate_hz=50.0,
                                   planned_speed_ahead_s=0.1)
    rng = np.random.default_rng(6)
    plant = make_plant(model, rng)
    q0 = start_configuration(model, tl.base_ref[0], tl.ee_ref[0, :3], tl.ee_ref[0, 3:])
    try:
        tr = run_layer(0, plant, ExternalTracking(0.0, 0.0, rng), ctl, tl, tl.base_ref[0], q0, mpc_rate_hz=30.0,
                       max_ee_error_m=0.1, latency=lat)
    finally:
        plant.close()
    v = tr.nozzle_speed_plan
    assert np.isfinite(v).all()
    # the line at 3 cm/s past the start; 0.1 s ahead the plan sees the line's end at 3 s, and stops
    np.testing.assert_allclose(v[100:270], 0.03, rtol=0.1)
    assert v[295, 0] < 0.5 * 0.03 and v[270, 0] > 0.9 * 0.03
    # the nozzle does what was planned: its true speed 0.1 s later, on average
    true = np.linalg.norm(np.diff(tr.ee_true[:, :2], axis=0), axis=1) / 0.01
    assert abs(np.mean(v[100:270, 0]) - np.mean(true[110:280])) < 1e-3
