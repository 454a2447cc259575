"""Stage ``simulate``: print the selected layers in closed loop on a simulated Armstone.

The whole-body MPC (``mpc:`` block) runs at 30 Hz on the localisation estimate and its policy at
100 Hz; the plant is the robot's URDF in pybullet with the paper's hardware error sources, each a
block under ``errors:`` that can be switched off (paper Sec. II-C, V, VI-B). Each layer starts from
its planned base start pose with the arm on the first print point, and is a checkpointed unit; the
bead it actually lays (the true nozzle path) is the obstacle of the layers after it. A layer of the
task that this run does not simulate counts as printed exactly as planned.

Files per layer ``L``: ``layer<L>/trace.npz`` (:class:`armstone.sim.SimTrace`, 100 Hz),
``layer<L>/bead.npz`` (:class:`armstone.sim.DepositedBead`), ``layer<L>/log.mcap`` (Foxglove: official
``foxglove.*`` protobuf schemas, the arm drawn from the URDF, layers one after another on one
timeline from ``log.start_time_utc``),
``layer<L>/commands.csv`` (the commanded velocities at 100 Hz), and the wall-clock sidecar
``layer<L>/timings.npz`` (each MPC solve's wall time): every other file is the same for the same
config, whether the run was interrupted and resumed or not. Wall-clock metrics (solve times,
wall and real-time factors, write times) are kept with each layer's checkpoint, so a resumed run
reports them for the layers it reused. The robot senses and acts late
(``delay:``, about 50-60 ms by default) and the MPC predicts over it (``mpc.delay_compensation``).
The layers run at once on the engine's workers (``ctx.map``: each takes nothing from the others);
their files are written and committed in layer order by this process, off the simulation's loop,
which only fills preallocated arrays. The last layers simulated at once (one per worker) end at
about the same time: their files, memo copies and metrics are made on the workers at once (each
from the beads before it, known from the traces) and come back as bytes that this process writes
and commits, in layer order too; the robot's clearance capsules are made once a run. The trace's poses, commands and barriers are float32
(:data:`armstone.sim.trace.FLOAT32`), poses and commands on a 2^-20 grid (:data:`armstone.sim.trace.GRID`),
the trace's poses and commands stored as int32 differences of their grid steps
(:mod:`armstone.io.grid_delta`, trace/7), trace and timings deflated at level 1
(:func:`armstone.io.artifact_files.save_npz_deflate`), the bead's float columns as byte planes
(:mod:`armstone.io.byte_planes`, bead/2) deflated too, all plain ``.npz``; the log's doubles are on the same grid. A layer that diverges
is a result, not a failure: it stops there, its files hold what it did up to then, its metrics
say ``diverged = 1`` and ``diverged_t_s``, the next layers run, and evaluate and report measure
it; a pipeline that wants to fail on it says so (``require: ["layer*.diverged == 0"]``).
Faults (``faults:``, ``configs/sim/faults/*.yaml``; none by default) are injected into their
layers, detected, and recovered from by re-planning the rest of the layer with the plan's inputs
(the optional ``irm`` input and the smooth input's ``validity.json``; :mod:`armstone.sim.recovery`);
a faulted layer's metrics add ``faults``, ``fault_stops``, ``recoveries``, ``detected_after_s``,
``seam_s_m``, ``ee_before_mm``, ``ee_after_mm`` and ``extruding_outside_region_share``.
``retime:`` (off by default) slows each layer's reference where its path turns
(:func:`armstone.sim.retimed.retimed_reference`, the speed profile of :mod:`armstone.plan.retime`)
before anything else sees it; the trace's meta records it and the extruder's fixed flow follows it.
Each layer's simulation is also kept in the store's memo under a key of what its closed loop is
handed (:mod:`armstone.stages.simulate_memo`): a run whose config differs from an earlier one only
in what does not reach a layer's loop (another layer's faults, the log) does not simulate that
layer again, and makes its files and metrics from the stored result, the same bytes as simulating
it; the log says which layers were reused.
"""

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal

from pydantic import Field, field_validator

from armstone.control.delay_settings import BaseMeasurementDelays, DelaySettings
from armstone.io.run_clock import DEFAULT_RUN_START_UTC
from armstone.pipeline.settings_model import config_model, settings_from
from armstone.pipeline.stage import InputSpec, StageConfig, StageContext, StageDef
from armstone.sim.plant_settings import (ArmSag, BreakawayFriction, DriveLag, DriveLayout, DriveParams, JitterParams,
                                         ServoParams, WheelSlip)
