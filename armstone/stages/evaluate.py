"""Stage ``evaluate``: measure a simulated print the way the paper measured the real one.

Per layer: Table I's time-matched end-effector error (mean, std, max) and ICP error (open3d
point-to-point ICP of the executed path onto the design, then the mean distance), the alignment
itself, roll and pitch error, base deviation from its reference and from its feasible region,
infill line spacing (Fig. 7) and the registration of each layer on the one below (Fig. 10).
Every number is a metric named ``layer<L>.<name>`` (``layer0.ee_mean_mm``, ``layer0.icp_mm``)
plus run-level ones (``ee_mean_mm``, ``icp_mm``), so ``armstone metrics check`` can hold them.

Files: ``evaluation.json`` (labels, the keys of the inputs, every metric, the alignments) and per
layer ``layer<L>/icp.npz``, ``layer<L>/paired.npz``, ``layer<L>/spacing.npz``,
``layer<L>/series.npz`` (the arrays behind the report's figures). The wall-clock figures (MPC
solve times) are apart: ``timings.json`` (their metrics) and ``layer<L>/timings.npz`` (each
solve's time), so every other file is the same for the same simulation.
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import Field

from armstone.pipeline.stage import InputSpec, StageConfig, StageContext, StageDef
from armstone.pipeline.units import Hertz, Metres, MetresPerSecond, Seconds


class IcpConfig(StageConfig):
    """The ICP alignment (armstone.evaluate.icp)."""

    init: Literal["time_matched", "identity"] = Field(
        "time_matched",
        description="start ICP from the closed-form fit of the time-paired samples, or from the identity "
        "(chosen here: a periodic infill path makes nearest-neighbour ICP from the identity slide; api-notes)",
    )
    max_correspondence_m: Metres = Field(
        0.01, description="nearest neighbours further than this take no part in an update, m (chosen here: the "
        "infill line spacing of 1 cm, paper Fig. 7, so no match reaches past the neighbouring line)")
    max_iterations: int = Field(50, ge=1, description="ICP iterations at most (chosen here; it converges in a few)")
    relative_fitness: float = Field(1e-7, gt=0, description="open3d stop criterion on the change of fitness")
    relative_rmse: float = Field(1e-7, gt=0, description="open3d stop criterion on the change of inlier RMSE")
    target_spacing_m: Metres = Field(
        0.0005, gt=0, description="the reference is densified to this spacing before matching, m (chosen here: "
        "a fifth of the 2.5 mm sampling of paper Sec. VI, so sampling adds < 0.25 mm to a distance)")
    threads: int = Field(1, ge=1, description="open3d's CPU threads (oneAPI TBB) for the ICP, pinned for the run and restored "
                         "after it (chosen here: on the shared 2-core machine open3d's default of one thread a core "
                         "made ICP slower, 0.235 s against 0.123 s a layer with one, issue 16 and "
                         "docs api-notes; one thread also sums in the same order on every machine)")


class SpacingConfig(StageConfig):
    """Infill line spacing (armstone.evaluate.print_quality.line_spacing)."""

    min_ds_m: Metres = Field(0.03, gt=0, description="a neighbouring line was printed at least this much path "
                             "earlier, m (chosen here: half the 6 cm band, paper Sec. VI)")
    search_radius_m: Metres = Field(0.02, gt=0, description="neighbours are looked for within this, m "
                                    "(chosen here: twice the 1 cm line spacing)")
    nominal_tolerance: float = Field(0.2, gt=0, description="keep samples whose designed spacing is within this "
                                     "fraction of the median (chosen here: drops corners and band ends)")
    window: int = Field(8, ge=1, description="executed segments each side of the neighbour searched "
                        "(chosen here: 2 cm of path at 2.5 mm sampling)")


class EvaluateConfig(StageConfig):
    """Tunables of the evaluation; the defaults reproduce the paper's definitions."""

    layers: list[int] | None = Field(None, description="0-based layers to evaluate; default: every layer simulated")
    icp: IcpConfig = Field(default_factory=IcpConfig, description="the ICP alignment and error (Table I's ICP column)")
    spacing: SpacingConfig = Field(default_factory=SpacingConfig,
                                   description="infill line spacing and bead overlap (Fig. 7)")
    min_step_m: Metres = Field(1e-6, gt=0, description="a reference moving less per sample has no direction "
                               "(no along/cross split), m (chosen here)")
    base_min_speed_mps: MetresPerSecond = Field(1e-4, gt=0, description="a base reference slower than this has no "
                                                "direction (no lag), m/s (chosen here)")
    base_turn_quantile: float = Field(0.9, ge=0, lt=1, description="samples whose base-reference yaw rate is above "
                                      "this quantile are 'turns' (chosen here: the fastest-turning tenth, Fig. 5a)")
    region_frame: Literal["auto", "world", "reference"] = Field(
        "auto", description="axes of r_x, r_y: 'auto' takes the simulation's mpc.region_frame (world if absent)")
    time_shift_max_s: Seconds = Field(0.5, ge=0, description="the 'best time shift' error searches offsets between "
                                      "reference and executed path within +- this, s (chosen here: about twice "
                                      "the 0.2-0.27 s the paper's mean-minus-ICP gap suggests at 3 cm/s)")
    time_shift_step_s: Seconds = Field(0.01, gt=0, description="grid step of that search before a bounded scalar "
                                       "refinement, s (chosen here: the simulator's 100 Hz recording)")
    registration_radius_m: Metres = Field(0.01, gt=0, description="layer registration pairs design samples closer "
                                          "than this in plan, m (chosen here: the 1 cm line spacing)")
    base_path_spacing_m: Metres = Field(0.005, gt=0, description="the planned base path is densified to this to "
                                        "measure the spatial base deviation, m (chosen here: 5 mm, below the "
                                        "centimetre deviations of Fig. 6)")
    base_series_rate_hz: Hertz = Field(2.0, gt=0, description="rate at which base poses and regions are kept for "
                                       "the report's Fig. 6, Hz (chosen here: 1.5 cm of base travel at 3 cm/s)")
    ref_tolerance_m: Metres = Field(0.002, gt=0, description="refuse to evaluate when the simulation's reference "
                                    "strays further than this from the task's path, m (chosen here: the task "
                                    "and simulation do not belong together beyond interpolation error)")


