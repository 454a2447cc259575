"""What the report draws, as plain arrays: one :class:`RunView` per evaluated run.

The report stage fills these from its input artifacts (decimating the 100 Hz traces as it reads
them, one layer at a time); the figure and HTML modules read nothing else.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from armstone.evaluate.files import LayerEvaluationFiles


@dataclass
class LayerView:
    """One layer of one run.

    Attributes
    ----------
    index : int
        0-based (printed from 1).
    metrics : dict
        The evaluation's metrics of the layer (results only).
    timings : dict
        Its wall-clock figures (solve times), shown apart from the results.
    eval_key, sim_key : str
        The artifacts the layer's numbers come from.
    status : dict
        The simulation's ``status`` and ``message`` for the layer.
    ee_t_s, ee_err_m : ndarray, shape (k,)
        Time-matched EE error while extruding (the evaluation's series), s and m.
    ref_xyz, exec_xyz : ndarray, shape (m, 3)
        Design samples and the executed positions paired with them.
    spacing_index : ndarray of int, shape (j,)
        Indices into ``ref_xyz`` where line spacing was measured; ``spacing_exec_m`` there.
    spacing_exec_m : ndarray, shape (j,)
    base_t_s : ndarray, shape (b,)
        Decimated times of the base series below, s (empty without a simulation).
    base_true, base_ref : ndarray, shape (b, 3)
    region_r_minus, region_r_plus : ndarray, shape (b, 3)
        Feasible-region bounds below and above ``base_ref`` per axis (``inf``: none known).
    solve_t_s, solve_time_s : ndarray, shape (u,)
        Time and wall time of each MPC solve, s.
    iterations : ndarray of int, shape (u,)
    bead_xyz : ndarray, shape (d, 3)
        Decimated deposited bead (the true nozzle path while extruding).
    """

    index: int
    metrics: dict[str, float]
    timings: dict[str, float] = field(default_factory=dict)
    eval_key: str = ""
    sim_key: str | None = None
    status: dict[str, Any] = field(default_factory=dict)
    ee_t_s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    ee_err_m: np.ndarray = field(default_factory=lambda: np.zeros(0))
    ref_xyz: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    exec_xyz: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    spacing_index: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    spacing_exec_m: np.ndarray = field(default_factory=lambda: np.zeros(0))
    base_t_s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    base_true: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    base_ref: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    region_r_minus: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    region_r_plus: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    solve_t_s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    solve_time_s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    iterations: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    bead_xyz: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))

    @classmethod
    def from_files(cls, files: LayerEvaluationFiles, index: int, metrics: dict[str, float], timings: dict[str, float],
                   eval_key: str, sim_key: str | None, status: dict[str, Any]) -> LayerView:
        """The view of one evaluated layer's stored arrays (:class:`armstone.evaluate.files.LayerEvaluationFiles`)."""
        series, paired, spacing = files.series, files.paired, files.spacing
        return cls(
            index=index, metrics=metrics, timings=timings, eval_key=eval_key, sim_key=sim_key, status=status,
            ee_t_s=series["ee_t_s"], ee_err_m=series["ee_err_m"], ref_xyz=paired["ref_xyz"], exec_xyz=paired["exec_xyz"],
            spacing_index=spacing["index"], spacing_exec_m=spacing["exec_m"], base_t_s=series["base_t_s"],
            base_true=series["base_true"], base_ref=series["base_ref"], region_r_minus=series["region_r_minus"],
            region_r_plus=series["region_r_plus"], solve_t_s=series["solve_t_s"], solve_time_s=files.solve_time_s,
            iterations=series["iterations"], bead_xyz=paired["exec_xyz"],
        )

    @property
    def number(self) -> int:
        """The layer as the paper numbers it (from 1)."""
        return self.index + 1


@dataclass
class RunView:
    """One evaluated run (an evaluation and the simulation behind it).

    Attributes
    ----------
    label : str
        Unique, readable: ``"hybrid / external"`` (a short key is added when two runs share it).
    mode, localisation : str
    eval_keys, sim_keys, task_keys : list of str
        Every artifact the run's numbers come from (a run may join evaluations of disjoint layers).
    error_sources : list of str
        Plant error sources that were on, from the simulation's config.
    region_frame : str
    delay : str
        Sensing-to-acting delays of the arm and the base and their compensation, as simulated.
    layers : dict
        Layer index -> :class:`LayerView`.
    summary : dict
        Run-level metrics.
    sim_configs : list of dict
        The simulations' resolved configs (in ``sim_keys`` order).
    eval_configs : list of dict
    colour : str
    """

    label: str
    mode: str
    localisation: str
    eval_keys: list[str]
    sim_keys: list[str]
    task_keys: list[str]
    error_sources: list[str]
    region_frame: str
    layers: dict[int, LayerView]
    summary: dict[str, float]
    delay: str = "none recorded"
    sim_configs: list[dict[str, Any]] = field(default_factory=list)
    eval_configs: list[dict[str, Any]] = field(default_factory=list)
    colour: str = "#000000"


@dataclass
class TaskView:
    """The design: every layer's path (decimated, in plan) and its nozzle height.

    Attributes
    ----------
    layers : dict
        Layer index -> ``(m, 2)`` plan of the path.
    layers_z : dict
        Layer index -> median designed nozzle height, m.
    """

    name: str
    key: str
    layers: dict[int, np.ndarray]
    layers_z: dict[int, float]
    bead_width_m: float
    layer_height_m: float


@dataclass
class UpstreamView:
    """An upstream artifact shown for provenance (slice, tcpp, smooth, regions): its config, its
    metrics (results) and, apart, its wall-clock timings (planning times)."""

    stage: str
    key: str
    config: dict[str, Any]
    metrics: dict[str, float]
    timings: dict[str, float] = field(default_factory=dict)
