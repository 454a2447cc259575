"""Settings of the feasible regions (paper Sec. IV-B b, Eq. 7), each documented with its source;
the ``regions`` stage's config is derived from them (:mod:`armstone.settings`)."""

from dataclasses import dataclass
from typing import Literal

from armstone.settings import check_settings, setting

RegionShape = Literal["asymmetric", "symmetric"]
SHAPES: tuple[str, ...] = ("asymmetric", "symmetric")


@dataclass(frozen=True)
class RegionSettings:
    """Eq. 7 of the paper: increments, caps, where it is evaluated and the region's shape.

    Attributes
    ----------
    epsilon_m, epsilon_rad : float
    cap_m, cap_rad : float
    extra_spacing_m : float
    shape : {"asymmetric", "symmetric"}
    ri_bound : float or None
    """

    epsilon_m: float = setting(0.03, unit="m", gt=0, doc="increment along x and y, m (paper Sec. IV-B: 0.03)")
    epsilon_rad: float = setting(0.03, unit="rad", gt=0, doc="increment along theta, rad (paper Sec. IV-B: 0.03)")
    cap_m: float = setting(0.25, unit="m", ge=0, doc="largest r_x, r_y, m (the authors' planner: 0.25)")
    cap_rad: float = setting(0.2, unit="rad", ge=0, doc="largest r_theta, rad (the authors' planner: 0.2)")
    extra_spacing_m: float = setting(0.25, unit="m", ge=0,
            doc="also evaluate Eq. 7 on the reference every this much s, m; 0 = at the nodes only, as the paper "
                "(chosen here: nodes are metres of s apart after shortcut, and interpolating between them would "
                "claim regions never checked)")
    shape: RegionShape = setting("asymmetric",
            doc="region handed on: 'asymmetric' x_ref - r_minus <= x <= x_ref + r_plus per axis, each side's own "
                "N * epsilon, or 'symmetric' |x - x_ref| <= r with Eq. 7's r on both sides, which reproduces the "
                "paper exactly (chosen here: Eq. 7 symmetric takes the smaller side, which is 0 wherever the "
                "relaxed path lies on the RI bound (12.5 % of bowtie layer 3); each side's own validated "
                "increment keeps the region's guarantee)")
    ri_bound: float | None = setting(None, ge=0, le=1,
            doc="smallest RI that counts as valid while growing the regions; null = the plan's (tcpp "
                "validity.ri_bound, 0.4). The authors' entry point lowers it to 0.3 for the regions (TCPPBasic "
                "+RRT/entry_point.m, scene.iriThreshold = 0.3). Chosen here: the plan's, so the MPC's region "
                "never admits base poses the plan itself would call unreachable")

    def __post_init__(self) -> None:
        if self.shape not in SHAPES:
            raise ValueError(f"shape is 'asymmetric' or 'symmetric', got {self.shape!r}")
        check_settings(self)
