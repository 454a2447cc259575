"""The extruder model's settings (:class:`ExtruderSettings`; the model: :mod:`armstone.sim.extrusion`),
apart from it so the simulate stage's ``extruder:`` config loads without numpy."""

from dataclasses import dataclass
from typing import Literal, get_args

from armstone.settings import check_settings, setting

FlowMode = Literal["fixed", "coupled", "coupled_plan", "coupled_ideal"]


@dataclass(frozen=True)
class ExtruderSettings:
    """The extruder model (issue 17)."""

    enabled: bool = setting(True, doc="model the extruder and measure the bead's width per layer")
    flow: FlowMode = setting(
        "coupled_plan",
        doc="'fixed': the design flow while extruding; 'coupled': the flow follows the nozzle speed as measured "
        "(plus the reference's scheduled change), with a feed-forward for the extruder's lag and dead time; "
        "'coupled_plan': the same from the nozzle speed the MPC's plan in force predicts a dead time ahead; "
        "'coupled_ideal': the same from the true future speed (an oracle) (chosen here: coupled_plan, what the "
        "robot's controller can do from its own plan, issue 17)",
    )
    tau_s: float = setting(
        0.3, unit="s", gt=0,
        doc="time constant of the flow's first-order lag, s (chosen here: a stand-in for a melt extruder's "
        "pressure lag, a few tenths of a second; the paper gives none for its extruder)",
    )
    delay_s: float = setting(
        0.1, unit="s", ge=0,
        doc="dead time from the flow command to the melt's answer (start/stop delay), s (chosen here, as tau_s)",
    )
    bin_m: float = setting(
        0.0025, unit="m", gt=0,
        doc="length of the path bins the bead width is measured on, m (chosen here: the task's 2.5 mm sample spacing)",
    )
    path_window_s: float = setting(
        0.1, unit="s", gt=0,
        doc="window of the moving average that takes the bead's centreline from the true nozzle path, s; its "
        "speed is what the coupled flow reads, its length what the width is measured along (chosen here: 3 mm "
        "of path at 3 cm/s, half the bead: the xArm's jitter wiggles the tip tick by tick, and on smoke the raw "
        "100 Hz path is about 20 % longer than the smoothed one)",
    )
    tolerance: float = setting(
        0.2, gt=0, lt=1,
        doc="a bin is under- or over-extruded beyond this relative deviation from the design width (issue 17: 20 %)",
    )

    def __post_init__(self) -> None:
        check_settings(self)
        if self.flow not in get_args(FlowMode):
            raise ValueError(f"unknown flow {self.flow!r}: one of {', '.join(get_args(FlowMode))}")