def _find(config: dict[str, Any], *paths: str) -> Any:
    for path in paths:
        node: Any = config
        for part in path.split("."):
            if not isinstance(node, dict) or part not in node:
                node = None
                break
            node = node[part]
        if node is not None:
            return node
    return None


def run_labels(sim_config: dict[str, Any], meta: dict[str, Any] | None = None) -> dict[str, Any]:
    """How a simulation is labelled in tables and legends: its MPC mode, localisation, error sources.

    Read from the trace's ``meta`` (what the simulation says it ran) first, then from its config.
    """
    meta = meta or {}
    mode = meta.get("mode") or _find(sim_config, "mpc.base_mode", "mpc.mode")
    loc = meta.get("localisation") or _find(sim_config, "localisation.kind")
    on = meta.get("error_sources")
    if on is None:
        errors = _find(sim_config, "errors")
        on = sorted(k for k, v in errors.items() if isinstance(v, dict) and v.get("enabled")) if isinstance(errors, dict) else []
    frame = meta.get("region_frame") or _find(sim_config, "mpc.region_frame") or "world"
    return {"mode": str(mode) if mode else "unknown", "localisation": str(loc) if isinstance(loc, str) else "unknown",
            "error_sources": sorted(str(x) for x in on), "region_frame": str(frame), "delay": _delay_label(meta)}


def _delay_label(meta: dict[str, Any]) -> str:
    """``"arm 50 ms, base 60 ms, predict"``: the trace's sensing-to-acting delays and their compensation."""
    ticks = meta.get("delay_ticks")
    if not isinstance(ticks, dict):
        return "none recorded"
    ms = 1e3 * float(meta.get("dt_s", 0.01))
    compute = ticks.get("compute", 0)
    c = 0 if compute == "measured" else int(compute)
    arm = (ticks.get("arm_measurement", 0) + c + ticks.get("arm_actuation", 0)) * ms
    base = (ticks.get("base_measurement", 0) + c + ticks.get("base_actuation", 0)) * ms
    extra = " + measured compute" if compute == "measured" else ""
    return f"arm {arm:.0f} ms, base {base:.0f} ms{extra}, {meta.get('delay_compensation', 'none')}"


def _decimate(t_s, rate_hz: float):
    """Indices keeping about ``rate_hz`` samples a second of a time series (first and last kept)."""
    import numpy as np

    if len(t_s) == 0:
        return np.zeros(0, dtype=np.int64)
    slot = np.floor((t_s - t_s[0]) * rate_hz).astype(np.int64)
    keep = np.flatnonzero(np.diff(slot, prepend=-1) > 0)
    return np.union1d(keep, [len(t_s) - 1])


