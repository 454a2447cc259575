"""The tunables of one layer's TCPP planning (:func:`armstone.plan.tcpp.plan_layer`).

Apart from :mod:`armstone.plan.tcpp` so that :mod:`armstone.plan.diagnose`, which the planner
calls, can read them without importing the planner.
"""

from dataclasses import dataclass
from typing import Literal

from armstone.plan.distance_weights import AUTHORS_WEIGHTS
from armstone.settings import check_settings, setting


@dataclass(frozen=True)
class TcppSettings:
    """Tunables of one layer's planning, each documented below; the tcpp stage's ``planner`` config is
    derived from these fields (:func:`armstone.pipeline.settings_model.config_model`).

    Attributes
    ----------
    range : float
        RRT* steering range in the chart metric.
    goal_bias : float
        Probability of sampling the end-of-layer goal.
    rewire_factor : float
        RRT*'s rewiring factor (OMPL's default: 1.1).
    weight_s, weight_offset, weight_yaw : float
        Chart metric weights (see :mod:`armstone.plan.space`).
    graph_growth : float
        Keep planning after the first solution until the graph has this many times its size.
    time_limit_s : float
        Wall-clock limit for the whole layer; a layer without a solution by then fails.
    start_samples, goal_samples : int
        Valid states drawn at the first and last ``s`` as RRT*'s roots and goal pool.
    sample_batch, sample_batches : int
        Batch size and number of batches when drawing those states (and in the pre-check).
    precheck_step_m : float
        Spacing in ``s`` of the pre-check that looks for print points without any valid base pose.
    precheck_samples : int
        Valid states wanted per pre-check point; fewer found means stuck.
    frontier_scan_m : float
        After a time-out, how far beyond the tree's front to look for a print point without a
        valid base pose.
    distance_weights : tuple of 5 floats
        The authors' distance weights: RRT*'s path cost (``objective="tcpp"``) and the reported length.
    objective : str
        ``"tcpp"``: RRT* minimises the authors' distance between base states;
        ``"chart"``: OMPL's path length in the chart metric.
    """

    range: float = setting(1.0, gt=0,
            doc='RRT* steering range in the chart metric (chosen here: 10 m of s or 1 m of base offset per step)')
    goal_bias: float = setting(0.05, ge=0, le=1, doc="probability of sampling the end-of-layer goal (OMPL's default)")
    rewire_factor: float = setting(1.1, gt=0, doc="RRT* rewiring factor (OMPL's default)")
    weight_s: float = setting(0.1, gt=0, doc="chart metric weight on s (the authors' 0.1 on s, TCPPBasic +RRT/Node.m)")
    weight_offset: float = setting(1.0, gt=0,
            doc="chart metric weight on the base offset q, per m (the authors' 1 on x, y, TCPPBasic +RRT/Node.m)")
    weight_yaw: float = setting(0.3, gt=0,
            doc="chart metric weight on the relative yaw psi, per rad (the authors' 0.3 on cos/sin theta, "
                "TCPPBasic +RRT/Node.m)")
    graph_growth: float = setting(2.0, ge=1,
            doc='after the first solution keep going until the graph has this many times its size (paper Sec. IV-A:'
                ' doubled)')
    time_limit_s: float = setting(300.0, unit="s", gt=0,
            doc='planning time limit per layer, s (chosen here: 10x the 30 s target for a bowtie layer)')
    start_samples: int = setting(16, ge=1, doc="valid start states drawn at s = 0 as RRT*'s roots (chosen here)")
    goal_samples: int = setting(64, ge=1,
            doc="valid states drawn at the layer's end to sample goals from (chosen here)")
    sample_batch: int = setting(512, ge=1, doc='chart samples per batch when drawing valid states (chosen here)')
    sample_batches: int = setting(8, ge=1, doc='batches before giving up on a point (chosen here)')
    precheck_step_m: float = setting(0.1, unit="m", gt=0,
            doc='before planning, test every this much s for a print point without any valid base pose, m (chosen '
                'here)')
    precheck_samples: int = setting(1, ge=1, doc='valid base poses wanted per pre-check point (chosen here)')
    frontier_scan_m: float = setting(1.0, unit="m", gt=0,
            doc="after a time-out, how far beyond the tree's front to look for the point that blocks it, m (chosen "
                'here)')
    distance_weights: tuple[float, float, float, float, float] = setting(AUTHORS_WEIGHTS,
            doc="RRT*'s path cost and the reported length: || w * difference || with weights w on x, y, cos theta, "
                "sin theta, s; the default, the square roots of the authors' (1, 1, 0.3, 0.3, 0.1), gives the "
                "authors' sqrt(sum w d^2) (TCPPBasic +RRT/Node.m)")
    objective: Literal["tcpp", "chart"] = setting("tcpp",
            doc="RRT*'s cost: the authors' distance between base states, or OMPL's chart path length")

    def __post_init__(self) -> None:
        check_settings(self)
