"""Compiled per-tick path of the delay compensation (numba, ``cache=True``): one call a tick instead
of the predictor's replay, the policy's two evaluations and the planned nozzle speed in Python.

The arithmetic is that of the Python reference, in its order, on the same doubles:
:meth:`armstone.control.delay.DelayPredictor.predict_many` (the arm's sum over the sent commands,
then the base's exact SE(2) motion tick by tick through the base controller's hold),
:meth:`~armstone.control.delay.DelayCompensatedPolicy.plan` (the feed-forward where each part
acts), :meth:`armstone.control.policy.Policy.evaluate` and :class:`armstone.control.planned_speed.
PlannedNozzleSpeed`. ``tests/unit/control/test_delay_kernels.py`` holds both paths equal bit for bit
on random histories, policies and delays (the MPC's ``kernels: numpy`` runs the reference).

numba is imported here only, and this module only when the MPC's ``kernels`` setting is ``"numba"``
(:func:`warm_up` compiles or loads it with the MPC's kernels, outside the loop).
"""

from __future__ import annotations

import math
import time

import numpy as np
from numba import njit

from armstone.control.kernels import arm_chain, policy_evaluate


@njit(cache=True)
def _slot(j, dt, t0, rate):
    return math.floor((j * dt + t0) * rate + 1e-9)


@njit(cache=True)
def _held_since(j, dt, t0, rate):
    """:meth:`DelayPredictor.held_since` (``rate <= 0``: the base samples every tick)."""
    if rate <= 0.0 or j <= 0:
        return j
    slot = _slot(j, dt, t0, rate)
    held = j
    while held > 0 and _slot(held - 1, dt, t0, rate) == slot:
        held -= 1
    return held


@njit(cache=True)
def _feedforward_row(t_nodes, u_ff, t):
    """Index of ``Policy.feedforward(t)``'s interval."""
    k = np.searchsorted(t_nodes, t, side="right") - 1
    return min(max(k, 0), u_ff.shape[0] - 1)


@njit(cache=True)
def _command(i, hist, sent, has_plan, t_nodes, u_ff, dt, t0, arm_act, base_act, out):
    """``DelayPredictor._command(i, plan)`` into ``out``: sent, planned (the policy's feed-forward
    where each part acts) or zero."""
    nu = out.shape[0]
    H = hist.shape[0]
    if i < 0:
        out[:] = 0.0
    elif i < sent:
        if sent - i > H:
            raise ValueError("a tick is older than the delay history")
        out[:] = hist[i % H]
    elif not has_plan:
        out[:] = 0.0
    else:
        kb = _feedforward_row(t_nodes, u_ff, t0 + (i + base_act) * dt)
        out[:] = u_ff[kb]
        if arm_act != base_act:
            ka = _feedforward_row(t_nodes, u_ff, t0 + (i + arm_act) * dt)
            for c in range(3, nu):
                out[c] = u_ff[ka, c]