def _regions_for(trace, layer: int, regions_art):
    """The region bounds ``(r_minus, r_plus)`` at the trace's times, and where they came from.

    A simulation run without regions (``quadratic`` mode) records ``inf``; the regions the
    planner computed then come from the ``regions`` input, so every mode is measured against the
    same region (as the paper's Fig. 6 draws it for every mode).
    """
    import numpy as np

    lo = np.asarray(trace.region_r_minus, dtype=np.float64)
    hi = np.asarray(trace.region_r_plus, dtype=np.float64)
    if np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)):
        return lo, hi, "simulation"
    from armstone.plan.regions import FeasibleRegions

    if regions_art is not None and FeasibleRegions.has_layer(regions_art.dir, layer):
        reg = FeasibleRegions.load_layer(regions_art.checked_dir(), layer)
        plan_lo, plan_hi = reg.bounds_at(trace.t_s)
        return (np.where(np.isfinite(lo), lo, plan_lo), np.where(np.isfinite(hi), hi, plan_hi), "regions input")
    return lo, hi, "none"


def _planned_path(smooth_art, layer: int):
    """The relaxed base-path nodes ``(k, 2)`` of a layer from the ``smooth`` input, or None."""
    from armstone.plan.reference import BaseReference

    if smooth_art is None or not BaseReference.has_layer(smooth_art.dir, layer):
        return None
    return BaseReference.load_layer(smooth_art.checked_dir(), layer).nodes[:, :2]


def _params(cfg: EvaluateConfig, frame: str, bead_width_m: float):
    from armstone.evaluate import EvaluationParams

    return EvaluationParams(
        icp_init=cfg.icp.init, icp_max_correspondence_m=cfg.icp.max_correspondence_m,
        icp_max_iterations=cfg.icp.max_iterations, icp_relative_fitness=cfg.icp.relative_fitness,
        icp_relative_rmse=cfg.icp.relative_rmse, icp_target_spacing_m=cfg.icp.target_spacing_m,
        icp_threads=cfg.icp.threads, base_path_spacing_m=cfg.base_path_spacing_m,
        min_step_m=cfg.min_step_m, base_min_speed_mps=cfg.base_min_speed_mps,
        base_turn_quantile=cfg.base_turn_quantile, region_frame=frame, bead_width_m=bead_width_m,
        spacing_min_ds_m=cfg.spacing.min_ds_m, spacing_search_radius_m=cfg.spacing.search_radius_m,
        spacing_nominal_tolerance=cfg.spacing.nominal_tolerance, spacing_window=cfg.spacing.window,
        time_shift_max_s=cfg.time_shift_max_s, time_shift_step_s=cfg.time_shift_step_s,
    )


def _wall_clock(result) -> dict[str, Any]:
    """The wall-clock metrics, moved out of the result's layers and summary (they go to timings.json)."""
    from armstone.evaluate.layer import WALL_CLOCK_METRICS

    layers = {str(L): {k: ev.metrics.pop(k) for k in WALL_CLOCK_METRICS if k in ev.metrics}
              for L, ev in result.layers.items()}
    summary = {k: result.summary.pop(k) for k in WALL_CLOCK_METRICS if k in result.summary}
    return {"layers": layers, "summary": summary}


