"""The base drive: SE(2) integration, mecanum kinematics, the 50 Hz hold, breakaway friction, slip."""

from __future__ import annotations

import math

import numpy as np
import pytest

from armstone.sim.base_drive import HolonomicBase, MecanumGeometry, integrate_body_velocity
from armstone.sim.plant_settings import BreakawayFriction, WheelSlip

GEOM = MecanumGeometry(0.076, 0.3, 0.26)
OFF = BreakawayFriction(False, 0.015, 0.005)
ON = BreakawayFriction(True, 0.015, 0.005)
NOSLIP = WheelSlip(False, 0.0, 0.0)


def base(friction=OFF, slip=NOSLIP, response=0.0, seed=0):
    return HolonomicBase(GEOM, friction, slip, 50.0, response, np.array([0.5, 0.5]), 1.0, np.random.default_rng(seed))


def test_integration_follows_the_arc_exactly():
    rng = np.random.default_rng(0)
    for _ in range(20):
        pose = rng.uniform(-1, 1, 3)
        v = rng.uniform(-0.3, 0.3, 3)
        T = rng.uniform(0.1, 3.0)
        one = integrate_body_velocity(pose, v, T)
        many = pose
        for _ in range(64):
            many = integrate_body_velocity(many, v, T / 64)
        np.testing.assert_allclose(one, many, atol=1e-12)
        # Closed form: the body turns at w on a circle of radius |v| / w.
        w = v[2]
        c, s = math.cos(pose[2]), math.sin(pose[2])
        vx_w, vy_w = c * v[0] - s * v[1], s * v[0] + c * v[1]
        x = pose[0] + (vx_w * math.sin(w * T) - vy_w * (1 - math.cos(w * T))) / w
        y = pose[1] + (vy_w * math.sin(w * T) + vx_w * (1 - math.cos(w * T))) / w
        np.testing.assert_allclose(one[:2], [x, y], atol=1e-12)


def test_without_errors_the_command_is_rendered_exactly():
    b = base()
    rng = np.random.default_rng(1)
    for k in range(50):
        u = rng.uniform(-0.2, 0.2, 3)
        # Commands reach the wheels only on the 50 Hz controller ticks (every other 100 Hz tick).
        v_true, v_odom = b.step(2 * k * 0.01, u, 0.01)
        np.testing.assert_allclose(v_true, u, atol=1e-12)
        np.testing.assert_allclose(v_odom, u, atol=1e-12)


def test_commands_are_held_between_controller_ticks():
    b = base()
    v0, _ = b.step(0.0, np.array([0.1, 0.0, 0.0]), 0.01)
    v1, _ = b.step(0.01, np.array([0.2, 0.0, 0.0]), 0.01)  # not a controller tick: held
    v2, _ = b.step(0.02, np.array([0.2, 0.0, 0.0]), 0.01)
    assert v0[0] == pytest.approx(0.1) and v1[0] == pytest.approx(0.1) and v2[0] == pytest.approx(0.2)


def test_limits_clip_the_command():
    b = base()
    v, _ = b.step(0.0, np.array([2.0, -2.0, 5.0]), 0.01)
    np.testing.assert_allclose(v, [0.5, -0.5, 1.0])


def test_breakaway_friction_holds_slow_starts_and_sticks_again():
    b = base(friction=ON)
    t = 0.0
    for _ in range(100):  # 1 s at 1 cm/s: below breakaway, the base does not move
        v, _ = b.step(t, np.array([0.01, 0.0, 0.0]), 0.01)
        t += 0.01
        assert not np.any(v)
    v, _ = b.step(t, np.array([0.03, 0.0, 0.0]), 0.01)
    t += 0.01
    assert v[0] == pytest.approx(0.03)
    # Once moving, 1 cm/s (above the stop speed) keeps going: hysteresis...
    for _ in range(4):
        v, _ = b.step(t, np.array([0.01, 0.0, 0.0]), 0.01)
        t += 0.01
    assert v[0] == pytest.approx(0.01)
    # ... and below the stop speed it sticks.
    for _ in range(4):
        v, _ = b.step(t, np.array([0.003, 0.0, 0.0]), 0.01)
        t += 0.01
    assert not np.any(v)


def test_response_time_is_first_order():
    tau = 0.05
    b = base(response=tau)
    t, v = 0.0, None
    for _ in range(5):
        v, _ = b.step(t, np.array([0.1, 0.0, 0.0]), 0.01)
        t += 0.01
    assert v[0] == pytest.approx(0.1 * (1 - math.exp(-0.05 / tau)))


def test_slip_separates_odometry_from_truth_reproducibly():
    runs = []
    for _ in range(2):
        b = base(slip=WheelSlip(True, 0.02, 0.05), seed=7)
        out = [b.step(k * 0.01, np.array([0.05, 0.02, 0.1]), 0.01) for k in range(100)]
        runs.append(np.array([np.concatenate(o) for o in out]))
    np.testing.assert_array_equal(runs[0], runs[1])
    v_true, v_odom = runs[0][:, :3], runs[0][:, 3:]
    np.testing.assert_allclose(v_odom, np.tile([0.05, 0.02, 0.1], (100, 1)), atol=1e-12)
    assert np.abs(v_true - v_odom).max() > 1e-4