@njit(cache=True)
def predict_many(hist, sent, k_now, x0, targets, lat, dt, t0, rate, has_plan, t_nodes, u_ff):
    """:meth:`DelayPredictor.predict_many`: the states (len(targets), nx) at ``targets`` (ticks).

    ``lat`` is ``(arm_measurement, base_measurement, arm_actuation, base_actuation)``; ``rate`` the
    base controller's rate (<= 0: every tick); the plan is the policy ``(t_nodes, u_ff)``'s
    feed-forward when ``has_plan``.
    """
    arm_meas, base_meas, arm_act, base_act = lat[0], lat[1], lat[2], lat[3]
    H = hist.shape[0]
    nx = x0.shape[0]
    m = targets.shape[0]
    out = np.empty((m, nx))
    u = np.empty(nx)
    for a in range(m):
        k_target = targets[a]
        for c in range(nx):
            out[a, c] = x0[c]
        j0 = max(k_now - arm_meas, 0)
        first = j0 - arm_act
        last = k_target - arm_act
        if last > first:
            lo = max(first, 0)
            hi = min(last, sent, k_now)
            if hi > lo:
                if sent - lo > H:
                    raise ValueError("a tick is older than the delay history")
                for c in range(3, nx):
                    acc = hist[lo % H, c]
                    for i in range(lo + 1, hi):
                        acc = acc + hist[i % H, c]
                    out[a, c] = out[a, c] + dt * acc
            for i in range(max(hi, lo), last):
                _command(i, hist, sent, has_plan, t_nodes, u_ff, dt, t0, arm_act, base_act, u)
                for c in range(3, nx):
                    out[a, c] = out[a, c] + dt * u[c]
    bx, by, th = x0[0], x0[1], x0[2]
    j = max(k_now - base_meas, 0)
    for a in np.argsort(targets, kind="mergesort"):
        k_target = targets[a]
        while j < k_target:
            i = _held_since(j, dt, t0, rate) - base_act
            _command(i, hist, sent, has_plan, t_nodes, u_ff, dt, t0, arm_act, base_act, u)
            vx, vy, w = u[0], u[1], u[2]
            h = 0.5 * w * dt
            sa = 1.0 - h * h / 6.0 if abs(h) < 1e-4 else math.sin(h) / h
            c, si = math.cos(th + h), math.sin(th + h)
            kk = dt * sa
            bx, by, th = bx + kk * (c * vx - si * vy), by + kk * (si * vx + c * vy), th + w * dt
            j += 1
        out[a, 0], out[a, 1], out[a, 2] = bx, by, th
    return out


@njit(cache=True)
def delayed_command(hist, sent, k, x_meas, lat, dt, t0, rate, t_nodes, x_nom, u_ff, K, u_lower, u_upper):
    """:meth:`DelayCompensatedPolicy.evaluate` at tick ``k``: the command to send, recorded in
    ``hist``. Returns ``(u, sent)``, or ``(u, -1)`` with nothing recorded when a predicted state is
    not finite (the caller then raises through the reference path)."""
    arm_act, base_act = lat[2], lat[3]
    kb = k + base_act
    same = arm_act == base_act
    targets = np.empty(1 if same else 2, dtype=np.int64)
    targets[0] = kb
    if not same:
        targets[1] = k + arm_act
    X = predict_many(hist, sent, k, x_meas, targets, lat, dt, t0, rate, True, t_nodes, u_ff)
    if not np.isfinite(X).all():
        return np.zeros(x_meas.shape[0]), -1
    u = policy_evaluate(t_nodes, x_nom, u_ff, K, u_lower, u_upper, t0 + kb * dt, X[0])
    if not same:
        ua = policy_evaluate(t_nodes, x_nom, u_ff, K, u_lower, u_upper, t0 + targets[1] * dt, X[1])
        for c in range(3, u.shape[0]):
            u[c] = ua[c]
    H = hist.shape[0]
    while sent < k:
        hist[sent % H] = 0.0
        sent += 1
    hist[k % H] = u
    return u, k + 1


