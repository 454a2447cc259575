"""The print path's retiming (:class:`RetimeSettings`; the profile: :mod:`armstone.plan.retime`), apart
from it so the simulate stage's ``retime:`` config loads without numpy."""

from __future__ import annotations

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
        "reference's speed (the design width times the layer height times the planned speed) instead of the "
        "design rate (chosen here: off, the paper prints at a constant speed, Sec. VI-A)",
    )
    lateral_accel_mps2: float = setting(
        0.01, unit="m/s^2", gt=0,
        doc="lateral (centripetal) acceleration of the nozzle along the path, m/s^2: v <= sqrt(a_lat / kappa) "
        "(chosen here: the 3 cm/s print speed on a 9 cm radius; smoke's and the bowtie's rounded corners, 33 mm, "
        "are then taken at 1.8 cm/s and a 90 deg turn of the cross-hatch at 0.9 cm/s; the MPC's model holds "
        "no acceleration limit for the arm or the base, so the figure is what a 50-60 ms loop delay and the "
        "base's lag leave followable, not a motor limit)",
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
