"""The nozzle speed a plan predicts ahead (armstone.control.planned_speed)."""

from __future__ import annotations

import numpy as np
import pytest

from armstone.control.planned_speed import PlannedNozzleSpeed
from armstone.control.policy import Policy, SolveStats
from armstone.sim.mpc_adapter import MPCController


class _TipAhead:
    """A stand-in kinematics: the nozzle 0.5 m ahead of the base along its heading, plus q_1 along world x."""

    def world2nozzle(self, b: np.ndarray, q: np.ndarray) -> np.ndarray:
        T = np.tile(np.eye(4), (len(b), 1, 1))
        T[:, 0, 3] = b[:, 0] + 0.5 * np.cos(b[:, 2]) + q[:, 0]
        T[:, 1, 3] = b[:, 1] + 0.5 * np.sin(b[:, 2])
        return T


def _plan(t_nodes, u):
    """A plan from the origin at rest holding ``u[k]`` over interval k (nx = 4: x, y, yaw, q_1)."""
    u = np.asarray(u, dtype=np.float64)
    x = np.zeros((len(t_nodes), 4))
    for k in range(len(u)):
        dt = t_nodes[k + 1] - t_nodes[k]
        x[k + 1] = x[k] + u[k] * dt  # no yaw rate in these plans: the base moves straight
    n = len(u)
    return Policy(t_nodes, x, u, np.zeros((n, 4, 4)), np.full(4, -9.0), np.full(4, 9.0), SolveStats(0, 0, 1, 1, 0))


def test_the_plan_is_read_ahead_where_it_changes_speed():
    # base at 3 cm/s for 0.5 s, then the arm joint adds 2 cm/s along x and the base crosses at 4 cm/s in y
    t = np.array([10.0, 10.5, 11.0, 14.0])
    p = _plan(t, [[0.03, 0, 0, 0], [0, 0.04, 0, 0.02], [0, 0.04, 0, 0.02]])
    speed = PlannedNozzleSpeed(_TipAhead(), (0.1, 0.11), 0.01)
    np.testing.assert_allclose(speed(p, 10.0), [0.03, 0.03], rtol=1e-9)
    np.testing.assert_allclose(speed(p, 10.35), [0.03, 0.03], rtol=1e-9)  # 0.45 and 0.46 s on: still the first
    # 0.55 s on: the joint's 2 cm/s along x and the base's 4 cm/s along y
    np.testing.assert_allclose(speed(p, 10.45), [np.hypot(0.02, 0.04)] * 2, rtol=1e-9)
    # the first read straddles the change (its difference half each side), the second is past it
    a, b = speed(p, 10.4)
    assert 0.03 < a < np.hypot(0.02, 0.04) and b == pytest.approx(np.hypot(0.02, 0.04), rel=1e-9)


def test_a_turning_base_moves_the_nozzle_at_its_lever_arm():
    t = np.array([0.0, 1.0, 4.0])
    p = _plan(t, [[0.0, 0.0, 0.2, 0.0], [0.0, 0.0, 0.2, 0.0]])
    speed = PlannedNozzleSpeed(_TipAhead(), (0.1,), 0.01)
    assert speed(p, 0.0)[0] == pytest.approx(0.5 * 0.2, rel=1e-4)


def test_the_adapter_offers_the_speed_only_when_asked():
    speed = PlannedNozzleSpeed(_TipAhead(), (0.1,), 0.01)
    assert not hasattr(MPCController(None, None), "planned_nozzle_speed")
    assert MPCController(None, None, planned_speed=speed).planned_nozzle_speed is speed
    with pytest.raises(ValueError, match="ahead_s"):
        PlannedNozzleSpeed(_TipAhead(), (-0.1,), 0.01)