from armstone.sim.extruder_settings import ExtruderSettings
from armstone.plan.retime_settings import RetimeSettings
from armstone.sim.localisation_settings import ExternalTrackingSettings, LocalisationSettings, SlamSettings
from armstone.pipeline.units import Hertz, Metres, Radians, Seconds
from armstone.stages.faults_config import FaultsConfig
from armstone.stages.mpc_config import MPCConfig

if TYPE_CHECKING:  # the layer's run loads when the stage runs, not with its config
    from armstone.sim.layer_run import LayerRunSettings


#: The plant's error sources and the arm's servo: each block is derived from the domain dataclass that
#: holds its defaults, units, bounds and their sources (armstone.settings).
FrictionConfig = config_model(BreakawayFriction, "FrictionConfig", __name__, doc=BreakawayFriction.__doc__.split("\n\n")[0])
SlipConfig = config_model(WheelSlip, "SlipConfig", __name__, doc=WheelSlip.__doc__.split("\n\n")[0])
SagConfig = config_model(ArmSag, "SagConfig", __name__, doc=ArmSag.__doc__.split("\n\n")[0])
JitterConfig = config_model(JitterParams, "JitterConfig", __name__, doc=JitterParams.__doc__.split("\n\n")[0])
ServoConfig = config_model(ServoParams, "ServoConfig", __name__)
DriveLagConfig = config_model(DriveLag, "DriveLagConfig", __name__, doc=DriveLag.__doc__)
ExtruderConfig = config_model(ExtruderSettings, "ExtruderConfig", __name__, doc=ExtruderSettings.__doc__)
RetimeConfig = config_model(RetimeSettings, "RetimeConfig", __name__, doc=RetimeSettings.__doc__.split("\n\n")[0])


class ErrorsConfig(StageConfig):
    """Plant error sources; ``configs/sim/ideal.yaml`` switches every one off."""

    friction: FrictionConfig = FrictionConfig()
    slip: SlipConfig = SlipConfig()
    drive_lag: DriveLagConfig = DriveLagConfig()
    sag: SagConfig = SagConfig()
    jitter: JitterConfig = JitterConfig()


DriveConfig = config_model(DriveLayout, "DriveConfig", __name__, doc=DriveLayout.__doc__)
ExternalConfig = config_model(ExternalTrackingSettings, "ExternalConfig", __name__)
SlamConfig = config_model(SlamSettings, "SlamConfig", __name__)
#: What the controller is told (armstone.sim.localisation_settings documents each key, with its source).
LocalisationConfig = config_model(
    LocalisationSettings, "LocalisationConfig", __name__, exclude=("external", "slam"),
    extra={"external": (ExternalConfig, Field(default_factory=ExternalConfig,
                                              description=ExternalTrackingSettings.__doc__)),
           "slam": (SlamConfig, Field(default_factory=SlamConfig, description=SlamSettings.__doc__))},
)


def localisation_settings(cfg) -> LocalisationSettings:
    """The domain's localisation from the ``localisation:`` block."""
    return settings_from(LocalisationSettings, cfg, external=settings_from(ExternalTrackingSettings, cfg.external),
                         slam=settings_from(SlamSettings, cfg.slam))


BaseMeasurementDelayConfig = config_model(BaseMeasurementDelays, "BaseMeasurementDelayConfig", __name__)
#: The delays (armstone.control.delay_settings.DelaySettings documents each, with its source).
DelayConfig = config_model(
    DelaySettings, "DelayConfig", __name__, exclude=("base_measurement_s",),
    extra={"base_measurement_s": (BaseMeasurementDelayConfig, Field(default_factory=BaseMeasurementDelayConfig,
                                  description=BaseMeasurementDelays.__doc__))},
)


def delay_settings(cfg) -> DelaySettings:
    """The domain's delays from the ``delay:`` block."""
    return settings_from(DelaySettings, cfg, base_measurement_s=settings_from(BaseMeasurementDelays,
                                                                               cfg.base_measurement_s))


