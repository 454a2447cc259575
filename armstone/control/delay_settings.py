"""The loop's delays between sensing and acting, in seconds, each documented with its source (the
robot's ROS stack; none in the paper's model); :meth:`DelaySettings.latency` turns them into the
plant ticks the controller and the simulation count (:class:`armstone.control.delay.LoopLatency`).
The simulate stage's ``delay:`` block is derived from them (:mod:`armstone.settings`)."""

from dataclasses import dataclass, field
from typing import Literal

from armstone.control.latency import LoopLatency, ticks_of
from armstone.settings import check_settings, setting


@dataclass(frozen=True)
class BaseMeasurementDelays:
    """Age of the base pose the controller reads, per localisation kind, s."""

    external: float = setting(0.01, unit="s", ge=0, le=1, doc="external tracking, s (chosen here: motion capture "
                              "at 100-240 Hz plus its processing and the network; the paper gives no figure)")
    odometry: float = setting(0.02, unit="s", ge=0, le=1, doc="wheel odometry, s (the authors' mecanum controller "
                              "publishes odometry at 50 Hz: ArmStone as_control/as_control/config/base_controllers.yaml, "
                              "publish_rate: 50)")
    slam: float = setting(0.02, unit="s", ge=0, le=1, doc="SLAM (odometry composed with map2odom), s (slam_toolbox "
                          "publishes map2odom every 0.02 s on top of the 50 Hz odometry: ArmStone "
                          "as_localisation/as_base_localisation/config/localisation.yaml, transform_publish_period)")

    def __post_init__(self) -> None:
        check_settings(self)


@dataclass(frozen=True)
class DelaySettings:
    """Delays between sensing and acting (the robot's ROS stack; none in the paper's model).

    Each counts in whole plant ticks (10 ms), rounded up. Defaults: 50 ms from joint reading to
    arm motion (10 + 30 + 10) and 60 ms from base pose to base motion (10 + 30 + 20, external
    tracking), before the base controller's 50 Hz hold and the wheels' lag. The MPC compensates
    them when ``mpc.delay_compensation`` is ``predict``, assuming the values set here.
    """

    arm_measurement_s: float = setting(0.01, unit="s", ge=0, le=1, doc="age of the joint readings, s (one cycle of "
                                       "the authors' 100 Hz ros_control loop that reads the xArm: ArmStone "
                                       "as_control/as_control/src/armstone_hw_interface_node.cpp, ros::Rate(100))")
    base_measurement_s: BaseMeasurementDelays = field(default_factory=BaseMeasurementDelays)
    compute: Literal["fixed", "measured"] = setting("fixed", doc="compute delay: 'fixed' (compute_s) or 'measured' "
                                                    "(each solve's own wall time: results then depend on the "
                                                    "machine and its load)")
    compute_s: float = setting(0.03, unit="s", ge=0, le=1, doc="from the state a solve starts from to its policy "
                               "taking effect, s (chosen here: within the 33 ms period of the 30 Hz MPC, paper "
                               "Sec. III-B, as OCS2's MRT swaps in a policy when its solve ends)")
    arm_actuation_s: float = setting(0.01, unit="s", ge=0, le=1, doc="from sending a joint-velocity command to the "
                                     "arm holding it, s (chosen here: the next write of the 100 Hz ros_control loop)")
    base_actuation_s: float = setting(0.02, unit="s", ge=0, le=1, doc="from sending a base velocity to the base "
                                      "controller holding it, s (chosen here: one cycle of the 50 Hz holonomic "
                                      "controller and its VESC serial drivers, ArmStone "
                                      "as_control/as_control/config/hw.interfaces.yaml)")

    def __post_init__(self) -> None:
        if self.compute not in ("fixed", "measured"):
            raise ValueError(f"DelaySettings.compute is 'fixed' or 'measured', got {self.compute!r}")
        check_settings(self)

    def latency(self, localisation: str, dt_s: float) -> LoopLatency:
        """The delays in plant ticks of ``dt_s`` (:class:`armstone.control.delay.LoopLatency`), the base
        pose's age that of ``localisation`` (``external``, ``odometry`` or ``slam``)."""
        if localisation not in ("external", "odometry", "slam"):
            raise ValueError(f"unknown localisation {localisation!r}; use external, odometry or slam")
        return LoopLatency(
            dt_s=dt_s,
            arm_measurement=ticks_of(self.arm_measurement_s, dt_s),
            base_measurement=ticks_of(getattr(self.base_measurement_s, localisation), dt_s),
            compute=ticks_of(self.compute_s, dt_s),
            arm_actuation=ticks_of(self.arm_actuation_s, dt_s),
            base_actuation=ticks_of(self.base_actuation_s, dt_s),
        )