def run(ctx: StageContext[EvaluateConfig]) -> dict[str, float]:
    import numpy as np

    from armstone.errors import InputError
    from armstone.evaluate import ExecutedLayer, ReferencePath, evaluate_run
    from armstone.evaluate.files import EvaluationDoc, LayerEvaluationFiles
    from armstone.evaluate.layer import WALL_CLOCK_METRICS
    from armstone.sim.trace import SimTrace
    from armstone.task.print_task import PrintTask

    cfg = ctx.config
    task_art, sim_art = ctx.input("task"), ctx.input("simulate")
    task = PrintTask.load_dir(task_art.checked_dir())
    sim_dir = sim_art.checked_dir()
    simulated = SimTrace.layers(sim_dir)
    wanted = simulated if cfg.layers is None else sorted(cfg.layers)
    missing = [L for L in wanted if L not in simulated]
    if missing:
        raise InputError(f"layers {missing} were not simulated (the simulation has {simulated})", key="layers")
    if not wanted:
        raise InputError(f"{sim_art!r} holds no simulated layer")

    def trace(L: int) -> SimTrace:
        return SimTrace.load_layer(sim_dir, L)

    first = trace(wanted[0])
    labels = run_labels(sim_art.config, first.meta)
    frame = labels["region_frame"] if cfg.region_frame == "auto" else cfg.region_frame
    params = _params(cfg, frame, task.bead_width_m)
    statuses: dict[int, dict[str, Any]] = {}
    extra: dict[int, dict[str, Any]] = {}
    solve_times: dict[int, np.ndarray] = {}
    regions_art = ctx.inputs.get("regions")
    smooth_art = ctx.inputs.get("smooth")

    def layers():
        with ctx.progress.task("layers", total=len(wanted), unit="layer") as bar:
            for L in wanted:
                if L >= task.n_layers:
                    raise InputError(f"the simulation ran layer {L}; the task has {task.n_layers} layers")
                tr = first if L == wanted[0] else trace(L)
                statuses[L] = {k: tr.meta.get(k) for k in ("status", "message", "mode", "localisation")}
                layer = task.layers[L]
                ref = ReferencePath(layer.xyz_m, layer.s_m, layer.extruding)
                r_lo, r_hi, region_from = _regions_for(tr, L, regions_art)
                exe = ExecutedLayer(
                    t_s=tr.t_s, s_m=tr.s_m, ee_ref=tr.ee_ref, ee_true=tr.ee_true, extruding=tr.extruding,
                    base_true=tr.base_true, base_ref=tr.base_ref, base_est=tr.base_est, region_r_minus=r_lo,
                    region_r_plus=r_hi, solve_time_s=tr.solve_time_s, iterations=tr.iterations, mpc_update=tr.mpc_update,
                    base_path_xy=_planned_path(smooth_art, L))
                keep = _decimate(tr.t_s, cfg.base_series_rate_hz)
                upd = np.flatnonzero(tr.mpc_update)
                extra[L] = {"base_t_s": tr.t_s[keep], "base_true": tr.base_true[keep], "base_ref": tr.base_ref[keep],
                            "region_r_minus": r_lo[keep], "region_r_plus": r_hi[keep], "solve_t_s": tr.t_s[upd],
                            "iterations": tr.iterations[upd]}
                solve_times[L] = tr.solve_time_s[upd]
                statuses[L]["regions_from"] = region_from
                yield L, ref, exe
                bar.advance()

    result = evaluate_run(layers(), params, registration_radius_m=cfg.registration_radius_m)
    for L, ev in result.layers.items():
        mismatch = ev.metrics.get("ref_mismatch_max_mm", float("nan"))
        if np.isfinite(mismatch) and mismatch > 1e3 * cfg.ref_tolerance_m:
            raise InputError(
                f"layer {L}: the simulation's end-effector reference is {mismatch:.1f} mm from the task's path "
                f"(tolerance {1e3 * cfg.ref_tolerance_m:.1f} mm): was it simulated from this task ({task_art!r})?",
                key="ref_tolerance_m")
        ev.metrics["complete"] = 1.0 if statuses[L].get("status", "complete") == "complete" else 0.0
        LayerEvaluationFiles.from_evaluation(L, ev, extra[L], solve_times[L]).save(ctx.out.dir)
        ctx.log.info("layer %d (%s): EE %.2f mm mean, ICP %.2f mm", L, labels["mode"],
                     ev.metrics.get("ee_mean_mm", float("nan")), ev.metrics.get("icp_mm", float("nan")))
    result.summary["complete"] = float(all(ev.metrics["complete"] == 1.0 for ev in result.layers.values()))
    flat = result.flat_metrics()
    ctx.timings.update({k: flat.pop(k) for k in list(flat) if k.rsplit(".", 1)[-1] in WALL_CLOCK_METRICS})
    walls = _wall_clock(result)  # out of the layers' metrics and the summary before they are written
    EvaluationDoc({
        "labels": labels,
        "region_frame": frame,
        "task": {"key": task_art.key, "name": task.name, "bead_width_m": task.bead_width_m,
                 "layer_height_m": task.layer_height_m, "n_layers": task.n_layers},
        "simulate": {"key": sim_art.key, "layers": simulated},
        "inputs": {name: (a.key if not isinstance(a, list) else [x.key for x in a]) for name, a in ctx.inputs.items()},
        "layers": {str(L): {"metrics": ev.metrics, "status": statuses[L],
                            "ref2exec": ev.icp.ref2exec if ev.icp is not None else None}
                   for L, ev in result.layers.items()},
        "registration": {str(L): reg.metrics() for L, reg in result.registration.items()},
        "summary": result.summary,
    }, walls).save(ctx.out.dir)
    return flat


STAGE = StageDef(
    name="evaluate",
    version="4",  # 4: icp.npz and evaluation.json name the alignment ref2exec (was exec2ref)
    config=EvaluateConfig,
    run=run,
    inputs={
        "task": InputSpec("slice", doc="the print task (design path, bead width)"),
        "simulate": InputSpec("simulate", doc="the simulated layers (trace.npz per layer)"),
        "regions": InputSpec("regions", optional=True,
                             doc="feasible regions, for runs simulated without them (quadratic mode)"),
        "smooth": InputSpec("smooth", optional=True,
                            doc="the planned base path (relaxed nodes), for the spatial base deviation of Fig. 6"),
    },
    doc=__doc__,
)