class LogConfig(StageConfig):
    """The MCAP log and the command CSV."""

    mcap: bool = Field(True, description="write layer<L>/log.mcap")
    csv: bool = Field(True, description="write layer<L>/commands.csv")
    transform_rate_hz: Hertz = Field(25.0, ge=0, description="/tf rate, Hz (chosen here: a visualisation rate, "
                                     "every 4th 100 Hz tick so the frames come a steady 40 ms apart; at 100 Hz the "
                                     "arm's 13 frames a tick were most of the log: smoke's logs scaled to the "
                                     "bowtie's 8,655 s were 471 MB, 170 MB with /tf at 25 Hz, /errors at 50 Hz "
                                     "and float32 values; trace.npz keeps every tick)")
    plot_rate_hz: Hertz = Field(25.0, ge=0, description="/errors rate, Hz (chosen here: every 4th tick, with /tf, "
                                "40 ms apart: its 12.5 Hz Nyquist covers the 1-10 Hz band of the arm's jitter and the "
                                "base's stick-slip; 50 Hz cost a bowtie layer's log 2.6 MB more; the metrics and "
                                "trace.npz use every tick)")
    state_rate_hz: Hertz = Field(20.0, ge=0, description="/state rate (joints, commands), Hz (chosen here: enough to plot them; every 100 Hz command is in commands.csv, and half a million messages a layer would dominate writing the log)")
    scene_rate_hz: Hertz = Field(1.0, ge=0, description="/scene/bead updates a second (chosen here: each adds the bead laid since the last)")
    scene_point_spacing_m: Metres = Field(0.005, ge=0, description="spacing of the static paths' points, m (chosen here: twice the task's 2.5 mm sampling)")
    compression: Literal["zstd", "lz4", "none"] = Field("zstd", description="MCAP chunk compression")
    start_time_utc: str = Field(DEFAULT_RUN_START_UTC, description="when the first simulated layer starts on the "
                                "logs' timeline, ISO 8601 UTC; each layer starts a tick after the previous one ended "
                                "(chosen here: a fixed instant, so the same config gives the same files; set it to "
                                "when the print ran)")
    robot: bool = Field(True, description="draw the robot in the log: its URDF on /robot_description, a frame per "
                        "link on /tf and its meshes in /scene/robot (about 1 MB a layer)")

    @field_validator("start_time_utc")
    @classmethod
    def _iso(cls, v: str) -> str:
        from armstone.io.run_clock import run_start_ns

        run_start_ns(v)
        return v


class SimulateConfig(StageConfig):
    """Closed-loop simulation of the selected layers."""

    seed: int = Field(0, description="seed of every random draw (per layer: (seed, layer))")
    layers: list[int] | None = Field(None, description="0-based layers to simulate, in order; default: all (paper Table I: 0-2 in each mode, 3-4 hybrid)")
    mpc_rate_hz: Hertz = Field(30.0, gt=0, description="MPC solves a second, Hz (paper Sec. III-B)")
    max_ee_error_m: Metres = Field(0.15, gt=0, description="stop a layer as diverged beyond this true EE error, m (chosen here: above the 0.1 m the paper saw with SLAM, Fig. 9)")
    q_start: list[float] | None = Field(None, description="arm start configuration, rad; default: IK onto each layer's first print point")
    start_ik_seeds: int = Field(192, ge=1, description="IK seeds tried for the start configuration (chosen here: the irm agreement check's setting; 48 missed the only collision-free branch beside the base at the start of bowtie layer 4)")
    start_ik_restarts: int = Field(16, ge=0, description="IK random restarts for the start configuration (chosen here: as the irm agreement check)")
    start_branch: str = Field("plan", description="IK branch class of the start configuration: 'plan' (the class the base path was planned for, the smooth stage's validity.json), a class of armstone.robot.branches, or 'any' (chosen here: 'plan', since the MPC cannot change class while a layer prints)")
    contact_rate_hz: Hertz = Field(10.0, gt=0, description="rate of the base-footprint contact check against printed beads, Hz (chosen here)")
    mpc: MPCConfig = MPCConfig()
    errors: ErrorsConfig = ErrorsConfig()
    drive: DriveConfig = DriveConfig()
    servo: ServoConfig = ServoConfig()
    localisation: LocalisationConfig = LocalisationConfig()
    delay: DelayConfig = DelayConfig()
    log: LogConfig = LogConfig()
    faults: FaultsConfig = FaultsConfig()
    extruder: ExtruderConfig = ExtruderConfig()
    retime: RetimeConfig = RetimeConfig()


