"""Stage ``smooth``: shortcut and relax each TCPP path, and time-stamp it as the MPC's base reference.

Paper Sec. IV-A: visit the nodes in random order and drop those whose neighbours join directly
(dense checks against the same isValid as ``tcpp``, read from its ``validity.json``); then ten
passes of relax (Eq. 5: m = 15 samples within radius 0.05, s_{i-1} < s* < s_{i+1}). Sec. IV-B:
the result is interpolated in s and time-stamped on the task layer's clock at the MPC's rate.

Per layer (checkpointed unit): ``layer<L>/reference.npz`` (:class:`armstone.plan.BaseReference`:
``t_s``, ``xyyaw``, ``s_m`` at ``rate_hz``, with the shortcut and relaxed nodes), ``stats.json``,
``reference.png``. ``validity.json`` is passed on for the regions stage.
"""

from pydantic import Field

from armstone.pipeline.settings_model import config_model, settings_from
from armstone.pipeline.stage import InputSpec, StageContext, StageDef
from armstone.pipeline.units import Metres
from armstone.plan.smooth_settings import SmoothSettings


#: Shortcut, relax and time-stamping (armstone.plan.smooth_settings.SmoothSettings documents each, with its
#: source), plus the seed, the clearance report and the plot.
SmoothConfig = config_model(
    SmoothSettings, "SmoothConfig", __name__, doc="Shortcut, relax and time-stamping of the base paths.",
    extra={
        "seed": (int, Field(0, ge=0, description="seed of the visiting orders and relax samples (per layer: (seed, layer))")),
        "clearance_step_m": (Metres, Field(0.2, gt=0, description="exact clearance to printed material is measured at "
                             "states this far apart in s and base position, m (chosen here: the exact query costs "
                             "milliseconds a pose; contact itself is checked at every motion-check state)")),
        "clearance_max_m": (Metres, Field(0.3, gt=0, description="clearance is reported up to this cap, m (chosen here)")),
        "plot": (bool, Field(True, description="write layer<L>/reference.png")),
        "plot_dpi": (int, Field(120, ge=30, description="PNG resolution")),
    },
)


def run(ctx: StageContext[SmoothConfig]) -> dict[str, float]:
    from armstone.plan.path import BasePath
    from armstone.plan.problem import ValiditySpec, path_checks
    from armstone.plan.reference import BaseReference
    from armstone.plan.smoothing import smooth_layer, smoothing_rng
    from armstone.plan.inputs import load_inputs_cached
    from armstone.viz.plan_plot import plot_layer_of_task

    cfg = ctx.config
    tcpp = ctx.input("tcpp")
    tcpp_dir = tcpp.checked_dir()
    spec = ValiditySpec.load_dir(tcpp_dir)
    inputs = load_inputs_cached(*(ctx.input(n).checked_dir() for n in ("task", "irm", "robot")), spec)
    task, model = inputs.task, inputs.model
    settings = settings_from(SmoothSettings, cfg)
    paths = {L: BasePath.load_layer(tcpp_dir, L) for L in range(task.n_layers)}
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
                ref.save(unit.path(BaseReference.FILE))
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
    ctx.out.copy_in(ValiditySpec.FILE, tcpp_dir / ValiditySpec.FILE)  # passed on to regions, byte for byte
    return metrics


STAGE = StageDef(
    name="smooth",
    version="2",  # 2: reference.png no longer promises a feasible region it does not draw (issue 19)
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
