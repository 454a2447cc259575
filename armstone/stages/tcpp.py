"""Stage ``tcpp``: a robot-base path per layer that keeps the print reachable and the base off the print.

Task-consistent path planning (paper Sec. IV-A) with OMPL's RRT* over base states
``(x, y, theta, s)``: isValid asks for RI >= ``validity.ri_bound`` at the print point ``p(s)`` and a
footprint free of all material printed before ``(layer, s)``; motions are checked densely. RRT*
runs until a branch reaches the layer's end, then until its graph has doubled. Between layers a
transit drives from the end of one layer to the start of the next through free floor.

Each layer is a checkpointed unit (``layer<L>/``: ``nodes.npz`` :class:`armstone.plan.BasePath`,
``stats.json``, ``path.png``), planned in a process of ``ctx.map`` from ``(seed, layer)`` alone, so
a resumed run gives the same bytes. ``validity.json`` (:class:`armstone.plan.ValiditySpec`) carries
isValid's definition to the smooth and regions stages; ``transits.npz`` holds the transits.

A layer the robot cannot follow stops the stage with the layer and ``s`` where it got stuck, the
reason (reach, collision, or the time limit) and the path of a PNG of the spot.
"""

from typing import Literal

from pydantic import Field, field_validator

from armstone.pipeline.settings_model import config_model, settings_from
from armstone.pipeline.stage import InputSpec, StageConfig, StageContext, StageDef
from armstone.pipeline.units import Metres, Radians
from armstone.plan.tcpp_settings import TcppSettings
from armstone.plan.transit_settings import TransitSettings


class ValidityConfig(StageConfig):
    """isValid(b) (paper Sec. IV-A); smooth and regions reuse it through ``validity.json``."""

    ri_bound: float = Field(0.4, ge=0, le=1, description="smallest RI of the print point seen from the base, print (nozzle-down) set (the authors' planner: 0.4)")
    footprint_margin_m: Metres = Field(0.02, ge=0, description="added to each side of the base box when checking it against printed material, m (chosen here: room for tracking error; the footprint map adds up to its slack_m more, conservatively)")
    footprint_probe_m: Metres = Field(0.0, ge=0, description="collision-only probes: the footprint shifted this far ahead, behind, left and right must be free too, m; 0 = none (the authors' planner: 0.03, TCPPBasic +RRT/Node.m to6FakesAround; chosen here 0: the 2 cm margin already holds the MPC's centimetre base deviations, and the probes shrink the valid set four ways at once)")
    footprint_probe_rad: Radians = Field(0.0, ge=0, description="collision-only probes: the footprint turned by +- this yaw must be free too, rad; 0 = none (the authors' planner: 0.03)")
    footprint_resolution_m: Metres = Field(0.01, gt=0, description="cell side of the footprint map, m (chosen here: the map's default; 6 cm slack at most)")
    footprint_yaw_bins: int = Field(90, ge=1, description="heading bins of the footprint map over [0, pi) (chosen here: 2 deg bins, the map's default)")
    motion_resolution_m: Metres = Field(0.02, gt=0, description="dense motion checks: largest step in base position and in s between checked states, m (chosen here: below the 2.5 cm voxel of the reachability map)")
    motion_resolution_rad: Radians = Field(0.02, gt=0, description="dense motion checks: largest yaw step, rad (chosen here: moves a footprint corner 1 cm)")
    anchor_smoothing_m: Metres = Field(0.25, gt=0, description="Gaussian std, in s, of the anchor line the planning chart follows, m (chosen here: several zig-zags of the 6 cm infill band)")
    track_step_m: Metres = Field(0.0025, gt=0, description="spacing of the p(s) lookup table, m (chosen here: the task's 2.5 mm sampling, paper Sec. VI)")
    reach_extent_m: Metres = Field(1.5, gt=0, description="half-width of the square around the base searched for reachable print points, m (chosen here: beyond the xArm6's 0.7 m reach from a mount at the base's front)")
    reach_step_m: Metres = Field(0.01, gt=0, description="grid step of that search, m (chosen here)")
    footprint_check: Literal["rectangle", "perimeter"] = Field("rectangle", description="how the base is checked against earlier material: 'rectangle', the whole base box grown by the margin (chosen here: the base's belly is not assumed to clear anything); 'perimeter', only points on that box's outline, so the base may straddle beads it clears (the authors' planner: TCPPBasic +RRT/AsRobot.m rcp, points on the box outline, checked by +RRT/Scene.m isInCollision)")
    footprint_spacing_m: Metres = Field(0.03, gt=0, description="'perimeter' only: largest spacing of the outline points, m (the authors' planner: res = 0.03, TCPPBasic +RRT/AsRobot.m)")
    base_clearance_m: Metres = Field(0.1005, gt=0, description="'perimeter' only: height of the base's belly above the floor; a print taller than this is refused, m (the authors' description: ground_clearance = 0.012 + 0.025/2 + 0.152/2, JuliusSustarevas/ArmStone as_description/urdf/base/chasis.params.xacro, the bottom of the chassis box)")
    branch: str = Field("home", description="IK branch class the robot prints in, whose RI counts: a class of armstone.robot.branches (front-up, front-down, back-up, back-down: shoulder and elbow), 'home' (the class of the robot's q_home, elbow up and facing the print for the default robot) or 'any' (a voxel counts if any branch reaches it). Chosen here: 'home', because the MPC cannot switch branch within a layer, so an RI reached only by another branch is unusable; the authors' planner has no branch information (TCPPBasic)")

    @field_validator("branch")
    @classmethod
    def _known_branch(cls, v: str) -> str:
        from armstone.robot.branch_names import BRANCH_NAMES

        if v not in ("home", "any", *BRANCH_NAMES):
            raise ValueError(f"unknown branch {v!r}: use 'home', 'any' or one of {', '.join(BRANCH_NAMES)}")
        return v


