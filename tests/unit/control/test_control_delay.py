"""Delay compensation: the prediction over a pure delay is the true state; the policy acts time-shifted."""

from __future__ import annotations

import math

import numpy as np
import pytest

from armstone.control.delay import DelayCompensatedPolicy, DelayPredictor
from armstone.control.latency import HISTORY_TICKS, LoopLatency, ticks_of
from armstone.control.dynamics import integrate
from armstone.control.policy import Policy, SolveStats
from armstone.sim.base_drive import HolonomicBase, MecanumGeometry
from armstone.sim.plant_settings import BreakawayFriction, WheelSlip

DT = 0.01


def _commands(rng: np.random.Generator, n: int) -> np.ndarray:
    """Smooth random commands (base twist, six joint speeds), as a controller sends them."""
    knots = rng.normal(size=(n // 20 + 2, 9)) * np.array([0.05, 0.05, 0.2, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3])
    t = np.arange(n) / 20.0
    return np.stack([np.interp(t, np.arange(len(knots)), knots[:, j]) for j in range(9)], axis=1)


def _delayed_plant(lat: LoopLatency, U: np.ndarray, x0: np.ndarray, base_rate_hz: float, t0: float = 0.0):
    """The model with pure delays: the arm holds the command sent n_a ticks ago; the base drive (the
    plant's own, ideal: no lag, friction or slip) samples the arrived command at its rate."""
    drive = HolonomicBase(MecanumGeometry(0.076, 0.3, 0.26), BreakawayFriction(False, 0, 0), WheelSlip(False, 0, 0),
                          rate_hz=base_rate_hz, response_time_s=0.0, v_max_mps=np.array([9.0, 9.0]),
                          omega_max_radps=9.0, rng=np.random.default_rng(0))
    X = np.empty((len(U) + 1, 9))
    X[0] = x0
    zero = np.zeros(9)
    for j in range(len(U)):
        arm = U[j - lat.arm_actuation] if j >= lat.arm_actuation else zero
        base = U[j - lat.base_actuation] if j >= lat.base_actuation else zero
        v, _ = drive.step(t0 + j * DT, base[:3], DT)
        X[j + 1] = integrate(X[j], np.concatenate([v, arm[3:]]), DT)
    return X


@pytest.mark.parametrize("lat", [
    LoopLatency(DT, arm_measurement=1, base_measurement=2, compute=3, arm_actuation=1, base_actuation=2),
    LoopLatency(DT, arm_measurement=0, base_measurement=0, compute=0, arm_actuation=6, base_actuation=6),
    LoopLatency(DT, arm_measurement=4, base_measurement=1, compute=0, arm_actuation=3, base_actuation=0),
])
@pytest.mark.parametrize("t0", [0.0, 12.345])
def test_prediction_over_a_pure_delay_is_the_true_state(lat, t0):
    rng = np.random.default_rng(7)
    n = 400
    U = _commands(rng, n)
    x0 = np.concatenate([[0.4, -0.2, 0.3], rng.uniform(-1, 1, 6)])
    X = _delayed_plant(lat, U, x0, 50.0, t0)
    p = DelayPredictor(lat, 6, base_rate_hz=50.0)
    p.reset(t0)
    plan_ahead = lambda i: U[i]  # noqa: E731 - the commands still to be sent, known to this test
    worst = 0.0
    for k in range(n - 20):
        read = np.concatenate([X[max(k - lat.base_measurement, 0), :3], X[max(k - lat.arm_measurement, 0), 3:]])
        aheads = (0, 1, lat.compute + max(lat.arm_actuation, lat.base_actuation), 13)
        for ahead in aheads:
            got = p.predict(k, read, k + ahead, plan_ahead)
            worst = max(worst, float(np.max(np.abs(got - X[k + ahead]))))
        # several targets from one reading, in any order: bit for bit the single predictions
        many = p.predict_many(k, read, [k + a for a in aheads[::-1]], plan_ahead)
        for a, got in zip(aheads[::-1], many):
            np.testing.assert_array_equal(got, p.predict(k, read, k + a, plan_ahead))
        p.record(k, U[k])
    assert worst < 1e-12


def test_without_delay_the_prediction_is_the_reading():
    p = DelayPredictor(LoopLatency(DT), 6, base_rate_hz=50.0)
    p.reset(0.0)
    x = np.arange(9.0)
    for k in range(5):
        np.testing.assert_array_equal(p.predict(k, x, k), x)
        p.record(k, np.ones(9))


def test_commands_not_sent_come_from_the_plan_and_old_ones_from_the_history():
    lat = LoopLatency(DT, arm_actuation=2, base_actuation=2)
    p = DelayPredictor(lat, 6)
    p.reset(0.0)
    for k in range(10):
        p.record(k, np.full(9, 1.0))
    x = np.zeros(9)
    # From tick 10 to 14 the joints move with commands 8, 9 (sent) and 10, 11 (planned).
    got = p.predict(10, x, 14, plan=lambda i: np.full(9, 3.0))
    assert got[3:] == pytest.approx(np.full(6, DT * (1 + 1 + 3 + 3)))
    assert p.predict(10, x, 14)[3:] == pytest.approx(np.full(6, DT * 2))  # no plan: the unsent are zero
    with pytest.raises(ValueError, match="already recorded"):
        p.record(3, np.zeros(9))


def test_the_history_is_bounded_and_skipped_ticks_send_zero():
    p = DelayPredictor(LoopLatency(DT, arm_actuation=1), 6)
    p.reset(0.0)
    p.record(0, np.ones(9))
    p.record(3, np.ones(9))  # ticks 1 and 2 sent nothing
    assert p.predict(3, np.zeros(9), 4)[3] == pytest.approx(0.0)  # command of tick 2
    assert p.predict(2, np.zeros(9), 3)[3] == pytest.approx(0.0)
    for k in range(4, HISTORY_TICKS + 10):
        p.record(k, np.ones(9))
    with pytest.raises(ValueError, match="older than the history"):
        p.predict(5, np.zeros(9), 6)  # replays command 4, long overwritten


def test_delays_round_up_to_whole_ticks_and_are_checked():
    assert ticks_of(0.0, DT) == 0 and ticks_of(0.03, DT) == 3 and ticks_of(0.07, DT) == 7
    assert ticks_of(0.015, DT) == 2 and ticks_of(1e-4, DT) == 1
    for bad in (-0.01, math.inf, math.nan):
        with pytest.raises(ValueError, match="finite and >= 0"):
            ticks_of(bad, DT)
    with pytest.raises(ValueError, match="outside"):
        LoopLatency(DT, compute=HISTORY_TICKS)
    lat = LoopLatency(DT, arm_measurement=1, base_measurement=1, compute=3, arm_actuation=1, base_actuation=2)
    assert lat.total_ms() == pytest.approx((50.0, 60.0)) and lat.any and not LoopLatency(DT).any


def _policy(t0: float, ff: np.ndarray, gain: float) -> Policy:
    t = t0 + np.arange(11) * 0.1
    X = np.zeros((11, 9))
    U = np.tile(ff, (10, 1))
    K = np.tile(-gain * np.eye(9), (10, 1, 1))
    stats = SolveStats(t_s=t0, solve_time_s=0.0, iterations=1, step_length=1.0, cost=0.0)
    X[1:] = np.cumsum(U * 0.1, axis=0)
    return Policy(t, X, U, K, np.full(9, -10.0), np.full(9, 10.0), stats)


def test_the_compensated_policy_acts_where_its_command_lands_and_records_it():
    lat = LoopLatency(DT, arm_measurement=2, base_measurement=2, arm_actuation=3, base_actuation=3)
    p = DelayPredictor(lat, 6)
    p.reset(0.0)
    inner = _policy(0.0, np.zeros(9), gain=1.0)  # u = -(x - 0): pulls the state to the origin
    pol = DelayCompensatedPolicy(inner, p)
    for k in range(5):
        p.record(k, np.full(9, 0.5))
    x_read = np.full(9, 0.1)
    u = pol.evaluate(5 * DT, x_read)
    # The reading (tick 3) plus commands 0.5 held over ticks 3..7 (sent at 0..4): 0.1 + 5 * 0.005.
    expected_state = 0.1 + 5 * DT * 0.5
    assert u[3:] == pytest.approx(np.full(6, -expected_state))
    assert p.sent == 6 and p.active is pol
    np.testing.assert_array_equal(p._rows[5], u)
