"""The closed loop of one layer: localisation -> controller -> plant, with the robot's delays.

Each tick (100 Hz) the controller's policy is evaluated on what the controller *reads*: the base
estimate and the joint readings, each as old as its measurement delay. On the MPC's ticks (30 Hz,
on the tick at or after each multiple of 1/30 s) a new solve is made first; its policy is in force
a compute delay later (fixed, or the solve's own wall time), and no new solve starts while one is
pending (the MPC's thread is busy). The first solve of a layer acts at once: the robot waits at
rest for it before the print starts. Each command reaches its subsystem an actuation delay after
it was sent: the arm's interface takes the latest command that has arrived at each tick, the base
controller at its own rate (50 Hz, :class:`~armstone.sim.base_drive.HolonomicBase`). Delays count
in whole ticks, rounded up (:class:`armstone.control.delay.LoopLatency`). With every delay zero
the loop is the undelayed one, bit for bit.

The trace records the truth at the start of each tick with the command *sent* during it. A
controller with a ``planned_nozzle_speed(policy, t)`` (the MPC adapter, when asked) also has the
nozzle speed the policy in force plans ahead recorded each tick (``nozzle_speed_plan``: what the
extruder's flow is commanded from, :mod:`armstone.sim.extrusion`).

The loop stops with :class:`~armstone.sim.errors.SimulationDiverged`, carrying the trace so far,
when the input or the state is not finite, the controller raises, or the true end-effector error
exceeds ``max_ee_error_m`` (the reference left the arm's reach, or the controller lost it).
The solve times recorded are wall times on the machine running the simulation; the trace's
``meta["cpu_time_s"]`` is the CPU time the loop's thread used (what survives a loaded machine).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from typing import Any, Protocol

import numpy as np

from armstone.control.latency import LoopLatency, ticks_of
from armstone.errors import ArmstoneError
from armstone.sim.errors import SimulationDiverged
from armstone.sim.plant import Plant
from armstone.sim.timeline import LayerTimeline, rate_ticks
from armstone.sim.trace import SimTrace


class Policy(Protocol):
    """A control law valid around the time it was solved for."""

    def evaluate(self, t: float, x: np.ndarray) -> np.ndarray:
        """Input ``u`` (3 + n,) to send at time ``t`` given the reading ``x`` (3 + n,)."""


class ClosedLoopController(Protocol):
    """What the loop drives: the MPC behind an adapter, or a simpler controller in tests.

    ``barrier_names`` names the entries of ``last_barrier()``.
    """

    barrier_names: Sequence[str]

    def reset(self, t: float, x: np.ndarray) -> None:
        """Start a layer at ``t`` from state ``x = (x, y, yaw, q_1 .. q_n)``."""

    def update(self, t: float, x: np.ndarray) -> Policy:
        """Solve at ``t`` from the reading ``x``; return the new policy."""

    def last_iterations(self) -> int:
        """Solver iterations of the last update."""

    def last_barrier(self) -> np.ndarray:
        """Barrier values of the last update, shape (len(barrier_names),)."""


def mpc_ticks(t_s: np.ndarray, rate_hz: float) -> np.ndarray:
    """Ticks on which the MPC solves: the first tick at or after each multiple of ``1 / rate_hz``."""
    return rate_ticks(t_s, rate_hz)


class _Record:
    """The layer's arrays, filled tick by tick, and the trace they make."""

    def __init__(self, layer: int, timeline: LayerTimeline, n_joints: int, barrier_names: Sequence[str],
                 update: np.ndarray, meta: dict[str, Any]) -> None:
        n = len(timeline.t_s)
        self.layer, self.tl, self.update = layer, timeline, update
        self.barrier_names = list(barrier_names)
        self.base_true = np.empty((n, 3))
        self.base_est = np.empty((n, 3))
        self.base_vel = np.zeros((n, 3))
        self.q = np.empty((n, n_joints))
        self.u = np.empty((n, 3 + n_joints))
        self.ee = np.empty((n, 7))
        self.barrier = np.full((n, len(self.barrier_names)), np.nan)
        self.solve_time = np.full(n, np.nan)
        self.iterations = np.zeros(n, dtype=np.int64)
        self.solved = np.zeros(n, dtype=bool)
        self.speed_plan = np.full((n, 2), np.nan)
        self.limit_hits = 0
        self.waits: list[int] = []  # compute delay of each solve after the first, ticks
        self.meta = meta
        self.wall0 = time.perf_counter()
        # CPU time of this thread: the loop runs on one thread (pybullet DIRECT and the MPC's
        # kernels start none), so it is the layer's own, whatever else the machine runs.
        self.cpu0 = time.thread_time()

    def record_truth(self, k: int, state, est: np.ndarray) -> None:
        """The truth at the start of tick ``k`` and the base estimate the localisation gave."""
        self.base_true[k] = state.base_xyyaw
        self.base_est[k] = est
        self.q[k] = state.q
        self.ee[k] = state.ee

    def trace(self, upto: int, status: str, message: str = "") -> SimTrace:
        # Barrier values are written on solve ticks; each tick shows its last solve's.
        last = np.maximum.accumulate(np.where(self.solved[:upto], np.arange(upto), 0))
        if upto:
            self.barrier[:upto] = self.barrier[last]
        m = {**self.meta, "status": status, "message": message, "wall_time_s": time.perf_counter() - self.wall0,
             "cpu_time_s": time.thread_time() - self.cpu0, "joint_limit_hits": self.limit_hits}
        if self.waits and self.meta["delay_ticks"]["compute"] == "measured":
            m["compute_ticks_median"] = float(np.median(self.waits))
        sl, tl = slice(0, upto), self.tl
        return SimTrace(
            layer=self.layer, t_s=tl.t_s[sl], s_m=tl.s_m[sl], base_true=self.base_true[sl], base_est=self.base_est[sl],
            base_ref=tl.base_ref[sl], region_r_minus=tl.region_r_minus[sl], region_r_plus=tl.region_r_plus[sl],
            base_vel_true=self.base_vel[sl], q=self.q[sl], u_cmd=self.u[sl], ee_ref=tl.ee_ref[sl],
            ee_true=self.ee[sl], extruding=tl.extruding[sl], barrier=self.barrier[sl],
            barrier_names=self.barrier_names, mpc_update=self.solved[sl], solve_time_s=self.solve_time[sl],
            iterations=self.iterations[sl], nozzle_speed_plan=self.speed_plan[sl], meta=m,
        )