#: RRT* (armstone.plan.tcpp_settings.TcppSettings documents each key, with its source).
PlannerConfig = config_model(TcppSettings, "PlannerConfig", __name__,
                             doc="RRT* in OMPL over the chart s x q x psi (see armstone.plan.space).")
#: The transits (armstone.plan.transit_settings.TransitSettings); their motion-check steps are validity's.
TransitConfig = config_model(TransitSettings, "TransitConfig", __name__,
                             doc="The drive between layers: SE(2), the print so far as obstacle.",
                             exclude=("resolution_m", "resolution_rad"))


class ChecksConfig(StageConfig):
    """The dense check of each finished path."""

    clearance_step_m: Metres = Field(0.2, gt=0, description="exact clearance to printed material is measured at states this far apart in s and base position, m (chosen here: the exact query costs milliseconds a pose; contact itself is checked at every motion-check state)")
    clearance_max_m: Metres = Field(0.3, gt=0, description="clearance is reported up to this cap, m (chosen here)")


class PlotConfig(StageConfig):
    enabled: bool = Field(True, description="write layer<L>/path.png")
    dpi: int = Field(120, ge=30, description="PNG resolution")


class TcppConfig(StageConfig):
    """Task-consistent base path planning per layer."""

    seed: int = Field(0, ge=0, description="seed of every random draw (per layer: (seed, layer))")
    validity: ValidityConfig = ValidityConfig()
    planner: PlannerConfig = PlannerConfig()
    transit: TransitConfig = TransitConfig()
    checks: ChecksConfig = ChecksConfig()
    plot: PlotConfig = PlotConfig()


def validity_spec(cfg: ValidityConfig):
    from armstone.plan.problem import ValiditySpec

    return ValiditySpec(
        ri_bound=cfg.ri_bound, footprint_margin_m=cfg.footprint_margin_m,
        footprint_resolution_m=cfg.footprint_resolution_m, footprint_yaw_bins=cfg.footprint_yaw_bins,
        resolution_m=cfg.motion_resolution_m, resolution_rad=cfg.motion_resolution_rad,
        track_step_m=cfg.track_step_m, anchor_smoothing_m=cfg.anchor_smoothing_m,
        reach_extent_m=cfg.reach_extent_m, reach_step_m=cfg.reach_step_m, branch=cfg.branch,
        footprint_probe_m=cfg.footprint_probe_m, footprint_probe_rad=cfg.footprint_probe_rad,
        footprint_check=cfg.footprint_check, footprint_spacing_m=cfg.footprint_spacing_m,
        base_clearance_m=cfg.base_clearance_m,
    )


