"""Delay compensation: the controller predicts the state its next command will act on.

On the robot the state the controller reads is old by its source's measurement delay (the arm's
joint readings; the base pose of the localisation), a solve takes effect a compute delay after the
state it started from, and a command reaches its subsystem an actuation delay after it was sent,
where the subsystem samples it at its own rate (a zero-order hold: the arm's interface every tick
at 100 Hz, the base controller at 50 Hz). Everything here counts in ticks of the policy rate.

:class:`DelayPredictor` keeps the commands already sent and replays them over the delay
(command-history replay: the pattern of Nav2 MPPI's per-axis delay compensation and of OCS2's
MRT, which evaluates the policy at the time its output will act). From a measured state it
integrates the exact kinematic model (:func:`armstone.control.dynamics.integrate`, one tick at a
time) with the input each subsystem holds during each tick; commands not sent yet come from a
plan (the feed-forward of the policy in force). On a plant that is the model with pure delays the
prediction is the true state to rounding (``tests/unit/control/test_control_delay.py``).

:class:`DelayCompensatedPolicy` is the policy the loop evaluates: at tick ``k`` it predicts the
state at ``k + n_a`` for each subsystem (its actuation delay), evaluates the solved policy there
(the policy time-shifted by the actuation delay), and records what it returns as sent.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from armstone.control.latency import HISTORY_TICKS, LoopLatency

class DelayPredictor:
    """Commands sent so far, and the state they lead to.

    Parameters
    ----------
    latency : LoopLatency
    n_joints : int
    base_rate_hz : float, optional
        Rate at which the base controller samples its command (its zero-order hold), on the
        first tick at or after each multiple of its period, as the plant's base drive does; None:
        every tick.

    Notes
    -----
    Tick ``k`` is ``t0 + k dt`` with ``t0`` given to :meth:`reset`. Before the layer starts the
    robot is at rest: commands of negative ticks are zero and the state of a negative tick is the
    start state, as the loop's own buffers have it.
    """

    def __init__(self, latency: LoopLatency, n_joints: int, base_rate_hz: float | None = None,
                 compiled: bool = False) -> None:
        self.latency = latency
        self.nu = 3 + int(n_joints)
        self.base_rate_hz = base_rate_hz
        # The ring of the sent commands, tick % HISTORY_TICKS: lists of floats, or with ``compiled``
        # one array the kernels of armstone.control.delay_kernels read and write (the Python paths
        # read its rows as they would the lists, to the same doubles).
        self.compiled = bool(compiled)
        self._kernels = None
        if not self.compiled:
            self._rows = [[0.0] * self.nu for _ in range(HISTORY_TICKS)]
        else:
            import armstone.control.delay_kernels as kernels

            kernels.warm_up()  # compile or load now, not in the loop
            self._kernels = kernels
            self._rows = np.zeros((HISTORY_TICKS, self.nu))
            self._lat = np.array([latency.arm_measurement, latency.base_measurement, latency.arm_actuation,
                                  latency.base_actuation], dtype=np.int64)
            self._rate = float(base_rate_hz) if base_rate_hz is not None else 0.0
        self.t0 = 0.0
        self.sent = 0  # commands recorded: ticks 0 .. sent - 1
        self.compute_ticks = latency.compute
        self.active: DelayCompensatedPolicy | None = None  # the policy that sent the last command
        self._held: dict[int, int] = {}  # held_since of each tick asked (fixed for a layer's clock)

    def _slot(self, j: int) -> int:
        # The base controller's sampling period holding tick j (armstone.sim.timeline.rate_ticks's rule).
        return math.floor((j * self.latency.dt_s + self.t0) * self.base_rate_hz + 1e-9)

    def held_since(self, j: int) -> int:
        """The tick at or before ``j`` on which the base controller last sampled its command."""
        if self.base_rate_hz is None or j <= 0:
            return j
        held = self._held.get(j)
        if held is None:
            held, slot = j, self._slot(j)
            while held > 0 and self._slot(held - 1) == slot:
                held -= 1
            self._held[j] = held
        return held

    # ------------------------------------------------------------------ clock and history
    def reset(self, t0_s: float) -> None:
        """Start a layer at ``t0_s``: nothing sent yet."""
        self.t0 = float(t0_s)
        self._held.clear()
        self.sent = 0
        self.compute_ticks = self.latency.compute
        self.active = None

    def tick(self, t_s: float) -> int:
        """Tick index of time ``t_s``."""
        return int(round((float(t_s) - self.t0) / self.latency.dt_s))

    def time(self, k: int) -> float:
        """Time of tick ``k``, s."""
        return self.t0 + k * self.latency.dt_s

    def record(self, k: int, u: np.ndarray) -> None:
        """The command sent at tick ``k``; ticks are recorded in order (a skipped tick sends zero)."""
        if k < self.sent:
            raise ValueError(f"tick {k} was already recorded (next is {self.sent})")
        while self.sent < k:
            self._store(self.sent, np.zeros(self.nu))
        self._store(k, np.asarray(u, dtype=np.float64))

    def _store(self, k: int, u: np.ndarray) -> None:
        i = k % HISTORY_TICKS
        self._rows[i] = u if self.compiled else u.tolist()
        self.sent = k + 1

    def _command(self, i: int, plan: Callable[[int], np.ndarray] | None) -> list[float]:
        """Command of tick ``i``: sent, planned (not sent yet), or zero (before the layer)."""
        if i < 0:
            return [0.0] * self.nu
        if i < self.sent:
            if self.sent - i > HISTORY_TICKS:
                raise ValueError(f"tick {i} is older than the history ({HISTORY_TICKS} ticks)")
            return self._rows[i % HISTORY_TICKS]
        if plan is None:
            return [0.0] * self.nu
        u = plan(i)
        return u if isinstance(u, list) else np.asarray(u, dtype=np.float64).tolist()

    def _compiled_plan(self, policy: DelayCompensatedPolicy | None) -> tuple | None:
        """The kernels' arguments of ``policy``'s plan (its solved arrays; ``()`` for no policy, whose
        plan is zero), or None when the compiled path cannot take it (no kernels here, or a policy
        without the compiled evaluation)."""
        if not self.compiled:
            return None
        if policy is None:
            return ()
        inner = policy.inner
        return (inner.t_nodes_s, inner.x_nom, inner.u_ff, inner.K, inner.u_lower, inner.u_upper) \
            if getattr(inner, "_kernel", None) is not None else None

    def predict_from(self, k_now: int, x_meas: np.ndarray, k_target: int,
                     policy: DelayCompensatedPolicy | None) -> np.ndarray:
        """:meth:`predict` with ``policy``'s plan (none: zero), through the compiled kernel when
        the predictor has it, bit for bit the same."""
        args = self._compiled_plan(policy)
        if args is None:
            return self.predict(k_now, x_meas, k_target, policy.plan if policy is not None else None)
        x = np.ascontiguousarray(x_meas, dtype=np.float64)
        t_nodes, u_ff = (args[0], args[2]) if args else (np.zeros(2), np.zeros((1, self.nu)))
        return self._kernels.predict_many(self._rows, self.sent, k_now, x, np.array([k_target], dtype=np.int64),
                                          self._lat, self.latency.dt_s, self.t0, self._rate, bool(args), t_nodes,
                                          u_ff)[0]

    # ------------------------------------------------------------------ prediction
    def predict(self, k_now: int, x_meas: np.ndarray, k_target: int,
                plan: Callable[[int], np.ndarray] | None = None) -> np.ndarray:
        """The state at tick ``k_target`` from what the controller reads at tick ``k_now``.

        Parameters
        ----------
        k_now : int
            Tick of the reading; commands of ticks before it have been sent.
        x_meas : ndarray, shape (3 + n,)
            Base pose measured at ``k_now - base_measurement`` and joints at ``k_now - arm_measurement``
            (each at tick 0 at the earliest).
        k_target : int
            Tick whose state is wanted (the state at its start), ``>= k_now``.
        plan : callable, optional
            ``plan(i) -> u (3 + n,)``, the command that will be sent at tick ``i >= k_now``; zero if None.

        Returns
        -------
        ndarray, shape (3 + n,)
        """
        return self.predict_many(k_now, x_meas, (k_target,), plan)[0]

    def predict_many(self, k_now: int, x_meas: np.ndarray, k_targets: Sequence[int],
                     plan: Callable[[int], np.ndarray] | None = None) -> list[np.ndarray]:
        """:meth:`predict` at several target ticks from one reading, bit for bit the same: the
        base's tick-by-tick motion is integrated once, up to the last target."""
        lat = self.latency
        dt = lat.dt_s
        x0 = np.asarray(x_meas, dtype=np.float64).tolist()
        rows = self._rows
        out = []
        # On plain floats, the arithmetic of the array version in its order: the arm's sum over the
        # sent commands row by row (numpy's sum along axis 0), then dt times it added to the joints.
        for k_target in k_targets:
            q = x0[3:]
            # The arm: each joint integrates the speed its interface holds, one tick at a time.
            j0 = max(k_now - lat.arm_measurement, 0)
            first = j0 - lat.arm_actuation
            last = k_target - lat.arm_actuation  # commands first .. last - 1 act on ticks j0 .. k_target - 1
            if last > first:
                lo = max(first, 0)
                hi = min(last, self.sent, k_now)
                if hi > lo:
                    if self.sent - lo > HISTORY_TICKS:
                        raise ValueError(f"tick {lo} is older than the history ({HISTORY_TICKS} ticks)")
                    acc = rows[lo % HISTORY_TICKS][3:]
                    for i in range(lo + 1, hi):
                        acc = [a + b for a, b in zip(acc, rows[i % HISTORY_TICKS][3:])]
                    q = [v + dt * a for v, a in zip(q, acc)]
                for i in range(max(hi, lo), last):
                    q = [v + dt * c for v, c in zip(q, self._command(i, plan)[3:])]
            out.append(x0[:3] + q)
        # The base: the exact SE(2) motion of the twist its controller holds during each tick.
        bx, by, th = out[0][0], out[0][1], out[0][2]
        j = max(k_now - lat.base_measurement, 0)
        held_known, n_act, sent = self._held, lat.base_actuation, self.sent
        sin, cos = math.sin, math.cos
        for x, k_target in sorted(zip(out, k_targets), key=lambda pair: pair[1]):
            while j < k_target:
                # held_since and _command inline on their common cases: a tick seen before, a command sent
                held = held_known.get(j) if j > 0 and self.base_rate_hz is not None else j
                i = (held if held is not None else self.held_since(j)) - n_act
                u = rows[i % HISTORY_TICKS] if 0 <= i < sent and sent - i <= HISTORY_TICKS else self._command(i, plan)
                # armstone.control.dynamics.integrate for the base of one state, on floats
                vx, vy, w = u[0], u[1], u[2]
                a = 0.5 * w * dt
                sa = 1.0 - a * a / 6.0 if abs(a) < 1e-4 else sin(a) / a
                c, si = cos(th + a), sin(th + a)
                kk = dt * sa
                bx, by, th = bx + kk * (c * vx - si * vy), by + kk * (si * vx + c * vy), th + w * dt
                j += 1
            x[0], x[1], x[2] = bx, by, th
        return [np.array(x) for x in out]


