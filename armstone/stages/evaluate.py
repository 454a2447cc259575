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

from dataclasses import dataclass
from pathlib import Path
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
    parallel_from_layers: int = Field(
        3, ge=1, description="evaluate the layers at once on the engine's workers when there are at least this many "
        "(chosen here: starting a process pool costs about 3 s on a 2-core machine, more than two smoke layers take: "
        "smoke's evaluate alone 5.3 s in parallel against 2.3 s one after the other; the same files either way)")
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
        "auto", description="axes of r_x, r_y: 'auto' takes the simulation's mpc.region_frame (its traces record it)")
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


def _decimate(t_s, rate_hz: float):
    """Indices keeping about ``rate_hz`` samples a second of a time series (first and last kept)."""
    import numpy as np

    if len(t_s) == 0:
        return np.zeros(0, dtype=np.int64)
    slot = np.floor((t_s - t_s[0]) * rate_hz).astype(np.int64)
    keep = np.flatnonzero(np.diff(slot, prepend=-1) > 0)
    return np.union1d(keep, [len(t_s) - 1])


def _regions_for(trace, layer: int, regions_dir: Path | None):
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

    if regions_dir is not None and FeasibleRegions.has_layer(regions_dir, layer):
        reg = FeasibleRegions.load_layer(regions_dir, layer)
        plan_lo, plan_hi = reg.bounds_at(trace.t_s)
        return (np.where(np.isfinite(lo), lo, plan_lo), np.where(np.isfinite(hi), hi, plan_hi), "regions input")
    return lo, hi, "none"


def _planned_path(smooth_dir: Path | None, layer: int):
    """The relaxed base-path nodes ``(k, 2)`` of a layer from the ``smooth`` input, or None."""
    from armstone.plan.reference import BaseReference

    if smooth_dir is None or not BaseReference.has_layer(smooth_dir, layer):
        return None
    return BaseReference.load_layer(smooth_dir, layer).nodes[:, :2]


@dataclass(frozen=True)
class _LayerJob:
    """One layer to evaluate, in a worker or here: the folders are the inputs' (checked here first)."""

    layer: int
    sim_dir: Path
    ref: Any  # armstone.evaluate.ReferencePath
    params: Any  # armstone.evaluate.EvaluationParams
    regions_dir: Path | None
    smooth_dir: Path | None
    base_series_rate_hz: float


def _evaluate_layer(job: _LayerJob):
    """``(layer, evaluation, extra series, solve times, status)`` of one layer (its trace loaded here)."""
    import numpy as np

    from armstone.evaluate import ExecutedLayer
    from armstone.evaluate.layer import evaluate_layer
    from armstone.sim.trace import SimTrace

    L = job.layer
    tr = SimTrace.load_layer(job.sim_dir, L)
    status = {k: tr.meta.get(k) for k in ("status", "message", "mode", "localisation")}
    r_lo, r_hi, region_from = _regions_for(tr, L, job.regions_dir)
    exe = ExecutedLayer(
        t_s=tr.t_s, s_m=tr.s_m, ee_ref=tr.ee_ref, ee_true=tr.ee_true, extruding=tr.extruding,
        base_true=tr.base_true, base_ref=tr.base_ref, base_est=tr.base_est, region_r_minus=r_lo,
        region_r_plus=r_hi, solve_time_s=tr.solve_time_s, iterations=tr.iterations, mpc_update=tr.mpc_update,
        base_path_xy=_planned_path(job.smooth_dir, L))
    keep = _decimate(tr.t_s, job.base_series_rate_hz)
    upd = np.flatnonzero(tr.mpc_update)
    extra = {"base_t_s": tr.t_s[keep], "base_true": tr.base_true[keep], "base_ref": tr.base_ref[keep],
             "region_r_minus": r_lo[keep], "region_r_plus": r_hi[keep], "solve_t_s": tr.t_s[upd],
             "iterations": tr.iterations[upd]}
    status["regions_from"] = region_from
    return L, evaluate_layer(job.ref, exe, job.params), extra, tr.solve_time_s[upd], status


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
    from armstone.evaluate import ReferencePath
    from armstone.evaluate.files import EvaluationDoc, LayerEvaluationFiles
    from armstone.evaluate.layer import WALL_CLOCK_METRICS
    from armstone.evaluate.run import finish_run
    from armstone.sim.run_labels import RunLabels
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
    beyond = [L for L in wanted if L >= task.n_layers]
    if beyond:
        raise InputError(f"the simulation ran layer {beyond[0]}; the task has {task.n_layers} layers")

    first_meta = SimTrace.load_meta(sim_dir, wanted[0])
    labels = RunLabels.of_trace(first_meta, SimTrace.layer_path(sim_dir, wanted[0])).as_dict()
    frame = labels["region_frame"] if cfg.region_frame == "auto" else cfg.region_frame
    params = _params(cfg, frame, task.bead_width_m)
    regions_art, smooth_art = ctx.inputs.get("regions"), ctx.inputs.get("smooth")
    regions_dir = regions_art.checked_dir() if regions_art is not None else None
    smooth_dir = smooth_art.checked_dir() if smooth_art is not None else None
    jobs = []
    for L in wanted:
        layer = task.layers[L]
        jobs.append(_LayerJob(L, sim_dir, ReferencePath(layer.xyz_m, layer.s_m, layer.extruding), params, regions_dir,
                              smooth_dir, cfg.base_series_rate_hz))
    statuses: dict[int, dict[str, Any]] = {}
    extra: dict[int, dict[str, Any]] = {}
    solve_times: dict[int, np.ndarray] = {}
    evals = {}
    # Each layer's evaluation takes nothing from the others: they run at once on the engine's workers
    # (the registration on the layer below comes after, from their results).
    with ctx.progress.task("layers", total=len(wanted), unit="layer") as bar:
        mapped = ctx.map if len(jobs) >= cfg.parallel_from_layers else map
        for L, ev, ext, solves, status in mapped(_evaluate_layer, jobs):
            evals[L], extra[L], solve_times[L], statuses[L] = ev, ext, solves, status
            bar.advance()
    result = finish_run(evals, registration_radius_m=cfg.registration_radius_m)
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
