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

from __future__ import annotations

import math

from pydantic import Field

from armstone.pipeline.stage import InputSpec, StageConfig, StageContext, StageDef
from armstone.pipeline.units import Metres, Radians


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


class IrmConfig(StageConfig):
    """Map settings. Orientations per voxel = directions x yaws (256 all, 200 print by default)."""

    resolution_m: Metres = Field(0.025, gt=0, description="voxel edge, m (the issue: anchors use 5 cm, aim for 2.5)")
    z_min_m: Metres = Field(0.0, description="bottom of the grid above the floor, m (chosen here: the floor, below "
                            "which nothing is printed)")
    n_directions_all: int = Field(32, ge=1, description="nozzle directions of the 'all' set (Fibonacci sphere)")
    n_directions_print: int = Field(25, ge=1, description="nozzle directions of the 'print' set (Fibonacci cap)")
    n_yaw: int = Field(8, ge=1, le=64, description="yaws about the nozzle per direction")
    cone_half_angle_rad: Radians = Field(math.radians(15.0), ge=0, lt=math.pi / 2,
                                         description="the print set: nozzle within this of -z, rad (chosen here: "
                                         "the task is exactly -z, Sec. VI; RI then measures the tilt margin)")
    forward_samples: int = Field(150_000, ge=1, description="joint-space samples that seed the IK")
    seeds_per_target: int = Field(6, ge=1, description="IK seeds per (cell, direction): nearest forward samples")
    random_seeds_per_target: int = Field(6, ge=0, description="further IK seeds per target drawn uniformly in "
                                         "the joint limits (chosen here: finds branches no nearby sample shows)")
    seed_axis_weight_m: Metres = Field(0.1, gt=0, description="seed distance: metres per unit of nozzle-axis "
                                       "difference (chosen here: 0.5 rad of tilt ~ 5 cm)")
    seed_pool_factor: int = Field(4, ge=1, description="nearest forward samples looked at per nearest seed kept "
                                  "(chosen here: 4 x 6 = 24 nearest usually hold every IK branch of a target)")
    seed_spread_rad: Radians = Field(0.5, ge=0, description="nearest seeds are taken from distinct branches first: "
                                     "they must differ by more than this in a joint other than the last, rad "
                                     "(chosen here: as NozzleIK's library seeds; the nearest samples alone are "
                                     "mostly one branch, and beside the base that branch often hits it)")
    shared_seeds: int = Field(4, ge=0, description="further IK seeds per target still short of a base-safe "
                              "solution: branches found for the other directions of its cell (chosen here: a rare "
                              "branch, such as the flipped shoulder that clears the base, found for one direction "
                              "is then tried for all; 4 halves the targets where the map misses a solution)")
    max_solutions: int = Field(8, ge=1, description="distinct IK solutions kept per target for the base check")
    ik_max_iters: int = Field(40, ge=1, description="DLS steps per seed")
    ik_pos_tol_m: Metres = Field(1e-4, gt=0, description="IK position tolerance, m (as NozzleIK)")
    ik_axis_tol_rad: Radians = Field(1e-3, gt=0, description="IK nozzle-axis tolerance, rad (as NozzleIK)")
    ik_damping: float = Field(0.02, gt=0, description="damping of the least-squares step")
    ik_max_step_rad: Radians = Field(0.5, gt=0, description="largest joint change of one step, rad")
    proxy_segments: int = Field(1, ge=1, description="capsules per convex part")
    collision_margin_m: Metres = Field(0.0, ge=0, description="extra clearance in collision checks, m")
    exact_collisions: bool = Field(True, description="settle every contact the capsule proxies report with coal on "
                                   "the convex parts, as placo's own check does (chosen here: the proxies alone are "
                                   "conservative, ~4 % false contacts on random configurations and far more beside "
                                   "the base, which lowered RI there; off: proxies only, a few seconds faster)")
    chunks: int = Field(12, ge=1, description="pieces of work for the process pool (layers interleaved)")
    seed: int = Field(0, description="seed of the forward samples")
    slice_heights_m: list[Metres] = Field([0.0125, 0.0375, 0.15], description="heat-map slice heights above the "
                                          "floor, m (chosen here: the two voxel layers of a 5-layer print, and 15 cm)")
    agreement: AgreementConfig = Field(default_factory=AgreementConfig, description="the check against direct IK")


def run(ctx: StageContext[IrmConfig]) -> dict[str, float]:
    import numpy as np

    from armstone.reach.agreement import ik_agreement
    from armstone.reach.build import MapSettings, build_reachability_map
    from armstone.robot.model import RobotModel
    from armstone.viz.reach_plot import plot_arm_plane, plot_horizontal_slices

    c = ctx.config
    robot_json = ctx.input("robot").path("robot.json")
    model = RobotModel.load(robot_json)
    names = [f for f in MapSettings.__dataclass_fields__ if f in IrmConfig.model_fields]
    settings = MapSettings(**{f: getattr(c, f) for f in names})
    with ctx.progress.task("map chunks", total=c.chunks, unit="chunk") as bar:
        rm = build_reachability_map(model, settings, map_fn=ctx.map, progress=bar.update)
    metrics = {k: float(v) for k, v in rm.stats.items()}
    ctx.timings["build_time_s"] = float(rm.build_time_s or 0.0)  # wall-clock: apart from the results
    a = c.agreement
    if a.n_points > 0:
        with ctx.progress.task("IK agreement", total=1, unit="check") as bar:
            res = ik_agreement(robot_json, rm, n_points=a.n_points, seed=a.seed, ri_bound=a.ri_bound,
                               z_range_m=(a.z_min_m, a.z_max_m),
                               ik_kwargs={"restarts": a.restarts, "candidate_seeds": a.candidate_seeds},
                               chunks=max(ctx.workers, 1) * 2, map_fn=ctx.map)
            bar.advance()
        ctx.out.save_npz("agreement.npz", points=res["points"], ri=res["ri"], ik=res["ik"])
        for k, v in res.items():
            if not isinstance(v, np.ndarray):
                metrics[f"agreement.{k}" if k != "agreement" else "agreement"] = float(v)
        rm.stats.update({"agreement": res["agreement"], "agreement_any": res["agreement_any"]})
    rm.save(ctx.out.path("rm.npz"))
    fp = model.footprint_corners_xy()
    for which in ("print", "all"):
        plot_horizontal_slices(rm, list(c.slice_heights_m), ctx.out.path(f"ri_{which}_slices.png"), which=which,
                               footprint_xy=fp, ri_bound=a.ri_bound)
    plot_arm_plane(rm, ctx.out.path("ri_arm_plane.png"), footprint_height_m=float(model.base_size_m[2]),
                   base_length_m=float(model.base_size_m[0]))
    return metrics


STAGE = StageDef(
    name="irm", version="4", config=IrmConfig, run=run,
    inputs={"robot": InputSpec("robot", doc="the assembled robot (robot.json)")}, doc=__doc__,
)
