"""Sag and jitter models: the figures they are built to give."""

from __future__ import annotations

import math

import numpy as np
import pytest

from armstone.sim.arm_errors import JointJitter
from armstone.sim.plant_settings import ArmSag


def test_sag_grows_linearly_from_near_to_far():
    sag = ArmSag(True, 0.004, 0.2, 0.75, max_tilt_rad=0.0)
    arm = np.array([1.0, 2.0])
    rng = np.random.default_rng(0)
    for _ in range(50):
        rho = rng.uniform(0.0, 1.2)
        ang = rng.uniform(-np.pi, np.pi)
        nozzle = arm + rho * np.array([np.cos(ang), np.sin(ang)])
        expect = -0.004 * min(max((rho - 0.2) / 0.55, 0.0), 1.0)
        assert sag.drop_m(arm, nozzle) == pytest.approx(expect, abs=1e-12)
    assert ArmSag(False, 0.004, 0.2, 0.75, 0.0).drop_m(arm, arm + [0.75, 0]) == 0.0


@pytest.mark.parametrize("seed", range(3))
def test_sag_tilts_the_nozzle_toward_the_stretch_and_shows_in_roll_pitch(seed):
    from armstone.evaluate.orientation import roll_pitch_errors, tilt_error
    from armstone.robot.rotations import matrix_from_quat_wxyz

    rng = np.random.default_rng(seed)
    sag = ArmSag(True, 0.004, 0.2, 0.75, max_tilt_rad=0.005)
    arm = rng.normal(size=2)
    down = np.array([0.0, 1.0, 0.0, 0.0])  # nozzle z along world -z
    for _ in range(20):
        rho, ang = rng.uniform(0.0, 1.2), rng.uniform(-np.pi, np.pi)
        u = np.array([np.cos(ang), np.sin(ang)])
        pose = np.concatenate([arm + rho * u, [0.05], down])
        out = sag.apply(arm, pose)
        frac = min(max((rho - 0.2) / 0.55, 0.0), 1.0)
        assert out[2] - pose[2] == pytest.approx(-0.004 * frac, abs=1e-12)
        assert np.allclose(out[:2], pose[:2])
        assert np.linalg.norm(out[3:]) == pytest.approx(1.0)
        # the nozzle axis (world -z before) turns by the tilt, its tip end swinging back under the
        # arm: the frame turns the way that lowers what lies ahead along u
        z_axis = matrix_from_quat_wxyz(out[3:])[:, 2]
        assert float(tilt_error(down[None], out[None, 3:])[0]) == pytest.approx(0.005 * frac, abs=1e-9)
        if frac > 0:
            assert np.dot(z_axis[:2], u) < 0 and abs(np.cross(np.append(u, 0), z_axis)[2]) < 1e-9
        roll, pitch = roll_pitch_errors(down[None], out[None, 3:])
        assert np.hypot(roll[0], pitch[0]) == pytest.approx(0.005 * frac, rel=1e-3, abs=1e-9)
    off = ArmSag(True, 0.004, 0.2, 0.75, max_tilt_rad=0.0)  # no tilt: only the drop
    pose = np.concatenate([arm + [0.75, 0.0], [0.05], down])
    assert np.allclose(off.apply(arm, pose)[3:], down)
    assert np.allclose(ArmSag(False, 0.004, 0.2, 0.75, 0.005).apply(arm, pose), pose)


def test_jitter_reaches_its_stationary_amplitude():
    amp = np.array([1e-4, 8e-4, 8e-4, 1e-4, 8e-4, 1e-4])
    jit = JointJitter(True, amp, 3.0, 0.3, 0.2, 0.01, np.random.default_rng(0))
    e = np.array([jit.step(np.zeros(6)) for _ in range(60_000)])
    np.testing.assert_allclose(e.std(axis=0), amp, rtol=0.15)
    # It oscillates: the spectrum peaks near its natural frequency.
    f = np.fft.rfftfreq(len(e), 0.01)
    peak = f[np.argmax(np.abs(np.fft.rfft(e[:, 1]))[1:]) + 1]
    assert 1.5 < peak < 4.5


