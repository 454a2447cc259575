"""The tunables of one layer's TCPP planning (:func:`armstone.plan.tcpp.plan_layer`).

Apart from :mod:`armstone.plan.tcpp` so that :mod:`armstone.plan.diagnose`, which the planner
calls, can read them without importing the planner.
"""

from __future__ import annotations

from dataclasses import dataclass

from armstone.plan.distance import AUTHORS_WEIGHTS


@dataclass(frozen=True)
class TcppSettings:
    """Tunables of one layer's planning; the stage config documents each (configs/tcpp/default.yaml).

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

    range: float = 1.0
    goal_bias: float = 0.05
    rewire_factor: float = 1.1
    weight_s: float = 0.1
    weight_offset: float = 1.0
    weight_yaw: float = 0.3
    graph_growth: float = 2.0
    time_limit_s: float = 300.0
    start_samples: int = 16
    goal_samples: int = 64
    sample_batch: int = 512
    sample_batches: int = 8
    precheck_step_m: float = 0.1
    precheck_samples: int = 1
    frontier_scan_m: float = 1.0
    distance_weights: tuple[float, float, float, float, float] = AUTHORS_WEIGHTS
    objective: str = "tcpp"