def _solve(controller: ClosedLoopController, rec: _Record, k: int, t: float, x: np.ndarray,
           diverged: Callable[[int, str, int], SimulationDiverged]) -> Policy:
    """One controller update at tick ``k``, timed and recorded."""
    w0 = time.perf_counter()
    try:
        policy = controller.update(t, x)
    except ArmstoneError as exc:
        raise diverged(k, f"the controller failed: {exc}", k) from exc
    except (FloatingPointError, ArithmeticError, np.linalg.LinAlgError) as exc:
        raise diverged(k, f"the controller's solve failed: {type(exc).__name__}: {exc}", k) from exc
    rec.solve_time[k] = time.perf_counter() - w0
    rec.iterations[k] = controller.last_iterations()
    rec.barrier[k] = controller.last_barrier()
    rec.solved[k] = True
    return policy


def _tracking_lost(ee: np.ndarray, ref_xyz: list[float], max_err2: float, max_ee_error_m: float) -> str | None:
    x, y, z = ee[:3].tolist()
    dx, dy, dz = x - ref_xyz[0], y - ref_xyz[1], z - ref_xyz[2]
    err2 = dx * dx + dy * dy + dz * dz
    if err2 <= max_err2:
        return None
    if not math.isfinite(err2):
        return f"NaN or infinity in the true nozzle pose {ee.tolist()}"
    return (f"end-effector error {err2 ** 0.5:.3f} m > max_ee_error_m = {max_ee_error_m:.3f} m: the arm cannot "
            "follow the reference (the base left reach, or the controller lost it)")