def test_jitter_fades_with_joint_speed_and_can_be_off():
    amp = np.full(6, 1e-3)
    jit = JointJitter(True, amp, 3.0, 0.3, 0.2, 0.01, np.random.default_rng(1))
    fast = np.array([jit.step(np.full(6, 0.25)) for _ in range(500)])
    assert not fast.any()
    half = np.array([jit.step(np.full(6, 0.1)) for _ in range(5000)])
    assert 0.3e-3 < half.std() < 0.7e-3
    off = JointJitter(False, amp, 3.0, 0.3, 0.2, 0.01, np.random.default_rng(1))
    assert not np.any([off.step(np.zeros(6)) for _ in range(100)])


def test_jitter_is_reproducible_from_its_seed():
    amp = np.full(6, 1e-3)
    j1 = JointJitter(True, amp, 3.0, 0.3, 0.2, 0.01, np.random.default_rng(5))
    j2 = JointJitter(True, amp, 3.0, 0.3, 0.2, 0.01, np.random.default_rng(5))
    np.testing.assert_array_equal([j1.step(np.zeros(6)) for _ in range(300)], [j2.step(np.zeros(6)) for _ in range(300)])


def test_block_evaluation_equals_the_step_by_step_recursion():
    amp = np.array([1e-4, 8e-4, 8e-4, 1e-4, 8e-4, 1e-4])
    dt, w, zeta = 0.01, 2 * np.pi * 3.0, 0.3
    jit = JointJitter(True, amp, 3.0, zeta, 0.2, dt, np.random.default_rng(9))
    got = np.array([jit.step(np.zeros(6)) for _ in range(350)])
    # The same draws, replayed through the recursion one tick at a time.
    rng = np.random.default_rng(9)
    e, v = amp * rng.standard_normal(6), amp * w * rng.standard_normal(6)
    drive = amp * np.sqrt(4 * zeta * w**3 / dt)
    xi = np.concatenate([rng.standard_normal((100, 6)) for _ in range(4)])
    want = []
    for k in range(350):
        v = v + dt * (drive * xi[k] - 2 * zeta * w * v - w * w * e)
        e = e + dt * v
        want.append(e)
    np.testing.assert_allclose(got, np.array(want), rtol=1e-9, atol=1e-15)


@pytest.mark.parametrize("seed", range(3))
def test_sag_on_floats_is_the_vectorised_formula_bit_for_bit(seed):
    # The plant's per-tick path (apply_floats) against the drop, tilt axis and Hamilton product
    # written with numpy: the same doubles, so the simulated traces do not move.
    from armstone.robot.rotations import quat_wxyz_multiply

    rng = np.random.default_rng(seed)
    for sag in (ArmSag(True, 0.004, 0.2, 0.75, max_tilt_rad=0.005), ArmSag(True, 0.0, 0.2, 0.75, 0.005),
                ArmSag(True, 0.004, 0.2, 0.75, 0.0)):
        for _ in range(50):
            arm = rng.normal(size=2)
            q = rng.normal(size=4)
            pose = np.concatenate([arm + rng.uniform(-1.0, 1.0, 2), [rng.normal()], q / np.linalg.norm(q)])
            expect = pose.copy()
            dx, dy = float(pose[0] - arm[0]), float(pose[1] - arm[1])
            rho = math.hypot(dx, dy)
            frac = min(max((rho - sag.near_m) / (sag.far_m - sag.near_m), 0.0), 1.0)
            expect[2] += -sag.max_drop_m * frac if sag.max_drop_m else 0.0
            angle = sag.max_tilt_rad * frac
            if angle:
                turn = np.concatenate([[math.cos(0.5 * angle)], math.sin(0.5 * angle) * np.array([-dy / rho, dx / rho, 0.0])])
                expect[3:] = quat_wxyz_multiply(turn, pose[3:])
            got = sag.apply_floats(float(arm[0]), float(arm[1]), pose.tolist())
            assert np.array_equal(np.array(got), expect)
            assert np.array_equal(sag.apply(arm, pose), expect)
