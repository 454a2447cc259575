"""The compiled per-tick delay compensation against its Python reference, bit for bit (issue 16)."""

from __future__ import annotations

import numpy as np
import pytest

from armstone.control.delay import DelayCompensatedPolicy, DelayPredictor
from armstone.control.kernels import CompiledKinematics
from armstone.control.latency import LoopLatency
from armstone.control.planned_speed import PlannedNozzleSpeed
from armstone.control.policy import Policy, SolveStats

DT = 0.01


def _random_policy(rng: np.random.Generator, t0: float, nx: int = 9, N: int = 14) -> Policy:
    """A solved plan as the MPC returns one: irregular nodes, turning base, gains, tight clips."""
    t = t0 + np.concatenate([[0.0], np.cumsum(rng.uniform(0.02, 0.3, N))])
    X = np.column_stack([rng.uniform(-2, 2, (N + 1, 2)), rng.uniform(-np.pi, np.pi, N + 1),
                         rng.uniform(-2, 2, (N + 1, nx - 3))])
    U = rng.normal(scale=[0.05, 0.05, 0.4] + [0.4] * (nx - 3), size=(N, nx))
    U[rng.random(N) < 0.3, 2] = 0.0  # omega = 0 exactly: the series branch
    K = rng.normal(scale=0.5, size=(N, nx, nx))
    stats = SolveStats(t_s=t0, solve_time_s=0.0, iterations=1, step_length=1.0, cost=0.0)
    return Policy(t, X, U, K, np.full(nx, -0.3), np.full(nx, 0.3), stats, compiled=True)


@pytest.mark.parametrize("lat, rate", [
    (LoopLatency(DT, arm_measurement=1, base_measurement=2, compute=3, arm_actuation=1, base_actuation=2), 50.0),
    (LoopLatency(DT, arm_measurement=0, base_measurement=0, compute=0, arm_actuation=0, base_actuation=0), None),
    (LoopLatency(DT, arm_measurement=4, base_measurement=1, compute=2, arm_actuation=3, base_actuation=3), 50.0),
    (LoopLatency(DT, arm_measurement=2, base_measurement=6, compute=4, arm_actuation=5, base_actuation=0), 33.0),
])
@pytest.mark.parametrize("t0", [0.0, 17.123])
def test_the_compiled_tick_is_the_reference_bit_for_bit(lat, rate, t0):
    rng = np.random.default_rng(11)
    ref, fast = DelayPredictor(lat, 6, rate), DelayPredictor(lat, 6, rate, compiled=True)
    ref.reset(t0)
    fast.reset(t0)
    active: dict[str, DelayCompensatedPolicy | None] = {"ref": None, "fast": None}
    for k in range(300):
        x = rng.uniform(-1, 1, 9)
        if k % 3 == 0:  # a solve: the state it starts from, predicted through the policy in force
            k0 = k + lat.compute + min(lat.arm_actuation, lat.base_actuation)
            a = ref.predict(k, x, k0, active["ref"].plan if active["ref"] is not None else None)
            b = fast.predict_from(k, x, k0, active["fast"])
            np.testing.assert_array_equal(b, a)
            inner = _random_policy(rng, t0 + k * DT - rng.uniform(0, 0.05))
            active = {"ref": DelayCompensatedPolicy(inner, ref), "fast": DelayCompensatedPolicy(inner, fast)}
        t = t0 + k * DT
        u_ref, u_fast = active["ref"].evaluate(t, x), active["fast"].evaluate(t, x)
        np.testing.assert_array_equal(u_fast, u_ref)
        assert fast.sent == ref.sent == k + 1 and fast.active is active["fast"]
    np.testing.assert_array_equal(fast._rows, np.array(ref._rows))


def test_a_compiled_predictor_still_takes_any_plan_and_says_what_is_wrong():
    lat = LoopLatency(DT, arm_measurement=1, base_measurement=1, arm_actuation=2, base_actuation=2)
    ref, fast = DelayPredictor(lat, 6, 50.0), DelayPredictor(lat, 6, 50.0, compiled=True)
    for p in (ref, fast):
        p.reset(0.0)
        for k in range(5):
            p.record(k, np.full(9, 0.1 * k))
    plan = lambda i: np.full(9, 0.01 * i)  # noqa: E731 - a plan that is not a policy's: the Python path
    np.testing.assert_array_equal(fast.predict(5, np.ones(9), 9, plan), ref.predict(5, np.ones(9), 9, plan))
    pol = DelayCompensatedPolicy(_random_policy(np.random.default_rng(0), 0.0), fast)
    with pytest.raises(Exception, match="not finite"):
        pol.evaluate(5 * DT, np.full(9, np.nan))
    assert fast.sent == 5  # nothing recorded
    with pytest.raises(ValueError, match="already recorded"):
        pol.evaluate(4 * DT, np.ones(9))


@pytest.mark.parametrize("seed", range(3))
def test_the_compiled_planned_speed_is_the_reference_bit_for_bit(kin, seed):
    rng = np.random.default_rng(seed)
    ck = CompiledKinematics(kin)
    ref = PlannedNozzleSpeed(ck, (0.3, 0.31), DT)
    fast = PlannedNozzleSpeed(ck, (0.3, 0.31), DT, compiled=True)
    assert fast._kernel is not None
    pol = _random_policy(rng, 5.0)
    for t in rng.uniform(4.9, pol.t_end_s + 0.2, 50):
        np.testing.assert_array_equal(fast(pol, t), ref(pol, t))