def _layer_reference(task, smooth, regions, L: int):
    """The layer's print path with its base reference and regions, from the input artifacts."""
    from armstone.errors import InputError
    from armstone.plan.reference import BaseReference
    from armstone.plan.regions import FeasibleRegions
    from armstone.sim.session import LayerReference

    if not BaseReference.has_layer(smooth.dir, L):
        raise InputError(f"{smooth!r} has no base reference for layer {L} "
                         f"({BaseReference.layer_path('', L)})", key="layers")
    base = BaseReference.load_layer(smooth.checked_dir(), L)
    reg_t = reg_lo = reg_hi = None
    if regions is not None:
        if not FeasibleRegions.has_layer(regions.dir, L):
            raise InputError(f"{regions!r} has no feasible regions for layer {L} "
                             f"({FeasibleRegions.layer_path('', L)})", key="layers")
        reg = FeasibleRegions.load_layer(regions.checked_dir(), L)
        reg_t, reg_lo, reg_hi = reg.t_s, reg.r_minus, reg.r_plus
    layer = task.layers[L]
    return LayerReference(L, layer.t_s, layer.s_m, layer.xyz_m, layer.quat_wxyz, layer.extruding,
                          base.t_s, base.xyyaw, reg_t, reg_lo, reg_hi)


def _start_branch(cfg: SimulateConfig, model, smooth) -> str | None:
    """The class the start IK must stay in (None: any), from ``start_branch`` and the plan's spec."""
    from armstone.errors import InputError
    from armstone.plan.inputs import resolve_branch
    from armstone.plan.problem import ValiditySpec

    want = cfg.start_branch
    if want == "plan":
        want = ValiditySpec.load_dir(smooth.checked_dir()).branch if smooth.exists(ValiditySpec.FILE) else "any"
    try:
        return resolve_branch(want, model)
    except ValueError as exc:
        raise InputError(str(exc), key="start_branch") from exc


def _run_settings(cfg: SimulateConfig, start_branch: str | None) -> "LayerRunSettings":
    """The domain's settings of every layer's closed loop, from the config (``start_branch``: the
    IK branch class of the start configuration, resolved against the plan)."""
    from armstone.sim.layer_run import LayerRunSettings

    e = cfg.errors
    lag = e.drive_lag.response_time_s if e.drive_lag.enabled else 0.0
    servo = settings_from(ServoParams, cfg.servo)
    return LayerRunSettings(
        seed=cfg.seed,
        drive=DriveParams(cfg.drive.rate_hz, cfg.drive.wheel_radius_m, cfg.drive.half_length_m,
                          cfg.drive.half_width_m, lag),
        servo=servo, friction=settings_from(BreakawayFriction, e.friction), slip=settings_from(WheelSlip, e.slip),
        sag=settings_from(ArmSag, e.sag), jitter=settings_from(JitterParams, e.jitter),
        localisation=localisation_settings(cfg.localisation),
        latency=delay_settings(cfg.delay).latency(cfg.localisation.kind, 1.0 / servo.rate_hz),
        compute_measured=cfg.delay.compute == "measured",
        mpc=cfg.mpc.to_settings(), mpc_rate_hz=cfg.mpc_rate_hz, max_ee_error_m=cfg.max_ee_error_m,
        q_start=cfg.q_start, start_ik_seeds=cfg.start_ik_seeds, start_ik_restarts=cfg.start_ik_restarts,
        start_branch=start_branch, error_sources=tuple(name for name, block in e if block.enabled),
        # the plan's nozzle speed a dead time ahead, recorded for the extruder's coupled_plan flow
        planned_speed_ahead_s=cfg.extruder.delay_s if cfg.extruder.enabled else None,
        retime=settings_from(RetimeSettings, cfg.retime) if cfg.retime.enabled else None,
    )


@dataclass(frozen=True)
class _LayerJob:
    """What a worker needs to simulate one layer (it pickles: a process pool or Ray runs it)."""

    run: "LayerRunSettings"
    model: Any
    ref: Any


def _simulate_layer(job: _LayerJob, on_progress=None, live=None, start_ns: int = 0):
    from armstone.sim.layer_run import simulate_layer

    return simulate_layer(job.run, job.model, job.ref, on_progress, live, start_ns)


@dataclass(frozen=True)
class _FilesJob:
    """What a worker needs to write one simulated layer's files, its memo copy (``memo``) and its
    metrics (it pickles): all of it is known once the layers before it are simulated."""

    cfg: SimulateConfig
    trace: Any
    diverged: tuple[float, str] | None
    ref: Any
    model: Any
    task: Any
    earlier: list[Any]
    start_ns: int
    robot: Any
    memo: bool
    capsules: Any = None