def run_layer(
    layer: int,
    plant: Plant,
    localisation: Any,
    controller: ClosedLoopController,
    timeline: LayerTimeline,
    base_start: np.ndarray,
    q_start: np.ndarray,
    *,
    mpc_rate_hz: float,
    max_ee_error_m: float,
    latency: LoopLatency | None = None,
    compute_from_solve_time: bool = False,
    meta: dict[str, Any] | None = None,
    on_progress: Callable[[float], None] | None = None,
    progress_every_s: float = 1.0,
    monitor: Callable[[int, float, Any, np.ndarray], str | None] | None = None,
    resume: tuple[Any, np.ndarray] | None = None,
) -> SimTrace:
    """Simulate one layer in closed loop.

    Parameters
    ----------
    layer : int
        Layer index, 0-based (for the trace and the messages).
    plant : Plant
    localisation : object
        ``reset(true_xyyaw) -> est`` and ``update(t, true_xyyaw, odom_vel, dt) -> est``
        (:mod:`armstone.sim.localisation`).
    controller : ClosedLoopController
    timeline : LayerTimeline
        References at the tick times; its ``t_s`` is the tick grid (uniform, the plant's ``dt``).
    base_start : ndarray, shape (3,)
        True base pose at the layer start.
    q_start : ndarray, shape (n,)
        Arm joint positions at the layer start.
    mpc_rate_hz : float
        Solves a second (paper: 30 Hz).
    max_ee_error_m : float
        True end-effector error beyond which the loop is stopped as diverged.
    latency : LoopLatency, optional
        The robot's delays, in the plant's ticks; none when omitted.
    compute_from_solve_time : bool
        The compute delay of each solve is its own measured wall time (rounded up to a tick)
        instead of ``latency.compute``; the trace then depends on the machine.
    meta : dict, optional
        Copied into the trace's ``meta``.
    on_progress : callable, optional
        Called with the simulated seconds advanced, about every ``progress_every_s``.
    monitor : callable, optional
        ``monitor(k, t, state, est) -> reason or None`` each tick, after the command is computed; a
        reason ends the loop there with status ``"stopped"`` (a fault detected,
        :mod:`armstone.sim.fault_detect`), tick ``k`` the trace's last sample.
    resume : (PlantState, ndarray), optional
        Continue from the plant's current state and this base estimate instead of resetting the
        plant and the localisation to ``base_start``, ``q_start`` (a segment after a recovery).

    Returns
    -------
    SimTrace

    Raises
    ------
    SimulationDiverged
        With the partial trace attached.
    """
    t_grid = timeline.t_s
    n = len(t_grid)
    dt = plant.dt
    lat = latency or LoopLatency(dt)
    if abs(lat.dt_s - dt) > 1e-12:
        raise ValueError(f"latency.dt_s = {lat.dt_s} s differs from the plant's tick {dt} s")
    nq = int(np.asarray(q_start).shape[0])
    update = mpc_ticks(t_grid, mpc_rate_hz)
    rec = _Record(layer, timeline, nq, controller.barrier_names, update,
                  _loop_meta(meta, dt, mpc_rate_hz, lat, compute_from_solve_time))
    ee_ref_xyz = timeline.ee_ref[:, :3]
    max_err2 = max_ee_error_m * max_ee_error_m

    def diverged(k: int, what: str, upto: int) -> SimulationDiverged:
        return SimulationDiverged(layer, float(t_grid[k]), what, rec.trace(upto, "diverged", what))

    if resume is None:
        state = plant.reset(float(t_grid[0]), base_start, q_start)
        est = localisation.reset(state.base_xyyaw)
    else:
        state, est = resume
    controller.reset(float(t_grid[0]), np.concatenate([est, state.q]))
    schedule = _PolicySchedule(controller, rec, update, lat.compute, dt, compute_from_solve_time, diverged)
    sensing = _Sensing(rec, lat.base_measurement, lat.arm_measurement)
    actuation = _Actuation(rec, lat.base_actuation, lat.arm_actuation)
    progress = _Progress(on_progress, progress_every_s)
    planned_speed = getattr(controller, "planned_nozzle_speed", None)
    times = t_grid.tolist()
    ref_rows = ee_ref_xyz.tolist()
    isfinite = math.isfinite
    for k in range(n):
        t = times[k]
        rec.record_truth(k, state, est)
        x_read = sensing.read(k)
        # Finite or not, on floats (a NaN or an infinity anywhere makes the sum one).
        if not isfinite(sum(x_read.tolist())):
            raise diverged(k, f"NaN or infinity in the state estimate x = {np.round(x_read, 4).tolist()}", k + 1)
        policy = schedule.in_force(k, t, x_read)
        if planned_speed is not None:
            rec.speed_plan[k] = planned_speed(policy, t)
        try:
            u = np.asarray(policy.evaluate(t, x_read), dtype=np.float64)
        except ArmstoneError as exc:
            raise diverged(k, f"the controller's policy failed: {exc}", k) from exc
        rec.u[k] = u
        if not isfinite(sum(u.tolist())):
            raise diverged(k, f"NaN or infinity in the commanded input u = {np.round(u, 4).tolist()}", k + 1)
        lost = _tracking_lost(state.ee, ref_rows[k], max_err2, max_ee_error_m)
        if lost is not None:
            raise diverged(k, lost, k + 1)
        if monitor is not None:
            why = monitor(k, t, state, est)
            if why is not None:
                progress.finish(t)
                return rec.trace(k + 1, "stopped", why)
        if k == n - 1:
            break
        state = plant.step(actuation.held(k, u))
        rec.limit_hits += state.limit_hit
        rec.base_vel[k] = state.base_vel
        est = localisation.update(t + dt, state.base_xyyaw, state.odom_vel, dt)
        progress.advanced_to(t + dt)
    progress.finish(float(t_grid[-1]))
    return rec.trace(n, "complete")


