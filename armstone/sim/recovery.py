"""A layer with faults: detect, stop extruding, hold, re-plan the rest from where the robot is, resume.

:func:`run_faulted_layer` runs the closed loop in segments (:func:`armstone.sim.loop.run_layer`,
the plant, localisation and controller wrapped by :mod:`armstone.sim.faults`):

1. *print* until the detector (:class:`~armstone.sim.fault_detect.FaultDetector`) stops it or a
   solve fails: from that tick nothing is extruded;
2. *hold*: every command zero until the fault has cleared (the runtime is told: the e-stop is
   released, poses arrive again, the drive answers; in the simulation, the event's end) and
   ``settle_s`` more; nothing is tracked, so the trace's references there are the true nozzle
   and the base estimate themselves;
3. *re-plan* the rest of the layer from the robot's estimated pose with the plan's own machinery
   (``replanner``, :func:`armstone.plan.replan.replan_rest`): the last well-printed ``s`` (the
   last extruded sample whose nozzle error was within the detector's bound) less ``overlap_m``
   is where printing resumes; the robot stands ``replan_wait_s`` meanwhile (simulated time: the
   files do not depend on the machine's speed; the wall time is recorded beside them);
4. *blend and resume*: a fresh MPC follows a reference that starts where the robot is: the
   nozzle lifts ``lift_m``, moves over the resume point and lowers onto it, while the base goes to
   the re-planned path's first pose (its actual pose when that is valid), extrusion off; then the
   rest of the layer at the print speed, extruding from the resume point on.

The segments are one trace. Its ``meta`` gains ``faults`` (each event, onset resolved) and
``recoveries`` (where, why, when it was detected, the seam); the re-plans' wall times go to the
timings file (``replan_time_s``). Without recovery (``recovery.enabled: false``) the layer ends
at the first stop with status ``"stopped"``.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from armstone.errors import ArmstoneError
from armstone.sim.errors import SimulationDiverged
from armstone.sim.fault_detect import FaultDetector
from armstone.sim.fault_settings import DetectionSettings, FaultEvent, RecoverySettings
from armstone.sim.faults import FaultyController, FaultyLocalisation, FaultyPlant, LayerFaults
from armstone.sim.loop import run_layer
from armstone.sim.session import LayerReference, simulate_print_layer
from armstone.sim.timeline import LayerTimeline, tick_times
from armstone.sim.trace import SimTrace


@dataclass(frozen=True)
class FaultRun:
    """The faults of a run, how they are detected and how a layer recovers (plain: it pickles)."""

    events: tuple[FaultEvent, ...]
    detection: DetectionSettings
    recovery: RecoverySettings


class _HoldPolicy:
    def __init__(self, n: int) -> None:
        self.u = np.zeros(n)

    def evaluate(self, t: float, x: np.ndarray) -> np.ndarray:
        return self.u


class HoldController:
    """Every command zero (the robot holds still while a fault clears and the rest is re-planned)."""

    def __init__(self, barrier_names, n_joints: int) -> None:
        self.barrier_names = list(barrier_names)
        self.policy = _HoldPolicy(3 + n_joints)

    def reset(self, t: float, x: np.ndarray) -> None:
        pass

    def update(self, t: float, x: np.ndarray):
        return self.policy

    def last_iterations(self) -> int:
        return 0

    def last_barrier(self) -> np.ndarray:
        return np.full(len(self.barrier_names), np.nan)


def _hold_timeline(t0: float, t1: float, dt: float, ee: np.ndarray, base: np.ndarray, s: float) -> LayerTimeline:
    t = tick_times(max(t1 - t0, dt), dt) + t0
    n = len(t)
    inf = np.full((n, 3), np.inf)
    return LayerTimeline(t, np.full(n, s), np.tile(ee, (n, 1)), np.zeros(n, bool), np.tile(base, (n, 1)), inf, inf.copy())


def _concat(parts: list[SimTrace], meta: dict[str, Any]) -> SimTrace:
    names = [f for f in SimTrace.field_names() if f not in ("layer", "barrier_names", "meta")]
    arrays = {f: np.concatenate([getattr(p, f) for p in parts], axis=0) for f in names}
    return SimTrace(layer=parts[0].layer, barrier_names=parts[0].barrier_names, meta=meta, **arrays)


def _cut(trace: SimTrace, n: int) -> SimTrace:
    names = [f for f in SimTrace.field_names() if f not in ("layer", "barrier_names", "meta")]
    return SimTrace(layer=trace.layer, barrier_names=trace.barrier_names, meta=trace.meta,
                    **{f: getattr(trace, f)[:n] for f in names})


def last_good_s(parts: list[SimTrace], ee_error_m: float) -> tuple[float, float]:
    """``(s_good, s_printed)``: the ``s`` of the last extruded sample whose nozzle error was within
    ``ee_error_m``, and the furthest ``s`` extruded at all (the layer's start when nothing was)."""
    s_good = s_printed = float(parts[0].s_m[0]) if len(parts[0]) else 0.0
    for p in parts:
        on = p.extruding
        if not on.any():
            continue
        s_printed = max(s_printed, float(p.s_m[on].max()))
        ok = on & (p.ee_error_m() <= ee_error_m)
        if ok.any():
            s_good = max(s_good, float(p.s_m[ok].max()))
    return s_good, s_printed


def resume_reference(ref: LayerReference, rest, t0: float, ee_xyz: np.ndarray, ee_quat: np.ndarray,
                     base_xyyaw: np.ndarray, s_from: float, rec: RecoverySettings) -> tuple[LayerReference, float]:
    """The reference of the resumed part, on the loop's clock from ``t0``: stand ``replan_wait_s``,
    blend from the robot's nozzle and base onto the re-planned path at ``s_from`` (extrusion off),
    then the rest of the layer; and the time printing resumes, s.

    ``rest`` is :class:`armstone.plan.replan.Replanned` (its reference on the task layer's clock).
    """
    s_task, t_task = ref.s_m, ref.t_s
    p_from = np.array([np.interp(s_from, s_task, ref.xyz_m[:, j]) for j in range(3)])
    q_from = ref.quat_wxyz[min(int(np.searchsorted(s_task, s_from)), len(s_task) - 1)]
    up = np.array([0.0, 0.0, rec.lift_m])
    pts = np.array([ee_xyz, ee_xyz + up, p_from + up, p_from])
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    t_blend = max(rec.blend_min_s, float(seg.sum()) / rec.blend_speed_mps)
    frac = np.concatenate([[0.0], np.cumsum(seg)]) / max(float(seg.sum()), 1e-12)
    t_move = t0 + rec.replan_wait_s
    t_print = t_move + t_blend
    keep = s_task > s_from + 1e-9
    t_rest0 = float(np.interp(s_from, s_task, t_task))
    pre_t = np.concatenate([[t0], t_move + frac * t_blend])
    pre_t[-1] = t_print
    pre_t = np.maximum.accumulate(pre_t)
    pre_xyz = np.vstack([ee_xyz, pts])
    t_s = np.concatenate([pre_t, t_print + (t_task[keep] - t_rest0)])
    # the blend's knots may coincide (no lift, nozzle on the resume point): drop repeated times
    uniq = np.concatenate([[True], np.diff(t_s) > 1e-9])
    xyz = np.vstack([pre_xyz, ref.xyz_m[keep]])[uniq]
    quat = np.vstack([np.tile(ee_quat, (1, 1)), np.tile(q_from, (len(pts), 1)), ref.quat_wxyz[keep]])[uniq]
    s_m = np.concatenate([np.full(len(pre_t), s_from), s_task[keep]])[uniq]
    extr = np.concatenate([np.zeros(len(pre_t), bool), ref.extruding[keep]])
    extr[len(pre_t) - 1] = bool(ref.extruding[min(int(np.searchsorted(s_task, s_from)), len(s_task) - 1)])
    extr = extr[uniq]
    t_s = t_s[uniq]
    b = rest.reference
    start = b.xyyaw[0]
    base_t = np.concatenate([[t0, t_move, t_print], t_print + (b.t_s[1:] - b.t_s[0])])
    base_xyyaw = np.vstack([base_xyyaw, base_xyyaw, start, b.xyyaw[1:]])
    reg = rest.regions
    r_lo = np.vstack([reg.r_minus[:1], reg.r_minus[:1], reg.r_minus])
    r_hi = np.vstack([reg.r_plus[:1], reg.r_plus[:1], reg.r_plus])
    return LayerReference(ref.layer, t_s, s_m, xyz, quat, extr, base_t, base_xyyaw, base_t, r_lo, r_hi), t_print


def run_faulted_layer(
    ref: LayerReference,
    model,
    plant,
    localisation,
    make_controller: Callable[[LayerReference], Any],
    faults: LayerFaults,
    fault_run: FaultRun,
    replanner: Callable[[float, float, np.ndarray], Any] | None,
    *,
    mpc_rate_hz: float,
    max_ee_error_m: float,
    region_frame: str = "world",
    meta: dict[str, Any] | None = None,
    on_progress: Callable[[float], None] | None = None,
    **start: Any,
) -> SimTrace:
    """One layer with ``faults``: segments as the module doc says; the trace of all of them.

    ``make_controller(reference)`` gives a fresh controller for a reference; ``replanner(s_from,
    s_printed, pose_xyyaw)`` the re-planned rest (None: no recovery possible). ``start`` is passed
    to :func:`armstone.sim.session.simulate_print_layer` (``q_start``, ``start_ik_seeds``,
    ``start_ik_restarts``, ``start_branch``, ``latency``, ``compute_from_solve_time``, ``start_lift_m``).

    Raises
    ------
    SimulationDiverged
        When a segment diverges other than by a failed solve, with the trace of every segment so far.
    """
    det_s, rec = fault_run.detection, fault_run.recovery
    fplant = FaultyPlant(plant, faults)
    floc = FaultyLocalisation(localisation, faults)
    dt = plant.dt
    latency = start.get("latency")
    compute = start.get("compute_from_solve_time", False)
    tl = ref.timeline(dt)
    parts: list[SimTrace] = []
    recoveries: list[dict[str, Any]] = []
    replan_wall: list[float] = []
    base_meta: dict[str, Any] = {}

    def result(status: str, message: str) -> SimTrace:
        m = {**base_meta, "status": status, "message": message, "faults": faults.as_list(), "recoveries": recoveries,
             "wall_time_s": sum(float(p.meta.get("wall_time_s", 0.0)) for p in parts),
             "cpu_time_s": sum(float(p.meta.get("cpu_time_s", 0.0)) for p in parts),
             "joint_limit_hits": sum(int(p.meta.get("joint_limit_hits", 0)) for p in parts),
             "replan_time_s": float(sum(replan_wall)),
             "replan_time_max_s": float(max(replan_wall, default=0.0))}
        m.pop("compute_ticks_median", None)
        return _concat(parts, m)

    def segment(run):
        """``(trace, stop reason or None)``; a failed solve is a stop, any other divergence raises."""
        try:
            tr = run()
        except SimulationDiverged as exc:
            if exc.trace is None or not isinstance(exc.__cause__, (ArmstoneError, ArithmeticError,
                                                                   np.linalg.LinAlgError)):
                if exc.trace is not None:
                    parts.append(exc.trace)
                    exc.trace = result("diverged", str(exc.what))
                raise
            return exc.trace, f"solver failed: {exc.what}"
        if tr.meta.get("status") == "stopped":
            return _cut(tr, len(tr) - 1), str(tr.meta.get("message", ""))
        return tr, None

    span = float(tl.t_s[-1] - tl.t_s[0])
    shown = [0.0]

    def progress(dt_s: float) -> None:
        # the first segment reports as it goes; the layer's rest is reported when it is done
        shown[0] += dt_s
        on_progress(dt_s)

    det = FaultDetector(det_s, tl, fplant, floc, region_frame)
    trace, why = segment(lambda: simulate_print_layer(
        ref, model, fplant, floc, FaultyController(make_controller(ref), faults), mpc_rate_hz=mpc_rate_hz,
        max_ee_error_m=max_ee_error_m, meta=meta, on_progress=progress if on_progress is not None else None,
        timeline=tl, monitor=det, **start))
    base_meta = {k: v for k, v in trace.meta.items() if k not in ("status", "message")}
    names = trace.barrier_names
    parts.append(trace)
    while why is not None:
        t_stop = float(parts[-1].t_s[-1] + dt) if len(parts[-1]) else float(tl.t_s[0])
        began = [f for f in faults.items if f.t0_s <= t_stop + 1e-9]
        cause = max(began, key=lambda f: f.t0_s) if began else None
        entry: dict[str, Any] = {"t_detect_s": t_stop, "reason": why,
                                 "fault": cause.index if cause is not None else -1,
                                 "kind": cause.kind if cause is not None else "none",
                                 "detected_after_s": t_stop - cause.t0_s if cause is not None else float("nan")}
        recoveries.append(entry)
        if not rec.enabled or replanner is None or len(recoveries) > rec.max_recoveries:
            entry["resumed"] = False
            return result("stopped", f"stopped at t = {t_stop:.2f} s: {why}")
        state = fplant.current_state()
        est = floc.last.copy()
        s_good, s_printed = last_good_s(parts, det_s.ee_error_m)
        hold_end = faults.cleared_at(t_stop) + rec.settle_s
        hold = _hold_timeline(t_stop, hold_end, dt, state.ee, est, s_good)
        held, _ = segment(lambda: run_layer(ref.layer, fplant, floc, HoldController(names, model.n_joints), hold,
                                            est, state.q, mpc_rate_hz=mpc_rate_hz, max_ee_error_m=max_ee_error_m,
                                            latency=latency, meta=meta, resume=(state, est)))
        # nothing is tracked while holding: the trace's references are the nozzle and base as they are
        held.ee_ref[:] = held.ee_true
        held.base_ref[:] = held.base_est
        parts.append(held)
        state, est = fplant.current_state(), floc.last.copy()
        s_from = max(s_good - rec.overlap_m, float(ref.s_m[0]))
        w0 = time.perf_counter()
        try:
            rest = replanner(s_from, s_printed, est)
        except ArmstoneError as exc:
            entry["resumed"] = False
            return result("stopped", f"stopped at t = {t_stop:.2f} s: {why}; the re-plan failed: {exc}")
        replan_wall.append(time.perf_counter() - w0)
        t0 = float(held.t_s[-1] + dt)
        new_ref, t_print = resume_reference(ref, rest, t0, state.ee[:3], state.ee[3:], est, s_from, rec)
        entry.update({"resumed": True, "s_good_m": s_good, "s_printed_m": s_printed, "s_resume_m": s_from,
                      "seam_xyz_m": [float(np.interp(s_from, ref.s_m, ref.xyz_m[:, j])) for j in range(3)],
                      "t_blend_s": t0, "t_resume_s": t_print, "start_moved_m": float(rest.stats.get("start_moved_m", 0.0)),
                      "replan_nodes": float(rest.stats.get("nodes", 0.0))})
        tl = new_ref.timeline(dt)
        det = FaultDetector(det_s, tl, fplant, floc, region_frame)
        ctrl = FaultyController(make_controller(new_ref), faults)
        trace, why = segment(lambda: run_layer(ref.layer, fplant, floc, ctrl, tl, est, state.q, mpc_rate_hz=mpc_rate_hz,
                                               max_ee_error_m=max_ee_error_m, latency=latency,
                                               compute_from_solve_time=compute, meta=meta, monitor=det,
                                               resume=(state, est)))
        parts.append(trace)
    if on_progress is not None and span > shown[0]:
        on_progress(span - shown[0])
    return result("complete", "")
