"""Stage ``export``: the simulated print as a ROS 2 bag (MCAP storage) in standard messages.

What a ROS 2 user plays back, bridges to a real robot's topics or inspects with ``ros2 bag``:
``/arm/joint_trajectory`` (``trajectory_msgs/msg/JointTrajectory``, one per layer: every tick's
joint positions and commanded velocities), ``/base/cmd_vel`` (``geometry_msgs/msg/TwistStamped``,
the commanded base velocity in the ``base`` frame at 100 Hz), ``/tf`` (``tf2_msgs/msg/TFMessage``:
``world -> base``, ``base -> nozzle``, ``world -> nozzle_reference``) and ``/reference/nozzle_path``,
``/reference/base_path`` (``nav_msgs/msg/Path``, one per layer). Layers follow one another on one
timeline anchored at ``start_time_utc`` (a configured instant, so the same config gives the same
bag). Files: ``bag/metadata.yaml`` and ``bag/bag.mcap`` (written with ``rosbags``; any ROS 2
distribution from Humble on reads it).
"""

from pydantic import Field, field_validator

from armstone.io.run_clock import DEFAULT_RUN_START_UTC
from armstone.pipeline.stage import InputSpec, StageConfig, StageContext, StageDef
from armstone.pipeline.units import Hertz


class ExportConfig(StageConfig):
    """The ROS 2 bag of the simulated layers."""

    start_time_utc: str = Field(DEFAULT_RUN_START_UTC, description="when the first layer starts on the bag's "
                                "timeline, ISO 8601 UTC (chosen here: a fixed instant, so the same config gives the "
                                "same bag; set it to when the print ran)")
    tf_rate_hz: Hertz = Field(100.0, gt=0, description="/tf messages a second, Hz (chosen here: every 100 Hz tick)")
    path_rate_hz: Hertz = Field(10.0, gt=0, description="poses a second in the reference nav_msgs/Path messages, Hz "
                                "(chosen here: 3 mm apart at the 3 cm/s print speed, finer than the 6 mm bead)")

    @field_validator("start_time_utc")
    @classmethod
    def _iso(cls, v: str) -> str:
        from armstone.io.run_clock import run_start_ns

        run_start_ns(v)
        return v


def run(ctx: StageContext[ExportConfig]) -> dict[str, float]:
    import numpy as np

    from armstone.errors import InputError
    from armstone.io.ros2_bag import BagLayer, write_ros2_bag
    from armstone.io.run_clock import layer_starts_ns, run_start_ns
    from armstone.robot.model import RobotModel
    from armstone.sim.trace import SimTrace

    cfg = ctx.config
    sim = ctx.input("simulate")
    sim_dir = sim.checked_dir()
    model = RobotModel.load_dir(ctx.input("robot").checked_dir())
    layers = SimTrace.layers(sim_dir)
    if not layers:
        raise InputError(f"{sim!r} holds no simulated layer to export")
    traces = [SimTrace.load_layer(sim_dir, L) for L in layers]
    dt = float(traces[0].meta.get("dt_s", 0.01))
    starts = layer_starts_ns([tr.duration_s for tr in traces], dt, run_start_ns(cfg.start_time_utc))
    bag = [BagLayer(tr.t_s, tr.q, tr.u_cmd, tr.base_true, tr.base_ref, tr.ee_true, tr.ee_ref) for tr in traces]
    with ctx.progress.task("exported", total=1, unit="bag") as bar:
        counts = write_ros2_bag(ctx.out.path("bag"), bag, starts, model.joint_names, tf_rate_hz=cfg.tf_rate_hz,
                                path_rate_hz=cfg.path_rate_hz)
        bar.advance()
    metrics = {f"messages.{topic.strip('/').replace('/', '.')}": float(n) for topic, n in counts.items()}
    metrics["layers"] = float(len(layers))
    metrics["duration_s"] = float(np.round((starts[-1] - starts[0]) * 1e-9 + traces[-1].duration_s, 9))
    return metrics


STAGE = StageDef(
    name="export",
    version="1",
    config=ExportConfig,
    run=run,
    inputs={
        "simulate": InputSpec("simulate", doc="the simulated layers (layer<L>/trace.npz)"),
        "robot": InputSpec("robot", doc="the assembled robot (robot.json: the joint names)"),
    },
    doc=__doc__,
)