class _Folder:
    """Where :func:`_save_layer` writes when not into a unit: ``path(name)`` under ``dir``."""

    def __init__(self, directory) -> None:
        self.dir = directory

    def path(self, name: str):
        p = self.dir / name
        p.parent.mkdir(parents=True, exist_ok=True)
        return p

    def files(self) -> dict[str, bytes]:
        return {p.relative_to(self.dir).as_posix(): p.read_bytes() for p in sorted(self.dir.rglob("*")) if p.is_file()}


def _layer_files(job: _FilesJob) -> tuple[dict[str, bytes], dict[str, bytes] | None, dict[str, float],
                                           dict[str, float]]:
    """A worker's side of the run's tail: the layer's files (name -> bytes), its memo copy's files (or
    None), its metrics and its wall-clock timings, made by the same calls as in the stage's process
    (:func:`_save_layer`, :func:`armstone.sim.trace_exact.save_result`) in a folder of this worker's
    own; the stage writes the bytes into the layer's unit and commits it (a worker need not see the
    store)."""
    import tempfile
    import time
    from concurrent.futures import ThreadPoolExecutor
    from pathlib import Path

    from armstone.sim.trace_exact import save_result

    def memo_copy(folder: _Folder) -> float:
        t0 = time.perf_counter()
        save_result(folder.dir, job.trace, job.diverged)
        return time.perf_counter() - t0

    with tempfile.TemporaryDirectory(prefix="armstone-layer-") as d:
        out, memo_out = _Folder(Path(d) / "unit"), _Folder(Path(d) / "memo")
        with ThreadPoolExecutor(max_workers=1, thread_name_prefix="memo-writer") as writer:
            memo_write = writer.submit(memo_copy, memo_out) if job.memo else None
            unit_metrics, walls = _save_layer(job.cfg, out, job.trace, job.ref, job.model, job.task, job.earlier,
                                              job.start_ns, job.robot, job.capsules)
            if memo_write is not None:
                walls["write_memo_s"] = memo_write.result()
        return out.files(), memo_out.files() if job.memo else None, unit_metrics, walls


def _save_layer(cfg: SimulateConfig, unit, trace, ref, model, task, earlier, start_ns: int,
                robot, capsules=None) -> tuple[dict[str, float], dict[str, float]]:
    """Write the layer's files into ``unit``; its metrics and its wall-clock timings (not committed here);
    ``capsules``: the robot's clearance capsules, if made already."""
    from concurrent.futures import ThreadPoolExecutor

    from armstone.sim.bead import DepositedBead
    from armstone.sim.layer_log import LogRates
    from armstone.sim.layer_run import finish_results, layer_measures
    from armstone.sim.session import write_layer_files
    from armstone.sim.trace import SimTrace

    lg = cfg.log
    rates = LogRates(lg.transform_rate_hz, lg.plot_rate_hz, lg.scene_rate_hz, lg.scene_point_spacing_m, lg.compression,
                     lg.state_rate_hz)
    extruder = settings_from(ExtruderSettings, cfg.extruder)
    with ThreadPoolExecutor(max_workers=1, thread_name_prefix="layer-files") as pool:
        # The files on a thread (their deflate lets go of the GIL), the metrics here (so do the
        # clearance's k-d tree queries).
        files = pool.submit(
            write_layer_files, trace, ref, trace_path=unit.path(SimTrace.FILE), bead_path=unit.path(DepositedBead.FILE),
            log_path=unit.path("log.mcap") if lg.mcap else None,
            commands_path=unit.path("commands.csv") if lg.csv else None,
            rates=rates, earlier=earlier, base_size_m=model.base_size_m, bead_width_m=task.bead_width_m,
            timings_path=unit.path(SimTrace.TIMINGS_FILE), start_ns=start_ns, robot=robot)
        measures = layer_measures(trace, ref, model, task, earlier, cfg.contact_rate_hz,
                                  extruder if extruder.enabled else None, capsules)
        timings = files.result()
    return finish_results(trace, measures, timings)


