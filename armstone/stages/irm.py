"""Stage ``irm``: the reachability map of the arm (RM) and, seen from a print point, its inverse.

Method (armstone.reach.layers): IK is solved once per canonical cell ``(r, z)`` of the half-plane
at azimuth 0 and orientation direction (batched damped least squares in numpy, seeded from
forward samples of joint space, nearest first but from distinct branches), then swept in azimuth
about joint 1, with the base box (the only body that does not turn with joint 1) checked per 3-D
voxel. Yaw about the nozzle is the last joint's rotation. Self-collision: capsule proxies
enclosing the convex parts prefilter, and every contact they report is settled by coal on the
convex parts themselves, as placo's own check does (armstone.robot.hulls).

Version 2: exact contacts behind the proxies, IK solutions told apart without the last joint,
branch-diverse seeds, branches shared between the directions of a cell (the same config gives a
different, better map than version 1).

Files: ``rm.npz`` (:class:`armstone.reach.ReachabilityMap`: RI grids of the ``all`` and
``print`` sets, directions, resolution, mount, build settings and stats), ``agreement.npz``
(the check against direct IK), ``ri_print_slices.png``, ``ri_all_slices.png``,
``ri_arm_plane.png``.
"""

from pydantic import Field

from armstone.pipeline.settings_model import config_model, settings_from
from armstone.pipeline.stage import InputSpec, StageConfig, StageContext, StageDef
from armstone.pipeline.units import Metres
from armstone.reach.map_settings import MapSettings


class AgreementConfig(StageConfig):
    """The check of the map against direct IK (armstone.reach.agreement)."""

    n_points: int = Field(500, ge=0, description="random print points (0: skip; benchmarks/bench_irm.py uses 2000)")
    ri_bound: float = Field(0.4, ge=0, le=1, description="RI lower bound that counts as reachable (the authors' "
                            "planner uses 0.4, paper Sec. IV-A)")
    z_min_m: Metres = Field(0.01, description="lowest point, m above the floor (chosen here: a first layer)")
    z_max_m: Metres = Field(0.05, description="highest point, m above the floor (paper Sec. VI: 5 layers of 6 mm "
                            "plus the 1 cm lift stay below it)")
    restarts: int = Field(16, ge=1, description="NozzleIK seeds per point")
    candidate_seeds: int = Field(192, ge=0, description="NozzleIK batched-DLS seeds whose distinct answers placo "
                                 "polishes when the first seed fails (chosen here: 192 found every collision-free "
                                 "nozzle-down solution that a 400-seed search finds on 6,000 print points; NozzleIK's "
                                 "default 48 misses 2-3 % of them, mostly the flipped-shoulder branch beside the base)")
    seed: int = Field(1, description="seed of the point sampler")


#: Map settings (armstone.reach.map_settings.MapSettings documents each, with its source), plus the figures'
#: slice heights and the agreement check.
IrmConfig = config_model(
    MapSettings, "IrmConfig", __name__,
    doc="Map settings. Orientations per voxel = directions x yaws (256 all, 200 print by default).",
    exclude=("memory_limit_bytes",),
    extra={
        "slice_heights_m": (list[Metres], Field([0.0125, 0.0375, 0.15], description="heat-map slice heights above "
                            "the floor, m (chosen here: the two voxel layers of a 5-layer print, and 15 cm)")),
        "agreement": (AgreementConfig, Field(default_factory=AgreementConfig, description="the check against direct IK")),
    },
)


def run(ctx: StageContext[IrmConfig]) -> dict[str, float]:
    from itertools import islice

    import numpy as np

    from armstone.reach.agreement import plan_agreement
    from armstone.reach.build import call_task, plan_build, warm_up
    from armstone.robot.model import RobotModel
    from armstone.viz.reach_plot import plot_arm_plane, plot_horizontal_slices

    c = ctx.config
    robot_json = ctx.input("robot").checked_dir() / RobotModel.FILE
    model = RobotModel.load(robot_json)
    settings = settings_from(MapSettings, c)
    # start the pool's workers (imports, coal's parts) while this process plans the map
    warm = ctx.map(call_task, [(warm_up, str(model.urdf_path))] * max(ctx.workers, 1)) if ctx.workers > 1 else []
    plan = plan_build(model, settings)
    for _ in warm:
        pass
    a = c.agreement
    # the agreement's IK needs the robot only: its tasks run in the same pool after the map's
    # chunks, filling the cores the last chunks leave idle. Not before them: a worker that has
    # loaded placo's robot computes a slightly different map afterwards (measured: one voxel of
    # the 'all' set, RI 0.469 -> 0.438, when the IK tasks ran first; cause not found)
    check = None
    if a.n_points > 0:
        check = plan_agreement(robot_json, plan.reach_m, n_points=a.n_points, seed=a.seed, ri_bound=a.ri_bound,
                               z_range_m=(a.z_min_m, a.z_max_m),
                               ik_kwargs={"restarts": a.restarts, "candidate_seeds": a.candidate_seeds},
                               chunks=max(ctx.workers, 1) * AGREEMENT_CHUNKS_PER_WORKER)
    results = iter(ctx.map(call_task, plan.tasks + (check.tasks if check else [])))
    with ctx.progress.task("map chunks", total=len(plan.tasks), unit="chunk") as bar:
        rm = plan.finish(islice(results, len(plan.tasks)), progress=bar.update)
    metrics = {k: float(v) for k, v in rm.stats.items()}
    ctx.timings["build_time_s"] = float(rm.build_time_s or 0.0)  # wall-clock: apart from the results
    # the figures need the grids only: drawn here while the workers run the agreement's IK
    fp = model.footprint_corners_xy()
    for which in ("print", "all"):
        plot_horizontal_slices(rm, list(c.slice_heights_m), ctx.out.path(f"ri_{which}_slices.png"), which=which,
                               footprint_xy=fp, ri_bound=a.ri_bound)
    plot_arm_plane(rm, ctx.out.path("ri_arm_plane.png"), footprint_height_m=float(model.base_size_m[2]),
                   base_length_m=float(model.base_size_m[0]))
    if check is not None:
        with ctx.progress.task("IK agreement", total=1, unit="check") as bar:
            res = check.finish(rm, results)
            bar.advance()
        ctx.out.save_npz("agreement.npz", points=res["points"], ri=res["ri"], ik=res["ik"])
        for k, v in res.items():
            if not isinstance(v, np.ndarray):
                metrics[f"agreement.{k}" if k != "agreement" else "agreement"] = float(v)
        rm.stats.update({"agreement": res["agreement"], "agreement_any": res["agreement_any"]})
    rm.save_dir(ctx.out.dir)
    return metrics


#: Pieces of the agreement check per worker (chosen here: small pieces fill the cores the map's
#: last chunks leave idle; each piece builds its own NozzleIK, ~0.3 s).
AGREEMENT_CHUNKS_PER_WORKER = 4


STAGE = StageDef(
    name="irm", version="6",  # 3: heat maps share their y axis (issue 19); 4-5: RI grids per IK branch class (issue 13); 6: the IK counts in the stats count each set once (they summed the print set once per branch class, and all.* stayed 0)
    config=IrmConfig, run=run,
    inputs={"robot": InputSpec("robot", doc="the assembled robot (robot.json)")}, doc=__doc__,
)
