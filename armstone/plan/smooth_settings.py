"""The smooth stage's tunables (:class:`SmoothSettings`), apart from the smoothing so the stage's
config loads without the planner's modules."""

from dataclasses import dataclass
from typing import Literal

from armstone.plan.distance_weights import AUTHORS_WEIGHTS
from armstone.settings import check_settings, setting


@dataclass(frozen=True)
class SmoothSettings:
    """Tunables of smoothing, each documented below; the smooth stage's config is derived from them.

    Attributes
    ----------
    shortcut_passes : int
    relax_radius : float
    relax_samples : int
    relax_passes : int
    rate_hz : float
        Rate of the time-stamped reference.
    distance_weights : tuple of 5 floats
    relax_sampling : {"ball", "gaussian_gap"}
    relax_s_in_cost : bool
        See :func:`armstone.plan.relax.relax`.
    """

    shortcut_passes: int = setting(1, ge=0, doc='random sweeps of the shortcut (paper Sec. IV-A: one)')
    relax_radius: float = setting(0.05, gt=0,
            doc='relax sampling radius about each node, in m for x, y, s and rad for theta (paper Sec. IV-A: 0.05)')
    relax_samples: int = setting(15, ge=1, doc='m, relax candidates per node and pass (paper Sec. IV-A: 15)')
    relax_passes: int = setting(10, ge=0, doc='relax passes (paper Sec. IV-A: ten)')
    rate_hz: float = setting(30.0, unit="Hz", gt=0,
            doc='rate of the time-stamped base reference, Hz (paper Sec. III-B: the MPC runs at 30 Hz)')
    distance_weights: tuple[float, float, float, float, float] = setting(AUTHORS_WEIGHTS,
            doc="the planner's distance in Eq. 5: || w * difference || with weights w on x, y, cos theta, sin theta, s; "
                "the default, the square roots of the authors' (1, 1, 0.3, 0.3, 0.1), gives the authors' "
                "sqrt(sum w d^2) (TCPPBasic +RRT/Node.m)")
    relax_sampling: Literal["ball", "gaussian_gap"] = setting("ball",
            doc="relax candidates: 'ball', uniform in the 4-ball of radius relax_radius about the node with "
                "s_{i-1} < s* < s_{i+1} (paper Sec. IV-A's text), or 'gaussian_gap', x, y, theta normal with std "
                "relax_radius and s* uniform over the whole gap (the authors' code, TCPPBasic "
                "+RRT/teb_like_smooth.m). Chosen here: the paper's text, which the paper's results are described by")
    relax_s_in_cost: bool = setting(True,
            doc="whether the distances in Eq. 5's cost include the s term (the paper's dist); the authors' code "
                "drops it (teb_like_smooth.m get_costs: sqrt(dist^2 - w_s ds^2))")

    def __post_init__(self) -> None:
        check_settings(self)