@njit(cache=True)
def planned_speeds(t_nodes, x_nom, u_ff, times, m, dt, o, Ro, tip_p, tip_R, b2a_R, b2a_p):
    """:class:`PlannedNozzleSpeed`: the plan's nozzle speed in the x-y plane, (m,), from its nominal
    states at ``times`` (2 m,: the m times a tick before, then the m a tick after). The chain's
    arguments are :class:`armstone.control.kernels.CompiledKinematics`'s (``tip_R`` unused: a
    position needs no tip orientation)."""
    n_t = times.shape[0]
    nx = x_nom.shape[1]
    last = u_ff.shape[0] - 1
    X = np.empty((n_t, nx))
    for a in range(n_t):
        t = times[a]
        k = np.searchsorted(t_nodes, t, side="right") - 1
        k = min(max(k, 0), last)
        tau = min(max(t - t_nodes[k], 0.0), t_nodes[k + 1] - t_nodes[k])
        for c in range(nx):
            X[a, c] = x_nom[k, c] + u_ff[k, c] * tau
        h = 0.5 * u_ff[k, 2] * tau
        s = 1.0 - h * h / 6.0 if abs(h) < 1e-4 else math.sin(h) / h
        phi = x_nom[k, 2] + h
        c_, si = math.cos(phi), math.sin(phi)
        X[a, 0] = x_nom[k, 0] + tau * s * (c_ * u_ff[k, 0] - si * u_ff[k, 1])
        X[a, 1] = x_nom[k, 1] + tau * s * (si * u_ff[k, 0] + c_ * u_ff[k, 1])
    P = np.empty((n_t, 2))
    for a in range(n_t):
        _nozzle_xy(X[a], o, Ro, tip_p, b2a_R, b2a_p, P[a])
    out = np.empty(m)
    for a in range(m):
        dx = P[m + a, 0] - P[a, 0]
        dy = P[m + a, 1] - P[a, 1]
        out[a] = math.sqrt(dx * dx + dy * dy) / dt
    return out


@njit(cache=True)
def _nozzle_xy(x, o, Ro, tip_p, b2a_R, b2a_p, out):
    """The nozzle's world x and y at state ``x`` (base pose, joints): the position rows of
    :func:`armstone.control.kernels.world2nozzle_jacobian`'s ``T``, the same operations in their order."""
    n = o.shape[0]
    R = np.empty((3, 3))
    p = np.empty(3)
    arm_chain(x[3:], o, Ro, R, np.empty((3, 3)), p, np.empty((n, 3)), np.empty((n, 3)))
    pt = np.empty(3)
    for a in range(3):
        pt[a] = p[a] + R[a, 0] * tip_p[0] + R[a, 1] * tip_p[1] + R[a, 2] * tip_p[2]
    cy, sy = math.cos(x[2]), math.sin(x[2])
    w0 = np.empty(3)
    w1 = np.empty(3)
    for b in range(3):
        w0[b] = cy * b2a_R[0, b] - sy * b2a_R[1, b]
        w1[b] = sy * b2a_R[0, b] + cy * b2a_R[1, b]
    out[0] = w0[0] * pt[0] + w0[1] * pt[1] + w0[2] * pt[2] + (cy * b2a_p[0] - sy * b2a_p[1] + x[0])
    out[1] = w1[0] * pt[0] + w1[1] * pt[1] + w1[2] * pt[2] + (sy * b2a_p[0] + cy * b2a_p[1] + x[1])


def warm_up() -> float:
    """Compile (or load from numba's cache) every kernel here; returns the seconds it took."""
    t0 = time.perf_counter()
    nx, N, n = 9, 4, 6
    hist = np.zeros((8, nx))
    t_nodes = np.arange(N + 1) * 0.05
    x_nom, u_ff = np.zeros((N + 1, nx)), np.zeros((N, nx))
    lat = np.array([1, 1, 1, 2], dtype=np.int64)
    predict_many(hist, 0, 0, np.zeros(nx), np.array([1], dtype=np.int64), lat, 0.01, 0.0, 50.0, False, t_nodes, u_ff)
    delayed_command(hist, 0, 0, np.zeros(nx), lat, 0.01, 0.0, 50.0, t_nodes, x_nom, u_ff, np.zeros((N, nx, nx)),
                    -np.ones(nx), np.ones(nx))
    planned_speeds(t_nodes, x_nom, u_ff, np.array([0.0, 0.01]), 1, 0.01, np.zeros((n, 3)),
                   np.broadcast_to(np.eye(3), (n, 3, 3)).copy(), np.zeros(3), np.eye(3), np.eye(3), np.zeros(3))
    return time.perf_counter() - t0


if __name__ == "__main__":  # scripts/setup.sh: compile into numba's cache
    print(f"armstone.control.delay_kernels: compiled or loaded in {warm_up():.2f} s")