def _loop_meta(meta: dict[str, Any] | None, dt: float, mpc_rate_hz: float, lat: LoopLatency,
               compute_from_solve_time: bool) -> dict[str, Any]:
    """The trace's ``meta``: the caller's, the tick, the MPC's rate and the delays in ticks."""
    return {**(meta or {}), "dt_s": dt, "mpc_rate_hz": mpc_rate_hz,
            "delay_ticks": {"arm_measurement": lat.arm_measurement, "base_measurement": lat.base_measurement,
                            "compute": "measured" if compute_from_solve_time else lat.compute,
                            "arm_actuation": lat.arm_actuation, "base_actuation": lat.base_actuation}}


class _Sensing:
    """What the controller reads at a tick: the base estimate and the joints, each as old as its
    measurement delay (``n_base``, ``n_arm`` ticks), in one array made once."""

    def __init__(self, rec: _Record, n_base: int, n_arm: int) -> None:
        self.rec, self.n_base, self.n_arm = rec, n_base, n_arm
        self.x = np.empty(3 + rec.q.shape[1])

    def read(self, k: int) -> np.ndarray:
        self.x[:3] = self.rec.base_est[max(k - self.n_base, 0)]
        self.x[3:] = self.rec.q[max(k - self.n_arm, 0)]
        return self.x


class _PolicySchedule:
    """The policy in force and the one solved but not yet in force (a compute delay behind).

    The first solve acts at once; afterwards a solve starts on an MPC tick when none is pending,
    and comes into force ``compute`` ticks later (or its own wall time, rounded up to a tick).
    """

    def __init__(self, controller: ClosedLoopController, rec: _Record, update: np.ndarray, compute: int, dt: float,
                 from_solve_time: bool, diverged: Callable[[int, str, int], SimulationDiverged]) -> None:
        self.controller, self.rec, self.update, self.compute, self.dt = controller, rec, update, compute, dt
        self.from_solve_time, self.diverged = from_solve_time, diverged
        self.policy: Policy | None = None
        self.pending: tuple[int, Policy] | None = None  # (tick it comes into force, policy)

    def in_force(self, k: int, t: float, x_read: np.ndarray) -> Policy:
        rec = self.rec
        if self.policy is None:
            self.policy = _solve(self.controller, rec, k, t, x_read.copy(), self.diverged)
        elif self.update[k] and self.pending is None:
            new = _solve(self.controller, rec, k, t, x_read.copy(), self.diverged)  # a controller may keep its x
            wait = ticks_of(float(rec.solve_time[k]), self.dt) if self.from_solve_time else self.compute
            self.pending = (k + wait, new)
            rec.waits.append(wait)
        if self.pending is not None and k >= self.pending[0]:
            self.policy, self.pending = self.pending[1], None
        return self.policy


class _Actuation:
    """What each subsystem holds at a tick: the latest command that has reached it, ``n_base`` and
    ``n_arm`` ticks after it was sent (rest before the first arrives)."""

    def __init__(self, rec: _Record, n_base: int, n_arm: int) -> None:
        self.rec, self.n_base, self.n_arm = rec, n_base, n_arm
        self.u_zero = np.zeros(rec.u.shape[1])
        self.u_held = np.empty(rec.u.shape[1])

    def held(self, k: int, u: np.ndarray) -> np.ndarray:
        nb, na = self.n_base, self.n_arm
        if nb == 0 and na == 0:
            return u
        u_act = self.u_held
        u_act[:3] = (self.rec.u[k - nb] if k >= nb else self.u_zero)[:3]
        u_act[3:] = (self.rec.u[k - na] if k >= na else self.u_zero)[3:]
        return u_act


class _Progress:
    """Calls ``on_progress`` with the simulated seconds advanced, about every ``every_s``."""

    def __init__(self, on_progress: Callable[[float], None] | None, every_s: float) -> None:
        self.on_progress, self.every_s = on_progress, every_s
        self.next_s, self.done_s = every_s, 0.0

    def advanced_to(self, t: float) -> None:
        if self.on_progress is not None and t >= self.next_s:
            self.on_progress(t - self.done_s)
            self.done_s = t
            self.next_s += self.every_s

    def finish(self, t_end: float) -> None:
        if self.on_progress is not None and t_end > self.done_s:
            self.on_progress(t_end - self.done_s)
