"""Retiming a print path (issue 17): the curvature limit, the acceleration limit along the path, and the
new clock (monotone, the path's length kept, a straight path at its design speed)."""

from __future__ import annotations

import numpy as np
import pytest

from armstone.plan.retime import retime_layer, retimed_clock, speed_profile, turn_curvature
from armstone.plan.retime_settings import RetimeSettings

SPEED = 0.03
ON = RetimeSettings(enabled=True, lateral_accel_mps2=0.05)  # a 90 deg turn at 1.3 cm/s


def _arc(points: np.ndarray, spacing: float = 0.0025) -> tuple[np.ndarray, np.ndarray]:
    """A polyline resampled at ``spacing`` (m), with its arc length."""
    seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
    s_knots = np.concatenate([[0.0], np.cumsum(seg)])
    s = np.arange(0.0, s_knots[-1] + 1e-12, spacing)
    xyz = np.stack([np.interp(s, s_knots, points[:, j]) for j in range(points.shape[1])], axis=1)
    return xyz, s


def _random_path(rng, n=400):
    """A random walk in the plane of 2.5 mm steps turning by up to 60 deg a step, at z = 0.01 m."""
    heading = np.cumsum(rng.uniform(-np.pi / 3, np.pi / 3, n))
    xy = np.concatenate([[[0.0, 0.0]], np.cumsum(0.0025 * np.column_stack([np.cos(heading), np.sin(heading)]), axis=0)])
    xyz = np.column_stack([xy, np.full(len(xy), 0.01)])
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(xyz, axis=0), axis=1))])
    return xyz, s


@pytest.mark.parametrize("radius", [0.005, 0.02, 0.1])
def test_curvature_of_a_circle_is_its_inverse_radius(radius):
    phi = np.linspace(0.0, 2 * np.pi, 2000)
    xyz = np.column_stack([radius * np.cos(phi), radius * np.sin(phi), np.zeros(len(phi))])
    s = radius * phi
    window = min(0.01, radius)  # chords of half the window on the circle
    k = turn_curvature(xyz, s, window)
    inner = (s > window) & (s < s[-1] - window)
    np.testing.assert_allclose(k[inner], 1.0 / radius, rtol=2e-3)


def test_a_straight_path_keeps_the_design_speed_and_its_clock():
    xyz, s = _arc(np.array([[0.0, 0.0, 0.01], [0.5, 0.2, 0.01]]))
    t = s / SPEED
    r = retime_layer(xyz, s, t, ON)
    np.testing.assert_allclose(r.v_mps, SPEED, rtol=1e-12)
    np.testing.assert_allclose(r.t_new_s, t, rtol=1e-12, atol=1e-9)
    assert abs(r.added_s) < 1e-9


def test_a_corner_slows_the_nozzle_to_its_limits():
    xyz, s = _arc(np.array([[0.0, 0.0, 0.01], [0.2, 0.0, 0.01], [0.2, 0.2, 0.01]]))
    r = retime_layer(xyz, s, s / SPEED, ON)
    corner = np.argmin(np.abs(s - 0.2))
    kappa = turn_curvature(xyz, s, ON.curvature_window_m)
    # a 90 deg turn over half the window each side: kappa = (pi / 2) / (window / 2)
    assert kappa[corner] == pytest.approx(np.pi / ON.curvature_window_m, rel=1e-6)
    assert r.v_mps[corner] == pytest.approx(np.sqrt(ON.lateral_accel_mps2 / kappa[corner]), rel=1e-9)
    assert r.v_mps[corner] < 0.5 * SPEED
    # far from the corner (more than the braking distance and the window away) the design speed
    brake_m = SPEED**2 / (2 * ON.tangential_accel_mps2) + ON.curvature_window_m
    far = np.abs(s - 0.2) > brake_m + 0.003
    np.testing.assert_allclose(r.v_mps[far], SPEED, rtol=1e-12)
    assert r.added_s > 0.1


@pytest.mark.parametrize("seed", range(5))
def test_the_profile_respects_its_limits_on_random_paths(seed):
    rng = np.random.default_rng(seed)
    xyz, s = _random_path(rng)
    a_lat, a_t = rng.uniform(0.005, 0.1), rng.uniform(0.01, 0.2)
    cap = rng.uniform(0.01, 0.05) * np.ones(len(s))
    kappa = turn_curvature(xyz, s, 0.01)
    v = speed_profile(s, cap, kappa, a_lat, a_t)
    assert np.all(v > 0) and np.all(v <= cap * (1 + 1e-12))
    assert np.all(v**2 * kappa <= a_lat * (1 + 1e-9))  # the lateral acceleration
    accel = np.diff(v**2) / (2 * np.diff(s))  # constant acceleration between samples
    assert np.all(np.abs(accel) <= a_t * (1 + 1e-9))
    # time-optimal: at every sample one of the limits is active
    bound = np.minimum(cap, np.sqrt(a_lat / np.maximum(kappa, 1e-300)))
    fwd = np.concatenate([[np.inf], np.sqrt(v[:-1] ** 2 + 2 * a_t * np.diff(s))])
    bwd = np.concatenate([np.sqrt(v[1:] ** 2 + 2 * a_t * np.diff(s)), [np.inf]])
    np.testing.assert_allclose(v, np.minimum(bound, np.minimum(fwd, bwd)), rtol=1e-9)


@pytest.mark.parametrize("seed", range(5))
def test_the_new_clock_is_monotone_covers_the_path_and_never_runs_ahead(seed):
    rng = np.random.default_rng(seed)
    xyz, s = _random_path(rng)
    t = 2.0 + s / SPEED
    r = retime_layer(xyz, s, t, ON)
    assert r.t_new_s[0] == t[0] and np.all(np.diff(r.t_new_s) > 0)
    assert np.all(np.diff(r.t_new_s) >= np.diff(t) * (1 - 1e-12))  # never faster than the task
    # the path is the same: its length, and the distance the retimed speed covers over the new clock
    covered = np.sum(0.5 * (r.v_mps[:-1] + r.v_mps[1:]) * np.diff(r.t_new_s))
    assert covered == pytest.approx(s[-1], rel=1e-12)
    # times between samples and beyond the end map monotonically through s
    probe = np.sort(rng.uniform(t[0], t[-1] + 5.0, 300))
    mapped = r.new_time(probe)
    assert np.all(np.diff(mapped) >= 0)
    assert r.new_time(np.array([t[-1] + 5.0]))[0] == pytest.approx(r.t_new_s[-1] + 5.0)
    np.testing.assert_allclose(r.new_time(t), r.t_new_s)


def test_retimed_clock_of_a_constant_acceleration():
    s = np.linspace(0.0, 0.1, 11)
    v = np.sqrt(0.01**2 + 2 * 0.05 * s)
    t = retimed_clock(s, v)
    np.testing.assert_allclose(t, (v - 0.01) / 0.05, rtol=1e-12, atol=1e-15)


def test_bad_input_says_what_is_wrong():
    with pytest.raises(ValueError, match="increase strictly"):
        turn_curvature(np.zeros((3, 3)), np.array([0.0, 0.0, 1.0]), 0.01)
    with pytest.raises(ValueError, match="v_cap_mps > 0"):
        speed_profile(np.array([0.0, 1.0]), np.array([0.0, 1.0]), np.zeros(2), 0.1, 0.1)
    with pytest.raises(ValueError, match="lateral_accel_mps2"):
        RetimeSettings(lateral_accel_mps2=0.0)