def run(ctx: StageContext[SimulateConfig]) -> dict[str, float]:
    import contextlib

    import numpy as np

    from armstone.errors import InputError
    from armstone.io.run_clock import next_layer_start_ns, run_start_ns
    from armstone.robot.model import RobotModel
    from armstone.sim.bead import DepositedBead
    from armstone.sim.layer_run import planned_bead
    from armstone.sim.print_clearance import clearance_capsules
    from armstone.stages.simulate_memo import memo_commit, memo_load, memo_store
    from armstone.task.print_task import PrintTask

    cfg = ctx.config
    task = PrintTask.load_dir(ctx.input("task").checked_dir())
    model = RobotModel.load_dir(ctx.input("robot").checked_dir())
    layers = list(range(task.n_layers)) if cfg.layers is None else list(cfg.layers)
    bad = [L for L in layers if not 0 <= L < task.n_layers]
    if bad or len(set(layers)) != len(layers) or layers != sorted(layers):
        raise InputError(f"layers must be distinct, increasing 0-based indices below {task.n_layers}; got {layers}",
                         key="layers")
    settings = cfg.mpc.to_settings()
    regions = ctx.inputs.get("regions")
    if settings.uses_base_regions and regions is None:
        raise InputError(f"mpc mode {settings.mode!r} needs feasible regions: wire a 'regions' input",
                         key="mpc")
    refs = {L: _layer_reference(task, ctx.input("smooth"), regions, L) for L in layers}
    retime = settings_from(RetimeSettings, cfg.retime)
    if retime.enabled:
        from armstone.sim.retimed import retimed_reference

        refs = {L: retimed_reference(r, retime)[0] for L, r in refs.items()}
    if settings.print_clearance:
        from dataclasses import replace

        from armstone.sim.print_heights import print_height_map

        refs = {L: replace(r, print_heights=print_height_map(task, L, settings.print_height_cell_m))
                for L, r in refs.items()}
    if settings.uses_base_regions and settings.region_form == "abs":
        lopsided = [L for L, r in refs.items() if not np.array_equal(r.region_r_minus, r.region_r_plus)]
        if lopsided:
            raise InputError(f"mpc.region_form 'abs' (Eq. 8's sigma (r - |e|)) needs symmetric regions, but those of "
                             f"layers {lopsided} are asymmetric: set regions.shape: symmetric, or mpc.region_form: "
                             f"two_sided", key="mpc.region_form")
    start_branch = _start_branch(cfg, model, ctx.input("smooth")) if cfg.q_start is None else None
    run_settings = _run_settings(cfg, start_branch)
    if cfg.faults.events:
        from dataclasses import replace

        from armstone.stages.faults_config import fault_run, replan_source

        run_settings = replace(run_settings, faults=fault_run(cfg.faults),
                               replan=replan_source(cfg.faults, ctx, cfg.seed, layers))
    beads: dict[int, DepositedBead] = {}
    metrics: dict[str, float] = {}
    # One timeline for the run: each layer starts a tick after the previous one's last sample.
    start_ns = run_start_ns(cfg.log.start_time_utc)
    robot = None
    if cfg.log.mcap and cfg.log.robot:
        from armstone.sim.log_robot import robot_for_log

        robot = robot_for_log(model.urdf_path, model.joint_names, [model.package_dir])
    live = _live_view(cfg, model, task, robot, ctx.log)
    span = {L: float(refs[L].t_s[-1] - refs[L].t_s[0]) for L in layers}
    todo = [L for L in layers if not ctx.units[f"layer{L}"].done]
    memo = _memo_entries(ctx, run_settings, refs, layers, todo)
    hits = [L for L in todo if L in memo and memo[L].done]
    if hits:
        ctx.log.info("layers %s: simulation reused from the memo (the same closed-loop inputs as an earlier run)",
                     ", ".join(str(L) for L in hits))
    simulated = [L for L in todo if L not in hits]
    jobs = [_LayerJob(run_settings, model, refs[L]) for L in simulated]
    with ctx.progress.task("simulated", total=sum(span.values()), unit="s") as bar, contextlib.ExitStack() as stack:
        if live is not None:
            stack.callback(live.close)
        from concurrent.futures import ThreadPoolExecutor

        writer = stack.enter_context(ThreadPoolExecutor(max_workers=1, thread_name_prefix="memo-writer"))
        # The live view shows one layer after another on the run's timeline: it runs in this process.
        in_process = ctx.workers <= 1 or len(jobs) <= 1 or live is not None
        # The last layers simulated at once end at about the same time: their files and metrics are
        # made on the workers too, at once (a layer's need only the beads before it, known from the
        # traces), not one after the other here; those of the layers before them are made here
        # while the workers simulate the next ones.
        tail = set() if in_process else set(simulated[-ctx.workers:])

        def one_by_one():
            # In this process, one layer after another: the bar follows each simulated second, and each
            # layer starts (for the live view) where the one before ended.
            for job in jobs:
                yield _simulate_layer(job, bar.advance, live, start_ns)

        if in_process:
            results = one_by_one()
        else:
            # Each layer's simulation takes nothing from the others (its own plant, controller and
            # random streams; earlier beads only enter its files and metrics): they run at once.
            results = ctx.map(_simulate_layer, jobs)
        # The robot's clearance capsules, the same for every layer's metrics: made once (here, while
        # the workers simulate, when they do).
        capsules = None if in_process else clearance_capsules(model)

        def report(i: int, L: int, reused: bool) -> None:
            unit = ctx.units[f"layer{L}"]
            metrics.update({f"layer{L}.{k}": v for k, v in unit.metrics.items()})
            ctx.timings.update({f"layer{L}.{k}": v for k, v in unit.timings.items()})
            m = unit.metrics
            ctx.log.info("layer %d/%d (layer%d)%s: EE error mean %.2f mm, max %.2f mm%s", i + 1, len(layers), L,
                         " (reused from a checkpoint)" if reused else " (simulation reused from the memo)"
                         if L in hits else "", m.get("ee_mean_mm", float("nan")),
                         m.get("ee_max_mm", float("nan")), (", diverged" if m.get("diverged") else "")
                         + (f", {m['fault_stops']:.0f} fault stop(s), {m['recoveries']:.0f} recovered"
                            if m.get("faults") else "") + (", stopped by a fault" if m.get("stopped") else ""))

        # From the first layer of the tail on, files, commits and reports wait for the tail's files.
        later: list[tuple[int, int, bool, _FilesJob | None]] = []
        for i, L in enumerate(layers):
            bar.describe(f"simulated, layer {i + 1}/{len(layers)} (layer{L})")
            earlier = [beads.get(j) or planned_bead(task.layers[j]) for j in range(L)]
            unit = ctx.units[f"layer{L}"]
            reused = unit.done
            if not unit.done:
                if L in hits:
                    trace, diverged = memo_load(memo[L])
                    bar.advance(span[L])
                else:
                    trace, diverged = next(results)  # in layer order: files and commits follow it
                    if not in_process:
                        bar.advance(span[L])
                    elif diverged is not None:
                        bar.advance(max(span[L] - diverged[0], 0.0))
                    if live is not None:
                        live.end_layer(str(trace.meta.get("status", "complete")))
                if diverged is not None:
                    ctx.log.warning("layer %d diverged at t = %.2f s: %s; its partial result is kept (diverged = 1)",
                                    L, diverged[0], diverged[1])
                to_memo = L in memo and not memo[L].done
                if capsules is None:
                    capsules = clearance_capsules(model)
                if later or L in tail:
                    later.append((i, L, reused, _FilesJob(cfg, trace, diverged, refs[L], model, task, earlier,
                                                          start_ns, robot, to_memo, capsules)))
                    beads[L] = DepositedBead.from_trace(trace)  # what its bead.npz will hold, bit for bit
                else:
                    # The memo's copy is written on a thread while the layer's files are: its compression
                    # lets go of the GIL, so it overlaps them.
                    memo_write = writer.submit(memo_store, memo[L], trace, diverged, ctx.log) if to_memo else None
                    unit_metrics, walls = _save_layer(cfg, unit, trace, refs[L], model, task, earlier, start_ns, robot,
                                                      capsules)
                    if memo_write is not None:
                        walls["write_memo_s"] = memo_write.result()
                    unit.commit(metrics=unit_metrics, timings=walls)
            else:
                bar.advance(span[L])
                if later:
                    later.append((i, L, reused, None))
            if L not in beads:
                beads[L] = DepositedBead.load(unit.path(DepositedBead.FILE))
            t_bead = beads[L].t_s
            start_ns = next_layer_start_ns(start_ns, float(t_bead[-1] - t_bead[0]) if len(t_bead) else 0.0,
                                           1.0 / cfg.servo.rate_hz)
            if not later:
                report(i, L, reused)
        files_jobs = [job for *_, job in later if job is not None]
        made = ctx.map(_layer_files, files_jobs) if files_jobs else iter(())
        for i, L, reused, job in later:
            if job is not None:
                bar.describe(f"simulated, layer {i + 1}/{len(layers)} (layer{L}): its files")
                files, memo_files, unit_metrics, walls = next(made)
                unit = ctx.units[f"layer{L}"]
                for name, data in files.items():
                    unit.path(name).write_bytes(data)
                if memo_files is not None:
                    walls["write_memo_s"] += memo_commit(memo[L], memo_files, ctx.log)
                unit.commit(metrics=unit_metrics, timings=walls)
            report(i, L, reused)
    return metrics


