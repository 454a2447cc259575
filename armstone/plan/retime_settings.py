"""The print path's retiming (:class:`RetimeSettings`; the profile: :mod:`armstone.plan.retime`), apart
from it so the simulate stage's ``retime:`` config loads without numpy."""

from dataclasses import dataclass

from armstone.settings import check_settings, setting


@dataclass(frozen=True)
class RetimeSettings:
    """Retiming of a layer's reference so the nozzle slows where the path turns (issue 17, item 3's option).

    Attributes
    ----------
    enabled : bool
    lateral_accel_mps2 : float
        The curvature limit ``v <= sqrt(a_lat / kappa)``.
    tangential_accel_mps2 : float
        The acceleration limit along the path (forward and backward pass).
    curvature_window_m : float
        The path length a turn is measured over.
    """

    enabled: bool = setting(
        False,
        doc="retime the layer's reference: the nozzle's planned speed drops where the path turns (a curvature "
        "limit and an acceleration limit along the path, never above the task's speed), and the base reference "
        "and the feasible regions follow the new clock through s; the extruder's fixed flow then follows the "
        "reference's speed (the design width times the layer height times the planned speed, commanded a dead "
        "time ahead through the lag's inverse) instead of the design rate (chosen here: off, the paper prints at "
        "a constant speed, Sec. VI-A; on smoke it costs 9 % layer time and takes a tenth off the fixed flow's "
        "bead-width std, README issue 17)",
    )
    lateral_accel_mps2: float = setting(
        0.1, unit="m/s^2", gt=0,
        doc="lateral (centripetal) acceleration of the nozzle along the path, m/s^2: v <= sqrt(a_lat / kappa): "
        "the 3 cm/s print speed holds on radii of 9 mm and more (the band's 33 mm corners are not slowed), a 90 "
        "deg turn is taken at 1.8 cm/s, and on smoke the slowest sample runs at 1.4 cm/s. Chosen here: of the "
        "three measured on smoke (0.01, 0.05, 0.1; README, issue 17) the cheapest, 9 % more layer time for about "
        "the fixed flow's bead-width std that 0.05 gives at 20 %; the MPC's model holds no acceleration limit "
        "for the arm or the base, so the figure is what its loop follows, not a motor limit",
    )
    tangential_accel_mps2: float = setting(
        0.05, unit="m/s^2", gt=0,
        doc="acceleration of the nozzle along the path, m/s^2, in the forward and backward passes (chosen here: "
        "from rest to 3 cm/s in 0.6 s over 9 mm, the base's drive lag and the extruder's 0.4 s response being "
        "a few tenths of a second)",
    )
    curvature_window_m: float = setting(
        0.01, unit="m", gt=0,
        doc="path length a turn is measured over: the curvature at a sample is the angle between the chords "
        "half a window behind and ahead of it over half the window, m (exact on a circle; a sharp corner is "
        "spread over the window, so the speed never drops to zero) (chosen here: 1 cm, four of the task's 2.5 "
        "mm samples and the cross-hatch's pitch)",
    )

    def __post_init__(self) -> None:
        check_settings(self)