def _input_dirs(ctx: StageContext) -> dict[str, str]:
    """The checked folders of the task, irm and robot inputs, which planning reads."""
    return {name: str(ctx.input(name).checked_dir()) for name in ("task", "irm", "robot")}


def _raise_stuck(diagnostics, exc, task, model, dpi: int):
    """Draw the spot where planning got stuck and raise the error with the picture's path."""
    from armstone.errors import InputError
    from armstone.viz.plan_plot import plot_stuck

    layer = task.layers[exc.layer]
    png = diagnostics / f"{task.name}-layer{exc.layer}-s{exc.s_m:.3f}-{exc.reason}.png"
    plot_stuck(png, exc.layer, exc.s_m, exc.reason, exc.point_xyz, layer.xyz_m, layer.s_m,
               [task.layers[j].xyz_m[:, :2] for j in range(exc.layer)], exc.samples, exc.flags,
               footprint_m=(float(model.base_size_m[0]), float(model.base_size_m[1])), dpi=dpi)
    raise InputError(f"task {task.name!r}: {exc.message} Picture of the spot: {png}") from exc


def _plan_job(job: dict):
    """Plan one layer (in a ``ctx.map`` worker): ``("ok", BasePath, checks)`` or ``("stuck", PlanningStuck)``."""
    from armstone.plan.diagnose import PlanningStuck
    from armstone.plan.problem import path_checks
    from armstone.plan.tcpp import plan_layer

    spec = job["spec"]
    problem = _load(job["paths"], spec).problems([job["layer"]])[job["layer"]]
    checker = problem.checker(spec.resolution_m, spec.resolution_rad)
    try:
        path = plan_layer(problem, checker, job["planner"], job["seed"])
    except PlanningStuck as exc:
        return ("stuck", exc)
    checks = path_checks(path.nodes, problem, checker, job["clearance_step_m"], job["clearance_max_m"])
    return ("ok", path, checks)


def _load(dirs: dict[str, str], spec):
    from armstone.plan.inputs import load_inputs_cached

    return load_inputs_cached(dirs["task"], dirs["irm"], dirs["robot"], spec)