def _memo_entries(ctx: StageContext[SimulateConfig], run_settings, refs, layers: list[int], todo: list[int]):
    """Each layer's memo entry (:mod:`armstone.stages.simulate_memo`), by layer; those of layers
    resumed from a checkpoint are only referred to. None without a memo."""
    if ctx.memo is None:
        return {}
    from armstone.stages.simulate_memo import layer_key

    input_keys = {name: (art.key if art is not None else None)
                  for name in ("task", "robot", "irm") for art in [ctx.inputs.get(name)]}
    out = {}
    for L in layers:
        key = layer_key(STAGE.version, run_settings, refs[L], input_keys)
        if L in todo:
            out[L] = ctx.memo.get(key, label=f"layer{L}")
        else:
            ctx.memo.refer(key, label=f"layer{L}")
    return out


def _live_view(cfg: SimulateConfig, model, task, robot, log):
    """A :class:`armstone.sim.live_view.LiveView` when a live server runs (``--live``), else None; its
    ``/tf`` advertised, and a client's subscription to it awaited for up to ``--live-wait`` s."""
    from armstone.io.foxglove_live import live_context, wait_for_subscriber

    context = live_context()
    if context is None:
        return None
    from armstone.sim.live_view import LiveView

    if robot is None:
        from armstone.sim.log_robot import robot_for_log

        robot = robot_for_log(model.urdf_path, model.joint_names, [model.package_dir])
    view = LiveView(context, robot, bead_width_m=task.bead_width_m, base_size_m=model.base_size_m)
    view.announce()
    if not wait_for_subscriber("/tf"):
        log.warning("live view: no client subscribed to /tf within --live-wait; simulating without waiting")
    return view


