"""Stage ``regions``: the feasible region around each layer's base reference (paper Sec. IV-B b, Eq. 7).

At each node of the smoothed path (and, if ``extra_spacing_m`` > 0, at reference points that far
apart in s), step the base pose along +-x, +-y, +-theta (world axes) in increments epsilon while
isValid holds (the same isValid as ``tcpp``); ``N * epsilon`` per side and axis, capped per axis.
Eq. 7's ``r`` is the smaller side; the region handed on is, by ``shape``, either
``x_ref - r_minus <= x <= x_ref + r_plus`` with each side's own increment (``asymmetric``, the
default) or ``|x - x_ref| <= r`` (``symmetric``, the paper). The bounds are interpolated in s onto
the reference's times: the MPC's soft constraint ``sigma * (r_plus(t) - e)``, ``sigma * (r_minus(t)
+ e)`` with ``e = x_b(t) - x_b_ref(t)`` (Eq. 8 when the two are equal).

Per layer (checkpointed unit): ``layer<L>/regions.npz`` (:class:`armstone.plan.FeasibleRegions`),
``stats.json`` and ``regions.png``, the paper's Fig. 6 for the layer.
"""

from pydantic import Field

from armstone.pipeline.settings_model import config_model, settings_from
from armstone.pipeline.stage import InputSpec, StageContext, StageDef
from armstone.plan.regions_settings import RegionSettings

#: Eq. 7's settings (armstone.plan.regions_settings.RegionSettings documents each, with its source),
#: plus the figure.
RegionsConfig = config_model(
    RegionSettings, "RegionsConfig", __name__, doc="Eq. 7 of the paper.",
    extra={
        "plot": (bool, Field(True, description="write layer<L>/regions.png (Fig. 6)")),
        "plot_dpi": (int, Field(120, ge=30, description="PNG resolution")),
    },
)


def run(ctx: StageContext[RegionsConfig]) -> dict[str, float]:
    from dataclasses import replace

    from armstone.plan.problem import ValiditySpec
    from armstone.plan.reference import BaseReference
    from armstone.plan.regions import FeasibleRegions, feasible_regions
    from armstone.plan.inputs import load_inputs_cached
    from armstone.viz.plan_plot import plot_layer_of_task

    cfg = ctx.config
    settings = settings_from(RegionSettings, cfg)
    smooth = ctx.input("smooth")
    smooth_dir = smooth.checked_dir()
    spec = ValiditySpec.load_dir(smooth_dir)
    if settings.ri_bound is not None:
        spec = replace(spec, ri_bound=settings.ri_bound)
    inputs = load_inputs_cached(*(ctx.input(n).checked_dir() for n in ("task", "irm", "robot")), spec)
    task, model = inputs.task, inputs.model
    metrics: dict[str, float] = {}
    with ctx.progress.task("layers", total=task.n_layers, unit="layer") as bar:
        for L in range(task.n_layers):
            unit = ctx.units[f"layer{L}"]
            if not unit.done:
                ref = BaseReference.load_layer(smooth_dir, L)
                problem = inputs.problems([L])[L]
                reg = feasible_regions(L, ref.nodes, ref.t_s, ref.s_m, ref.xyyaw, problem.validity,
                                       settings.epsilon_m, settings.epsilon_rad, settings.cap_m, settings.cap_rad,
                                       settings.extra_spacing_m, settings.shape)
                reg.save(unit.path(FeasibleRegions.FILE))
                unit.save_json("stats.json", reg.stats)
                if cfg.plot:
                    plot_layer_of_task(unit.path("regions.png"), task, L, ref.nodes, ref.xyyaw,
                                       (reg.r_minus, reg.r_plus), None, model.base_size_m, cfg.plot_dpi)
                unit.commit(metrics=reg.stats)
            metrics.update({f"layer{L}.{k}": float(v) for k, v in unit.metrics.items()})
            bar.advance()
    return metrics


STAGE = StageDef(
    name="regions",
    version="2",
    config=RegionsConfig,
    run=run,
    inputs={
        "smooth": InputSpec("smooth", doc="base reference per layer and isValid's definition "
                                          "(layer<L>/reference.npz, validity.json)"),
        "task": InputSpec("slice", doc="the print task and its printed volume"),
        "irm": InputSpec("irm", doc="the reachability map (rm.npz)"),
        "robot": InputSpec("robot", doc="the assembled robot (robot.json)"),
    },
    doc=__doc__,
)
