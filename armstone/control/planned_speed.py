"""The nozzle speed an MPC plan predicts ahead of now: what a flow controller can read on the robot.

A solved :class:`~armstone.control.policy.Policy` holds its nominal trajectory over the whole
horizon (4 s); the nozzle's planned path is the forward kinematics of its nominal states. At each
tick the extruder's flow is commanded a dead time ahead (:mod:`armstone.sim.extrusion`), so what it
needs is the planned speed at ``t + ahead`` for each ``ahead`` asked: the planned nozzle's speed
in the world's x-y plane (the bead's plane) over one tick centred there, from the policy in force at
``t`` (a delay-compensated policy's inner plan, on the same clock).

The plan knows what the MPC means to do (slow for a corner, the arm's turn, the base's schedule)
and nothing of what the plant will do to it unannounced (a stick-slip of the base, the arm's jitter).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np


class PlannedNozzleSpeed:
    """``speed(policy, t) -> (len(ahead_s),)``: the plan's nozzle speed at ``t + a`` for each ``a``.

    Parameters
    ----------
    kinematics : object
        ``world2nozzle(base_xyyaw (m, 3), q (m, n)) -> (m, 4, 4)`` (the MPC's own kinematics).
    ahead_s : sequence of float
        How far ahead of ``t`` each speed is read, s (>= 0).
    dt_s : float
        The step of the central difference, s (the loop's tick).
    compiled : bool
        One compiled call a tick (:func:`armstone.control.delay_kernels.planned_speeds`, the same
        doubles) when the kinematics are the MPC's compiled ones and the policy evaluates compiled.
    """

    def __init__(self, kinematics, ahead_s: Sequence[float], dt_s: float, compiled: bool = False) -> None:
        self.kin = kinematics
        self.ahead_s = np.asarray(ahead_s, dtype=np.float64)
        if self.ahead_s.ndim != 1 or not len(self.ahead_s) or np.any(self.ahead_s < 0):
            raise ValueError(f"ahead_s must be one or more times >= 0 s, got {list(ahead_s)}")
        if not dt_s > 0:
            raise ValueError(f"dt_s must be > 0, got {dt_s}")
        self.dt_s = float(dt_s)
        # the times each speed differences: t + a - dt/2 and t + a + dt/2
        self._offsets = np.concatenate([self.ahead_s - 0.5 * dt_s, self.ahead_s + 0.5 * dt_s]).tolist()
        self._m = len(self.ahead_s)
        self._kernel = None
        self._kin_args = getattr(kinematics, "_args", None)  # armstone.control.kernels.CompiledKinematics's chain
        if compiled and self._kin_args is not None:
            import armstone.control.delay_kernels as kernels

            kernels.warm_up()  # compile or load now, not in the loop
            self._kernel = kernels.planned_speeds
            self._offsets_arr = np.array(self._offsets)

    def __call__(self, policy, t_s: float) -> np.ndarray:
        plan = getattr(policy, "inner", policy)  # a DelayCompensatedPolicy's solved plan
        t = float(t_s)
        if self._kernel is not None and getattr(plan, "_kernel", None) is not None:
            return self._kernel(plan.t_nodes_s, plan.x_nom, plan.u_ff, t + self._offsets_arr, self._m, self.dt_s,
                                *self._kin_args)
        many = getattr(plan, "nominal_states_list", None)
        if many is not None:
            X = np.array(many([t + o for o in self._offsets]))
        else:
            X = np.array([plan.nominal_state(t + o) for o in self._offsets])
        p = self.kin.world2nozzle(X[:, :3], X[:, 3:])[:, :2, 3].tolist()
        m, dt = self._m, self.dt_s
        # |p_plus - p_minus| / dt: numpy's norm over two entries, sqrt(dx^2 + dy^2), on floats
        out = []
        for a, b in zip(p[:m], p[m:]):
            dx, dy = b[0] - a[0], b[1] - a[1]
            out.append(math.sqrt(dx * dx + dy * dy) / dt)
        return np.array(out)