STAGE = StageDef(
    name="simulate",
    version="14",  # 14: bead/2: the bead's float columns as byte planes deflated at level 1 (a bowtie layer's 1.92 MB in 0.06 s of CPU against 2.12 MB in 3.9 s as LZMA; the same values), every other file byte for byte as at 13 (issue 16); 13: trace/7: the trace's poses and commands as int32 differences of their 2^-20 grid steps, deflated at level 1 (the same float32 values as trace/6; bowtie layer 0 13.0 MB written in 0.6-0.8 s of CPU, read in 0.3 s, against 11.0 MB in 15-18 s and 0.9-1.1 s, benchmarks/bench_trace_io.py; the bowtie 244.8 MB), timings deflated (0.20 MB against 0.13 MB, 0.01 s against 0.5-0.8 s), the bead still LZMA; log, commands and bead byte for byte as at 12 (issue 16); 12: leaner files (issue 16, bowtie layer 0 73.2 -> 46.1 MB, the bowtie about 235 MB, benchmarks/bench_log_size.py): trace poses and commands on a 2^-20 grid (trace/6), trace, bead and timings as LZMA .npz, the log's doubles on the grid in float32, /errors at 25 Hz; commands.csv unchanged; 11: retime: (off by default) slows the reference where the path turns, the trace's meta records it and the fixed flow follows the retimed speed (issue 17); 10: the trace records the nozzle speed the MPC's plan in force predicts an extruder dead time ahead (nozzle_speed_plan, trace/5), and the extruder's flow follows it by default (extruder.flow: coupled_plan) (issue 17); 9: clearance of the nozzle and links to the print per layer (print_clearance_min_mm, print_penetration_max_mm), the MPC's clearance term (mpc.print_clearance) and the extruder's bead width (extruder:, bead_width_*) (issue 17); 8: faults mid-print, detection and recovery (issue 18; none by default); 5: parallel layers, lean float32 trace (issue 16); 6: commands.csv comment block, protobuf log on one timeline with the arm (issue 19); 7: leaner files (issue 16): /tf at 25 Hz, /errors at 50 Hz, the log written from the float32 trace as stored, commands.csv velocities to 1e-6, bead.npz deflated
    config=SimulateConfig,
    run=run,
    inputs={
        "task": InputSpec("slice", doc="the print task (task.npz)"),
        "robot": InputSpec("robot", doc="the assembled robot (robot.json)"),
        "smooth": InputSpec("smooth", doc="the base reference per layer (layer<L>/reference.npz)"),
        "regions": InputSpec("regions", optional=True, doc="feasible regions per layer (layer<L>/regions.npz); barrier and hybrid modes need them"),
        "irm": InputSpec("irm", optional=True, doc="the reachability map (rm.npz): a recovery from a fault (faults:) re-plans the rest of the layer with it"),
    },
    doc=__doc__,
)
