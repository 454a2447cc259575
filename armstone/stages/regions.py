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

from __future__ import annotations

from typing import Literal

from pydantic import Field

from armstone.pipeline.stage import InputSpec, StageConfig, StageContext, StageDef
from armstone.pipeline.units import Metres, Radians


class RegionsConfig(StageConfig):
    """Eq. 7 of the paper."""

    epsilon_m: Metres = Field(0.03, gt=0, description="increment along x and y, m (paper Sec. IV-B: 0.03)")
    epsilon_rad: Radians = Field(0.03, gt=0, description="increment along theta, rad (paper Sec. IV-B: 0.03)")
    cap_m: Metres = Field(0.25, ge=0, description="largest r_x, r_y, m (the authors' planner: 0.25)")
    cap_rad: Radians = Field(0.2, ge=0, description="largest r_theta, rad (the authors' planner: 0.2)")
    extra_spacing_m: Metres = Field(0.25, ge=0, description="also evaluate Eq. 7 on the reference every this much s, m; 0 = at the nodes only, as the paper (chosen here: nodes are metres of s apart after shortcut, and interpolating between them would claim regions never checked)")
    shape: Literal["asymmetric", "symmetric"] = Field(
        "asymmetric",
        description="region handed on: 'asymmetric' x_ref - r_minus <= x <= x_ref + r_plus per axis, each "
        "side's own N * epsilon, or 'symmetric' |x - x_ref| <= r with Eq. 7's r on both sides, which "
        "reproduces the paper exactly (chosen here: Eq. 7 symmetric takes the smaller side, which is 0 "
        "wherever the relaxed path lies on the RI bound (12.5 % of bowtie layer 3); each side's own "
        "validated increment keeps the region's guarantee)",
    )
    ri_bound: float | None = Field(None, ge=0, le=1, description="smallest RI that counts as valid while growing the regions; null = the plan's (tcpp validity.ri_bound, 0.4). The authors' entry point lowers it to 0.3 for the regions (TCPPBasic +RRT/entry_point.m, scene.iriThreshold = 0.3). Chosen here: the plan's, so the MPC's region never admits base poses the plan itself would call unreachable")
    plot: bool = Field(True, description="write layer<L>/regions.png (Fig. 6)")
    plot_dpi: int = Field(120, ge=30, description="PNG resolution")


def run(ctx: StageContext[RegionsConfig]) -> dict[str, float]:
    from dataclasses import replace

    from armstone.plan.problem import ValiditySpec
    from armstone.plan.reference import BaseReference
    from armstone.plan.regions import FeasibleRegions, feasible_regions
    from armstone.plan.inputs import load_inputs_cached
    from armstone.viz.plan_plot import plot_layer_of_task

    cfg = ctx.config
    smooth = ctx.input("smooth")
    smooth_dir = smooth.checked_dir()
    spec = ValiditySpec.load_dir(smooth_dir)
    if cfg.ri_bound is not None:
        spec = replace(spec, ri_bound=cfg.ri_bound)
    inputs = load_inputs_cached(*(ctx.input(n).checked_dir() for n in ("task", "irm", "robot")), spec)
    task, model = inputs.task, inputs.model
    metrics: dict[str, float] = {}
    with ctx.progress.task("layers", total=task.n_layers, unit="layer") as bar:
        for L in range(task.n_layers):
            unit = ctx.units[f"layer{L}"]
            if not unit.done:
                ref = BaseReference.load_layer(smooth_dir, L)
                problem = inputs.problems([L])[L]
                reg = feasible_regions(L, ref.nodes, ref.t_s, ref.s_m, ref.xyyaw, problem.validity, cfg.epsilon_m,
                                       cfg.epsilon_rad, cfg.cap_m, cfg.cap_rad, cfg.extra_spacing_m, cfg.shape)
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