def run(ctx: StageContext[TcppConfig]) -> dict[str, float]:
    from armstone.plan.path import BasePath
    from armstone.viz.plan_plot import plot_layer_of_task

    cfg = ctx.config
    spec = validity_spec(cfg.validity)
    paths = _input_dirs(ctx)
    # Files, mount, reach at every layer's height and a print point without any valid base pose
    # are all found here, before any planning.
    inputs = _load(paths, spec)
    task, model = inputs.task, inputs.model
    planner = settings_from(TcppSettings, cfg.planner)
    _precheck(ctx, cfg, inputs, planner)
    jobs = [
        {"paths": paths, "spec": spec, "layer": L, "seed": cfg.seed, "planner": planner,
         "clearance_step_m": cfg.checks.clearance_step_m, "clearance_max_m": cfg.checks.clearance_max_m}
        for L in range(task.n_layers)
    ]
    timings: dict[str, float] = {}
    with ctx.progress.task("layers", total=task.n_layers, unit="layer") as bar:
        todo = [j for j in jobs if not ctx.units[f"layer{j['layer']}"].done]
        bar.advance(task.n_layers - len(todo))
        step = max(1, ctx.workers)
        # in batches of `workers`, so that each finished layer is committed before the next batch
        for k in range(0, len(todo), step):
            batch = todo[k : k + step]
            for job, result in zip(batch, ctx.map(_plan_job, batch)):
                L = job["layer"]
                if result[0] == "stuck":
                    _raise_stuck(ctx.diagnostics, result[1], task, model, cfg.plot.dpi)
                _, path, checks = result
                unit = ctx.units[f"layer{L}"]
                path.save(unit.path(BasePath.FILE))
                m = {**path.stats, **checks}
                unit.save_json("stats.json", m)
                if cfg.plot.enabled:
                    plot_layer_of_task(unit.path("path.png"), task, L, path.nodes, None, None, None,
                                       model.base_size_m, cfg.plot.dpi)
                unit.commit(metrics=m, timings=path.timings)
                ctx.log.info("layer %d: %d nodes, first solution after %.2f s, planning %.2f s", L,
                             len(path.nodes), path.timings["time_to_first_s"], path.timings["planning_time_s"])
                bar.advance()
    metrics: dict[str, float] = {}
    layer_paths = {}
    for L in range(task.n_layers):
        unit = ctx.units[f"layer{L}"]
        layer_paths[L] = BasePath.load(unit.path(BasePath.FILE))
        metrics.update({f"layer{L}.{k}": float(v) for k, v in unit.metrics.items()})
        timings.update({f"layer{L}.{k}": float(v) for k, v in unit.timings.items()})  # reused layers' too
    transits = _transits(cfg, inputs, layer_paths)
    transits.save_dir(ctx.out.dir)
    spec.save_dir(ctx.out.dir)
    for t in transits.items:
        metrics.update({f"transit{t.from_layer}.{k}": float(v) for k, v in t.stats.items()})
        timings.update({f"transit{t.from_layer}.{k}": float(v) for k, v in t.timings.items()})
    metrics["layers_planned"] = float(sum(metrics[f"layer{L}.success"] for L in range(task.n_layers)))
    # Wall-clock figures, kept with each layer's checkpoint: in the run's metrics, never in the
    # artifact's files.
    timings["planning_time_s"] = float(sum(v for k, v in timings.items() if k.endswith(".planning_time_s")))
    ctx.timings.update(timings)
    return metrics


def _precheck(ctx: StageContext, cfg: TcppConfig, inputs, settings) -> None:
    """Every layer still to plan: a print point without any valid base pose stops the stage now."""
    import numpy as np

    from armstone.plan.diagnose import PlanningStuck, find_stuck

    problems = inputs.problems([L for L in range(inputs.task.n_layers) if not ctx.units[f"layer{L}"].done])
    for L, p in problems.items():
        rng = np.random.default_rng(np.random.SeedSequence([cfg.seed, L, 0xC4EC]))
        try:
            find_stuck(L, p.track, p.bounds, p.validity, settings, inputs.spec.resolution_m, rng, mode="precheck")
        except PlanningStuck as exc:
            _raise_stuck(ctx.diagnostics, exc, inputs.task, inputs.model, cfg.plot.dpi)


def _transits(cfg: TcppConfig, inputs, layer_paths):
    from armstone.plan.path import Transits
    from armstone.plan.tcpp import seeds_for
    from armstone.plan.transit import FootprintClear, plan_transit
    from armstone.task import order

    spec = inputs.spec
    settings = settings_from(TransitSettings, cfg.transit, resolution_m=spec.resolution_m,
                             resolution_rad=spec.resolution_rad)
    lo, hi = inputs.task.bounds_m()[:, :2]
    items = []
    for L in range(inputs.task.n_layers - 1):
        ompl_seed, rng = seeds_for(cfg.seed, 10_000 + L)
        validity = FootprintClear(inputs.footprint, order(L + 1, 0.0))
        start, goal = layer_paths[L].nodes[-1, :3], layer_paths[L + 1].nodes[0, :3]
        items.append(plan_transit(L, start, goal, validity, lo, hi, settings, ompl_seed, rng))
    return Transits(items)


STAGE = StageDef(
    name="tcpp",
    version="2",  # 2: path.png no longer promises a feasible region it does not draw (issue 19)
    config=TcppConfig,
    run=run,
    inputs={
        "task": InputSpec("slice", doc="the print task and its printed volume (task.npz, volume.npz)"),
        "irm": InputSpec("irm", doc="the reachability map (rm.npz)"),
        "robot": InputSpec("robot", doc="the assembled robot (robot.json: base footprint)"),
    },
    doc=__doc__,
)
