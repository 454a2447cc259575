"""Localisation sources: noise levels, odometry drift, SLAM's jumping and smoothed corrections."""

from __future__ import annotations

import numpy as np
import pytest

from armstone.sim.base_drive import integrate_body_velocity
from armstone.sim.localisation import ExternalTracking, SlamLocalisation, WheelOdometry, build_localisation
from armstone.sim.localisation_settings import ExternalTrackingSettings, LocalisationSettings, SlamSettings


def drive(n=3000, dt=0.01, seed=0):
    """A true path with a known body velocity, and odometry that under-reports it by 3 %."""
    rng = np.random.default_rng(seed)
    pose = np.zeros(3)
    poses, v_true, v_odom = [], [], []
    for k in range(n):
        v = np.array([0.05, 0.02 * np.sin(0.01 * k), 0.05]) + 0.002 * rng.standard_normal(3)
        pose = integrate_body_velocity(pose, v, dt)
        poses.append(pose)
        v_true.append(v)
        v_odom.append(0.97 * v)
    return np.array(poses), np.array(v_true), np.array(v_odom)


def test_external_tracking_noise_level():
    loc = ExternalTracking(0.001, 0.002, np.random.default_rng(0))
    truth = np.array([1.0, 2.0, 0.5])
    loc.reset(truth)
    est = np.array([loc.update(k * 0.01, truth, np.zeros(3), 0.01) for k in range(20_000)])
    np.testing.assert_allclose((est - truth).std(axis=0), [0.001, 0.001, 0.002], rtol=0.05)
    assert abs((est - truth).mean()) < 1e-4
    exact = ExternalTracking(0.0, 0.0, np.random.default_rng(0))
    np.testing.assert_array_equal(exact.update(0.0, truth, np.zeros(3), 0.01), truth)


def test_odometry_is_exact_with_exact_wheels_and_drifts_with_slip():
    poses, v_true, v_odom = drive()
    exact = WheelOdometry()
    exact.reset(np.zeros(3))
    est = np.array([exact.update(k * 0.01, poses[k], v_true[k], 0.01) for k in range(len(poses))])
    np.testing.assert_allclose(est, poses, atol=1e-9)
    slipping = WheelOdometry()
    slipping.reset(np.zeros(3))
    est = np.array([slipping.update(k * 0.01, poses[k], v_odom[k], 0.01) for k in range(len(poses))])
    err = np.linalg.norm(est[:, :2] - poses[:, :2], axis=1)
    assert err[-1] > 0.02 and err[-1] > 10 * err[100]  # drift grows with distance travelled


def test_slam_bounds_the_drift_and_smooths_the_jumps():
    poses, _, v_odom = drive(n=6000)
    common = dict(rate_hz=2.0, noise_std_m=0.03, noise_std_rad=0.01, map_error_std_m=0.0, map_error_std_rad=0.0)
    raw = SlamLocalisation(window_s=0.0, rng=np.random.default_rng(1), **common)
    avg = SlamLocalisation(window_s=5.0, rng=np.random.default_rng(1), **common)
    out = {}
    for name, loc in (("raw", raw), ("avg", avg)):
        loc.reset(np.zeros(3))
        est = np.array([loc.update(k * 0.01, poses[k], v_odom[k], 0.01) for k in range(len(poses))])
        out[name] = np.linalg.norm(est[:, :2] - poses[:, :2], axis=1)
    # Odometry alone drifts past 10 cm over this path; SLAM keeps the error near the LiDAR's 3 cm.
    assert out["raw"][1000:].max() < 0.15 and np.median(out["raw"][1000:]) < 0.06
    # The moving average over 10 corrections smooths the jumps (by about sqrt(10) on the noise).
    assert np.median(out["avg"][1000:]) < 0.6 * np.median(out["raw"][1000:])
    jumps_raw = np.abs(np.diff(out["raw"])).max()
    jumps_avg = np.abs(np.diff(out["avg"])).max()
    assert jumps_raw > 0.02 and jumps_avg < 0.5 * jumps_raw


def test_slam_map_error_is_drawn_per_seed():
    a = SlamLocalisation(2.0, 0.0, 0.0, 0.01, 0.005, 5.0, np.random.default_rng(1))
    b = SlamLocalisation(2.0, 0.0, 0.0, 0.01, 0.005, 5.0, np.random.default_rng(2))
    assert not np.allclose(a.bias, b.bias)
    truth = np.array([0.3, -0.2, 0.1])
    a.reset(truth)
    est = a.update(0.0, truth, np.zeros(3), 0.01)
    np.testing.assert_allclose(est, truth + a.bias, atol=1e-12)


def test_build_by_name():
    rng = np.random.default_rng(0)
    assert isinstance(build_localisation(LocalisationSettings(kind="odometry"), rng), WheelOdometry)
    ext = build_localisation(LocalisationSettings(external=ExternalTrackingSettings(0.001, 0.002)), rng)
    assert isinstance(ext, ExternalTracking) and ext.std.tolist() == [0.001, 0.001, 0.002]
    slam = build_localisation(LocalisationSettings(kind="slam", slam=SlamSettings(rate_hz=4.0, window_s=2.0)), rng)
    assert isinstance(slam, SlamLocalisation) and slam.period == 0.25 and slam.window == 8
    with pytest.raises(ValueError, match="unknown localisation"):
        LocalisationSettings(kind="gps")
