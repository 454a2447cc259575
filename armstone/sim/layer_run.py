"""One layer of a simulated print run, from plain settings to its results.

:func:`simulate_layer` builds the layer's plant, localisation and controller from a
:class:`LayerRunSettings` and runs the closed loop (a divergence is a result: the partial trace
comes back with where and why); :func:`layer_results` measures what it did against the beads laid
before it (the printed volume, the base footprint's contacts with it, the layer's metrics);
:func:`planned_bead` stands for a layer the run does not simulate. The ``simulate`` stage loads the
inputs, calls these and saves what they return.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from armstone.control.latency import LoopLatency
from armstone.control.settings import MPCSettings
from armstone.sim.bead import DepositedBead
from armstone.sim.plant_settings import ArmSag, BreakawayFriction, DriveParams, JitterParams, ServoParams, WheelSlip
from armstone.sim.localisation_settings import LocalisationSettings
from armstone.sim.run_labels import run_meta
from armstone.sim.session import LayerReference
from armstone.sim.trace import SimTrace


@dataclass(frozen=True)
class LayerRunSettings:
    """All a layer's closed loop needs besides the robot and its references (plain: it pickles to a
    worker process or a Ray task).

    Attributes
    ----------
    seed : int
        Seed of the run; a layer's streams are ``(seed, layer)`` (:func:`armstone.sim.build.layer_streams`).
    drive, servo, friction, slip, sag, jitter
        The plant (:func:`armstone.sim.build.build_plant`).
    localisation : LocalisationSettings
        The base pose source (``external``, ``odometry`` or ``slam``) and its settings.
    latency : LoopLatency
        The loop's delays in plant ticks; ``compute_measured``: the compute delay is each solve's wall time.
    mpc : MPCSettings
    mpc_rate_hz : float
        MPC solves a second, Hz.
    max_ee_error_m : float
        A true EE error beyond this stops the layer as diverged, m.
    q_start : list of float or None
        Arm start configuration, rad; None: IK onto the first print point with ``start_ik_seeds``
        seeds and ``start_ik_restarts`` restarts, in IK branch class ``start_branch`` (None: any).
    error_sources : tuple of str
        The plant's error sources that are on (the trace's ``meta`` records them).
    faults : armstone.sim.recovery.FaultRun or None
        Faults to inject, their detection and the recovery (:mod:`armstone.sim.recovery`); None:
        none, the loop as without them, bit for bit.
    replan : ReplanSource or None
        Where a recovery's re-plan reads the task, map and robot (None: no re-plan, a detected
        fault stops the layer).
    planned_speed_ahead_s : float or None
        Record the nozzle speed the MPC's plan in force predicts this far ahead each tick (the
        extruder's dead time; the trace's ``nozzle_speed_plan``); None: not recorded.
    retime : armstone.plan.retime_settings.RetimeSettings or None
        The retiming the layer references were made with (:func:`armstone.sim.retimed.retimed_reference`),
        recorded in the trace's ``meta["retime"]``; None: not retimed, and no entry.
    """

    seed: int
    drive: DriveParams
    servo: ServoParams
    friction: BreakawayFriction
    slip: WheelSlip
    sag: ArmSag
    jitter: JitterParams
    localisation: LocalisationSettings
    latency: LoopLatency
    compute_measured: bool
    mpc: MPCSettings
    mpc_rate_hz: float
    max_ee_error_m: float
    q_start: list[float] | None
    start_ik_seeds: int
    start_ik_restarts: int
    start_branch: str | None
    error_sources: tuple[str, ...]
    faults: Any = None
    replan: ReplanSource | None = None
    planned_speed_ahead_s: float | None = None
    retime: Any = None


@dataclass(frozen=True)
class ReplanSource:
    """The folders a recovery re-plans from (the plan's task, reachability map and robot), isValid's
    definition (the plan's ``validity.json``), Eq. 7's parameters of the layer's regions, the plan's
    seed."""

    task_dir: str
    irm_dir: str
    robot_dir: str
    spec: Any
    regions: Any
    seed: int


def simulate_layer(run: LayerRunSettings, model, ref: LayerReference, on_progress: Callable[[float], Any] | None = None,
                   live=None, start_ns: int = 0) -> tuple[SimTrace, tuple[float, str] | None]:
    """One layer's closed loop: ``(trace, None)``, or ``(partial trace, (t_s, what))`` when it diverged.

    ``live`` (a :class:`armstone.sim.live_view.LiveView`) shows it as it runs, from ``start_ns`` on the
    run's timeline; only an in-process run has one.
    """
    from armstone.sim.errors import SimulationDiverged

    try:
        return _run(run, model, ref, on_progress, live, start_ns), None
    except SimulationDiverged as exc:
        if exc.trace is None:
            raise
        return exc.trace, (float(exc.t_s), str(exc.what))


def _run(run: LayerRunSettings, model, ref: LayerReference, on_progress, live, start_ns: int) -> SimTrace:
    from armstone.sim.build import build_plant, layer_streams
    from armstone.sim.localisation import build_localisation
    from armstone.sim.mpc_adapter import mpc_controller_for_layer
    from armstone.sim.session import simulate_print_layer

    rng_drive, rng_jitter, rng_loc = layer_streams(run.seed, ref.layer)
    plant = build_plant(model, run.drive, run.servo, run.friction, run.slip, run.sag, run.jitter, rng_drive, rng_jitter)
    shown = plant
    if live is not None:
        from armstone.sim.live_view import LivePlant

        live.begin_layer(ref.layer, start_ns, 1.0 / run.servo.rate_hz, ref.xyz_m, ref.base_xyyaw)
        shown = LivePlant(plant, live)
    try:
        loc = build_localisation(run.localisation, rng_loc)
        s = run.mpc
        controller = mpc_controller_for_layer(model, s, ref, s.region_frame, latency=run.latency,
                                              base_rate_hz=run.drive.rate_hz,
                                              compute_from_solve_time=run.compute_measured,
                                              planned_speed_ahead_s=run.planned_speed_ahead_s)
        meta = run_meta(s.mode, run.localisation.kind, run.seed, s.region_frame, list(run.error_sources),
                        s.delay_compensation)
        if run.retime is not None:
            from armstone.sim.retimed import retime_meta

            meta["retime"] = retime_meta(run.retime)
        if run.faults is not None:
            from armstone.sim.faults import LayerFaults

            faults = LayerFaults(run.faults.events, ref.layer, run.seed, float(ref.t_s[0]))
            if faults:
                return _run_faulted(run, model, ref, shown, loc, faults, meta, on_progress)
        return simulate_print_layer(ref, model, shown, loc, controller, mpc_rate_hz=run.mpc_rate_hz,
                                    start_lift_m=start_lift_m(s, ref),
                                    max_ee_error_m=run.max_ee_error_m, q_start=run.q_start, meta=meta,
                                    start_ik_seeds=run.start_ik_seeds, start_ik_restarts=run.start_ik_restarts,
                                    start_branch=run.start_branch, on_progress=on_progress, latency=run.latency,
                                    compute_from_solve_time=run.compute_measured)
    finally:
        plant.close()


def _run_faulted(run: LayerRunSettings, model, ref: LayerReference, plant, loc, faults, meta, on_progress) -> SimTrace:
    """A layer with faults (:func:`armstone.sim.recovery.run_faulted_layer`), re-planning from ``run.replan``."""
    from armstone.sim.mpc_adapter import mpc_controller_for_layer
    from armstone.sim.recovery import run_faulted_layer

    s = run.mpc

    def make_controller(r: LayerReference):
        return mpc_controller_for_layer(model, s, r, s.region_frame, latency=run.latency,
                                        base_rate_hz=run.drive.rate_hz, compute_from_solve_time=run.compute_measured,
                                        planned_speed_ahead_s=run.planned_speed_ahead_s)

    return run_faulted_layer(ref, model, plant, loc, make_controller, faults, run.faults,
                             _replanner(run, ref), mpc_rate_hz=run.mpc_rate_hz, max_ee_error_m=run.max_ee_error_m,
                             region_frame=s.region_frame, meta=meta, on_progress=on_progress, q_start=run.q_start,
                             start_ik_seeds=run.start_ik_seeds, start_ik_restarts=run.start_ik_restarts,
                             start_branch=run.start_branch, latency=run.latency,
                             compute_from_solve_time=run.compute_measured, start_lift_m=start_lift_m(s, ref))


def _replanner(run: LayerRunSettings, ref: LayerReference):
    """``replanner(s_from, s_printed, pose)`` of the layer (its inputs loaded now, before the loop), or None."""
    src = run.replan
    if src is None or not run.faults.recovery.enabled:
        return None
    from armstone.plan.inputs import load_inputs_cached
    from armstone.plan.replan import replan_rest
    from armstone.plan.smooth_settings import SmoothSettings

    inputs = load_inputs_cached(src.task_dir, src.irm_dir, src.robot_dir, src.spec)
    problem = inputs.problems([ref.layer])[ref.layer]
    planner, smooth = run.faults.recovery.planner_settings(), SmoothSettings()

    # the rest is time-stamped on the layer's own clock: the task's, or the retimed one (armstone.sim.retimed)
    def replanner(s_from: float, s_printed: float, pose: np.ndarray):
        return replan_rest(problem, src.spec.resolution_m, src.spec.resolution_rad, s_from, s_printed, pose,
                           ref.s_m, ref.t_s, planner, smooth, src.regions, src.seed)

    return replanner


def start_lift_m(mpc: MPCSettings, ref) -> float:
    """How far above the first print point the arm starts: up to the MPC's print clearance over the
    printed structure there (0 without the clearance term), so the layer does not begin with the
    nozzle inside the clearance, where the plant's sag would put it into the print before the
    first commands lift it (the clearance stress task's first 40 ms, issue 17)."""
    if not mpc.print_clearance or ref.print_heights is None:
        return 0.0
    p0 = np.asarray(ref.xyz_m[0], dtype=np.float64)
    h0 = float(ref.print_heights.sample(p0[:1], p0[1:2])[0][0])
    return max(0.0, h0 + mpc.print_clearance_m - float(p0[2]))


def layer_results(trace: SimTrace, ref: LayerReference, model, task, earlier: Sequence[DepositedBead],
                  contact_rate_hz: float, file_timings: dict[str, float],
                  extruder=None, capsules=None) -> tuple[dict[str, float], dict[str, float]]:
    """The layer's metrics and its wall-clock timings (``file_timings``: what writing its files took, s):
    :func:`layer_measures` then :func:`finish_results`."""
    return finish_results(trace, layer_measures(trace, ref, model, task, earlier, contact_rate_hz, extruder, capsules),
                          file_timings)


def layer_measures(trace: SimTrace, ref: LayerReference, model, task, earlier: Sequence[DepositedBead],
                   contact_rate_hz: float, extruder=None, capsules=None) -> dict[str, float]:
    """What is measured on the layer's trace, the wall-clock figures among it (:func:`finish_results`
    sets them apart); needs nothing of its files, so it can run while they are written.

    ``extruder`` (:class:`armstone.sim.extruder_settings.ExtruderSettings`, optional): the extruder model
    whose bead widths the metrics report (``bead_width_*``). ``capsules``: the model's
    :func:`armstone.sim.print_clearance.clearance_capsules` (optional; made here when not given: a
    caller measuring several layers hands them in).

    The printed volume is the beads of ``earlier`` (every layer below, printed or planned) and this
    layer's; the base footprint's contacts with it, and the arm's links' clearance to it
    (:mod:`armstone.sim.print_clearance`; the nozzle tip's at every tick), are checked at ``contact_rate_hz``.
    """
    from armstone.robot.branches import branch_classes
    from armstone.robot.kinematics import ArmKinematics
    from armstone.sim.contacts import footprint_contacts
    from armstone.sim.fault_metrics import fault_metrics
    from armstone.sim.metrics import branch_metrics, layer_metrics
    from armstone.sim.print_clearance import layer_clearance
    from armstone.sim.timeline import rate_ticks
    from armstone.task.layer import ORDER_STRIDE
    from armstone.task.volume import PrintedVolume

    beads = [b.volume_input() for b in [*earlier, DepositedBead.from_trace(trace)]]
    volume = PrintedVolume.from_beads(beads, task.bead_width_m, task.layer_height_m)
    idx = np.flatnonzero(rate_ticks(trace.t_s, contact_rate_hz))
    contacts = footprint_contacts(volume, trace.base_true[idx], ref.layer * ORDER_STRIDE + trace.s_m[idx],
                                  (float(model.base_size_m[0]), float(model.base_size_m[1])))
    m = layer_metrics(trace, model.q_lower, model.q_upper, contacts)
    m |= fault_metrics(trace)
    m |= layer_clearance(trace, model, volume, contact_rate_hz, capsules=capsules)
    if extruder is not None:
        from armstone.sim.extrusion import bead_width_metrics

        m |= bead_width_metrics(trace, extruder, task.bead_width_m, task.layer_height_m, task.speed_mps)
    m |= branch_metrics(branch_classes(ArmKinematics.from_model(model), trace.q))
    return m


def finish_results(trace: SimTrace, measures: dict[str, float],
                   file_timings: dict[str, float]) -> tuple[dict[str, float], dict[str, float]]:
    """The layer's metrics and wall-clock timings from :func:`layer_measures` and its files' write times."""
    from armstone.sim.metrics import WALL_CLOCK_METRICS

    m = dict(measures)
    walls = {k: float(m.pop(k)) for k in WALL_CLOCK_METRICS}
    walls.update(file_timings)
    if "faults" in trace.meta:
        walls["replan_time_s"] = float(trace.meta.get("replan_time_s", float("nan")))
        walls["replan_time_max_s"] = float(trace.meta.get("replan_time_max_s", float("nan")))
    written = sum(file_timings.values())
    walls["realtime_factor_with_files"] = (trace.duration_s / (walls["wall_s"] + written) if walls["wall_s"] > 0
                                           else float("nan"))
    m["diverged"] = float(trace.meta.get("status") not in ("complete", "stopped"))
    if trace.meta.get("status") == "stopped":
        m["stopped"] = 1.0
    if m["diverged"]:
        m["diverged_t_s"] = trace.duration_s
    m["loop_delay_arm_ms"], m["loop_delay_base_ms"] = loop_delays_ms(trace.meta.get("delay_ticks", {}), trace.meta)
    return {k: float(v) for k, v in m.items()}, walls


def loop_delays_ms(ticks: dict, meta: dict) -> tuple[float, float]:
    """Sensing-to-acting delay of the arm and the base loop, ms (a measured compute delay: its median)."""
    dt = float(meta.get("dt_s", 0.01))
    compute = ticks.get("compute", 0)
    if compute == "measured":
        compute = float(meta.get("compute_ticks_median", 0.0))
    arm = ticks.get("arm_measurement", 0) + compute + ticks.get("arm_actuation", 0)
    base = ticks.get("base_measurement", 0) + compute + ticks.get("base_actuation", 0)
    return float(np.round(arm * dt * 1e3, 6)), float(np.round(base * dt * 1e3, 6))


def planned_bead(layer) -> DepositedBead:
    """A layer (:class:`armstone.task.layer.Layer`) the run does not simulate, as if printed exactly on its reference."""
    return DepositedBead(layer.index, layer.t_s, layer.xyz_m, layer.s_m, layer.extruding)
