"""What faults a simulated print meets and how the runtime answers them, as settings: the events
(:class:`FaultEvent`, see :mod:`armstone.sim.faults`), the detector's bounds
(:class:`DetectionSettings`, :mod:`armstone.sim.fault_detect`) and the recovery
(:class:`RecoverySettings`, :mod:`armstone.sim.recovery`).

Apart from the modules that apply them so the simulate stage's ``faults:`` config loads without
them, and without numpy (a warm no-op never imports it)."""

from dataclasses import dataclass
from typing import Literal

from armstone.settings import check_settings, setting

FaultKind = Literal["base_stall", "wheel_slip", "loc_jump", "loc_dropout", "estop", "mpc_failure"]
FAULT_KINDS: tuple[str, ...] = ("base_stall", "wheel_slip", "loc_jump", "loc_dropout", "estop", "mpc_failure")


@dataclass(frozen=True)
class FaultEvent:
    """One fault of a simulated print (see :mod:`armstone.sim.faults` for what each kind does)."""

    kind: FaultKind = setting("estop", doc="what happens: base_stall, wheel_slip, loc_jump, loc_dropout, estop "
                                           "or mpc_failure (armstone.sim.faults)")
    layer: int = setting(0, ge=0, doc="0-based layer it happens in")
    t_s: float = setting(10.0, unit="s", ge=0, doc="onset, s from the layer's start (chosen here: after the "
                                                   "layer's first solves have settled)")
    t_jitter_s: float = setting(0.0, unit="s", ge=0, doc="random onset: drawn uniformly in [t_s, t_s + "
                                "t_jitter_s] from the layer's fault stream (seed, layer); 0 = at t_s")
    duration_s: float = setting(2.0, unit="s", gt=0, doc="how long it lasts, s (chosen here: a short stop; "
                                "mpc_failure: the window in which every solve fails)")
    size_m: float = setting(0.05, unit="m", ge=0, doc="wheel_slip: the drift over the burst; loc_jump: the "
                            "jump, m (chosen here: the issue's 'several centimetres' of a SLAM relocalisation)")
    direction_rad: float = setting(0.0, unit="rad", doc="direction of the drift or jump in the world's xy, rad")

    def __post_init__(self) -> None:
        if self.kind not in FAULT_KINDS:
            raise ValueError(f"unknown fault kind {self.kind!r}: use one of {', '.join(FAULT_KINDS)}")
        check_settings(self)


@dataclass(frozen=True)
class DetectionSettings:
    """When the runtime stops the print (see :mod:`armstone.sim.fault_detect`)."""

    region_margin_m: float = setting(0.0, unit="m", ge=0, doc="stop when the estimated base is this far outside "
                                     "its feasible region in x or y, m (chosen here: 0, the region is the validated "
                                     "set, so no extrusion from outside it)")
    region_margin_rad: float = setting(0.0, unit="rad", ge=0, doc="the same in yaw, rad (chosen here: 0, as x, y)")
    ee_error_m: float = setting(0.012, unit="m", gt=0, doc="stop when the nozzle error exceeds this (for ee_window_s), m (chosen "
                                "here: two bead widths of 6 mm; smoke's fault-free maximum is 6.4 mm, "
                                "tests/baselines/smoke.yaml)")
    ee_window_s: float = setting(0.3, unit="s", ge=0, doc="how long the nozzle error may exceed ee_error_m, s (chosen here: nine 30 Hz "
                                 "MPC periods to pull the nozzle back before the bead is spoilt)")
    jump_m: float = setting(0.01, unit="m", gt=0, doc="a pose estimate that moves more than this between two "
                            "100 Hz ticks is a jump, m (chosen here: 1 m/s, twice the base's 0.5 m/s top speed in "
                            "configs/robot/armstone.yaml, and over 30 sigma of external tracking's 0.2 mm noise)")
    pose_timeout_s: float = setting(0.1, unit="s", gt=0, doc="no pose for this long is a dropout, s (chosen "
                                    "here: three 30 Hz MPC periods)")

    def __post_init__(self) -> None:
        check_settings(self)


@dataclass(frozen=True)
class RecoverySettings:
    """How a layer recovers from a detected fault (see :mod:`armstone.sim.recovery`)."""

    enabled: bool = setting(True, doc="re-plan and resume after a detected fault; false: the layer stops at the "
                                      "first one (what happens without recovery)")
    overlap_m: float = setting(0.01, unit="m", ge=0, doc="printing resumes this far before the last well-printed "
                               "s, m (chosen here: about two 6 mm bead widths, so the seam is closed)")
    settle_s: float = setting(0.5, unit="s", ge=0, doc="hold after the fault has cleared, s (chosen here: ten "
                              "times the drive's 50 ms speed loop, for the base to come to rest)")
    replan_wait_s: float = setting(2.0, unit="s", ge=0, doc="simulated time the robot stands while re-planning, s "
                                   "(chosen here: the issue's 2 s budget for a re-plan of a smoke layer)")
    lift_m: float = setting(0.01, unit="m", ge=0, doc="the nozzle lifts this much to move onto the resume point, "
                            "m (chosen here: the task's travel lift, tasks/smoke.yaml lift_m)")
    blend_speed_mps: float = setting(0.02, unit="m/s", gt=0, doc="nozzle speed of that move, m/s (chosen here: "
                                     "below the 3 cm/s print speed the arm is known to follow)")
    blend_min_s: float = setting(2.0, unit="s", ge=0, doc="the move takes at least this long, s (chosen here: "
                                 "for the base to reach the re-planned start at a few cm/s)")
    max_recoveries: int = setting(3, ge=0, doc="recoveries a layer may make before it stops (chosen here)")
    time_limit_s: float = setting(2.0, unit="s", gt=0, doc="RRT*'s time limit for a re-plan, s (chosen here: the "
                                  "issue's 2 s target for the rest of a smoke layer)")
    graph_growth: float = setting(1.0, ge=1, doc="after the first solution RRT* grows its graph to this many times "
                                  "its size (chosen here: 1, the first solution, since the robot is waiting; the "
                                  "plan's Sec. IV-A doubling is configs/tcpp/default.yaml)")

    def __post_init__(self) -> None:
        check_settings(self)

    def planner_settings(self):
        """The plan's RRT* settings (``armstone.plan.tcpp_settings.TcppSettings`` defaults, those of
        configs/tcpp/default.yaml) with this block's time limit and graph growth."""
        from armstone.plan.tcpp_settings import TcppSettings

        return TcppSettings(time_limit_s=self.time_limit_s, graph_growth=self.graph_growth)