class DelayCompensatedPolicy:
    """A solved policy evaluated where its output acts, on the predicted state.

    Parameters
    ----------
    inner : armstone.control.policy.Policy
        Solved from the predicted state at its first node.
    predictor : DelayPredictor
        Shared by every policy of the layer; :meth:`evaluate` records each command in it.
    """

    def __init__(self, inner, predictor: DelayPredictor) -> None:
        self.inner = inner
        self.predictor = predictor
        self.stats = inner.stats
        self._plans: dict[int, list[float]] = {}  # plan(i), asked for again on every tick it is ahead
        self._compiled: tuple | bool | None = None  # the kernel's arguments (False: the Python path), on first use

    def plan(self, i: int) -> list[float]:
        """The command this policy will send at tick ``i``: its feed-forward where each part acts
        (a list of floats; the same list each time it is asked: do not change it)."""
        u = self._plans.get(i)
        if u is None:
            p, lat = self.predictor, self.predictor.latency
            v = self.inner.feedforward(p.time(i + lat.base_actuation))
            if lat.arm_actuation != lat.base_actuation:
                v[3:] = self.inner.feedforward(p.time(i + lat.arm_actuation))[3:]
            u = self._plans[i] = v.tolist()
        return u

    def evaluate(self, t_s: float, x_meas: np.ndarray) -> np.ndarray:
        """The command to send at ``t_s`` given the reading ``x_meas``; recorded as sent."""
        p, lat = self.predictor, self.predictor.latency
        k = p.tick(t_s)
        if self._compiled is None:
            self._compiled = p._compiled_plan(self) or False
        if self._compiled and k >= p.sent and np.shape(x_meas) == (p.nu,):
            x = np.ascontiguousarray(x_meas, dtype=np.float64)
            u, sent = p._kernels.delayed_command(p._rows, p.sent, k, x, p._lat, lat.dt_s, p.t0, p._rate,
                                                 *self._compiled)
            if sent >= 0:  # else a predicted state is not finite: the reference path below says so
                p.sent = sent
                p.active = self
                return u
        kb = k + lat.base_actuation
        if lat.arm_actuation == lat.base_actuation:
            u = self.inner.evaluate(p.time(kb), p.predict(k, x_meas, kb, self.plan))
        else:
            ka = k + lat.arm_actuation
            xb, xa = p.predict_many(k, x_meas, (kb, ka), self.plan)
            u = self.inner.evaluate(p.time(kb), xb)
            u[3:] = self.inner.evaluate(p.time(ka), xa)[3:]
        p.record(k, u)
        p.active = self
        return u
