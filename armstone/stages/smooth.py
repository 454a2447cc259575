"""Stage ``smooth``: shortcut and relax each TCPP path, and time-stamp it as the MPC's base reference.

Paper Sec. IV-A: visit the nodes in random order and drop those whose neighbours join directly
(dense checks against the same isValid as ``tcpp``, read from its ``validity.json``); then ten
passes of relax (Eq. 5: m = 15 samples within radius 0.05, s_{i-1} < s* < s_{i+1}). Sec. IV-B:
the result is interpolated in s and time-stamped on the task layer's clock at the MPC's rate.

Per layer (checkpointed unit): ``layer<L>/reference.npz`` (:class:`armstone.plan.BaseReference`:
``t_s``, ``xyyaw``, ``s_m`` at ``rate_hz``, with the shortcut and relaxed nodes), ``stats.json``,
``reference.png``. ``validity.json`` is passed on for the regions stage.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from armstone.pipeline.stage import InputSpec, StageConfig, StageContext, StageDef
from armstone.pipeline.units import Hertz, Metres


class SmoothConfig(StageConfig):
    """Shortcut, relax and time-stamping of the base paths."""

    seed: int = Field(0, ge=0, description="seed of the visiting orders and relax samples (per layer: (seed, layer))")
    shortcut_passes: int = Field(1, ge=0, description="random sweeps of the shortcut (paper Sec. IV-A: one)")
    relax_radius: float = Field(0.05, gt=0, description="relax sampling radius about each node, in m for x, y, s and rad for theta (paper Sec. IV-A: 0.05)")
    relax_samples: int = Field(15, ge=1, description="m, relax candidates per node and pass (paper Sec. IV-A: 15)")
    relax_passes: int = Field(10, ge=0, description="relax passes (paper Sec. IV-A: ten)")
    relax_sampling: Literal["ball", "gaussian_gap"] = Field("ball", description="relax candidates: 'ball', uniform in the 4-ball of radius relax_radius about the node with s_{i-1} < s* < s_{i+1} (paper Sec. IV-A's text), or 'gaussian_gap', x, y, theta normal with std relax_radius and s* uniform over the whole gap (the authors' code, TCPPBasic +RRT/teb_like_smooth.m). Chosen here: the paper's text, which the paper's results are described by")
    relax_s_in_cost: bool = Field(True, description="whether the distances in Eq. 5's cost include the s term (the paper's dist); the authors' code drops it (teb_like_smooth.m get_costs: sqrt(dist^2 - w_s ds^2))")
    rate_hz: Hertz = Field(30.0, gt=0, description="rate of the time-stamped base reference, Hz (paper Sec. III-B: the MPC runs at 30 Hz)")
    distance_weights: tuple[float, float, float, float, float] = Field((1.0, 1.0, 0.5477225575051661, 0.5477225575051661, 0.31622776601683794), description="the planner's distance in Eq. 5: || w * difference || with weights w on x, y, cos theta, sin theta, s; the default, the square roots of the authors' (1, 1, 0.3, 0.3, 0.1), gives the authors' sqrt(sum w d^2) (TCPPBasic +RRT/Node.m)")
    clearance_step_m: Metres = Field(0.2, gt=0, description="exact clearance to printed material is measured at states this far apart in s and base position, m (chosen here: the exact query costs milliseconds a pose; contact itself is checked at every motion-check state)")
    clearance_max_m: Metres = Field(0.3, gt=0, description="clearance is reported up to this cap, m (chosen here)")
    plot: bool = Field(True, description="write layer<L>/reference.png")
    plot_dpi: int = Field(120, ge=30, description="PNG resolution")


def run(ctx: StageContext[SmoothConfig]) -> dict[str, float]:
    from armstone.plan.path import BasePath
    from armstone.plan.problem import ValiditySpec, path_checks
    from armstone.plan.smoothing import SmoothSettings, smooth_layer, smoothing_rng
    from armstone.plan.inputs import load_inputs_cached
    from armstone.viz.plan_plot import plot_layer_of_task

    cfg = ctx.config
    tcpp = ctx.input("tcpp")
    spec = ValiditySpec.load(tcpp.path("validity.json"))
    inputs = load_inputs_cached(*(ctx.input(n).checked_dir() for n in ("task", "irm", "robot")), spec)
    task, model = inputs.task, inputs.model
    settings = SmoothSettings(cfg.shortcut_passes, cfg.relax_radius, cfg.relax_samples, cfg.relax_passes, cfg.rate_hz,
                              tuple(cfg.distance_weights), cfg.relax_sampling, cfg.relax_s_in_cost)
    paths = {L: BasePath.load(tcpp.path(f"layer{L}/nodes.npz")) for L in range(task.n_layers)}
    metrics: dict[str, float] = {}
    with ctx.progress.task("layers", total=task.n_layers, unit="layer") as bar:
        for L in range(task.n_layers):
            unit = ctx.units[f"layer{L}"]
            if not unit.done:
                problem = inputs.problems([L])[L]
                checker = problem.checker(spec.resolution_m, spec.resolution_rad)
                layer = task.layers[L]
                ref, timings = smooth_layer(L, paths[L].nodes, layer.s_m, layer.t_s, checker, settings,
                                            smoothing_rng(cfg.seed, L))
                ref.save(unit.path("reference.npz"))
                m = {**ref.stats, **path_checks(ref.nodes, problem, checker, cfg.clearance_step_m, cfg.clearance_max_m)}
                unit.save_json("stats.json", m)
                if cfg.plot:
                    plot_layer_of_task(unit.path("reference.png"), task, L, ref.nodes, ref.xyyaw, None,
                                       paths[L].nodes, model.base_size_m, cfg.plot_dpi)
                # wall-clock seconds: with the checkpoint and in the run's metrics, never in the artifact's files
                unit.commit(metrics=m, timings=timings)
            metrics.update({f"layer{L}.{k}": float(v) for k, v in unit.metrics.items()})
            ctx.timings.update({f"layer{L}.{k}": float(v) for k, v in unit.timings.items()})
            bar.advance()
    ctx.out.copy_in("validity.json", tcpp.path("validity.json"))
    return metrics


STAGE = StageDef(
    name="smooth",
    version="1",
    config=SmoothConfig,
    run=run,
    inputs={
        "tcpp": InputSpec("tcpp", doc="base paths per layer and isValid's definition "
                                      "(layer<L>/nodes.npz, validity.json)"),
        "task": InputSpec("slice", doc="the print task (task.npz: each layer's t(s)) and its printed volume"),
        "irm": InputSpec("irm", doc="the reachability map (rm.npz)"),
        "robot": InputSpec("robot", doc="the assembled robot (robot.json)"),
    },
    doc=__doc__,
)
