"""One layer's planning problem, composed from the task, the reachability map and the footprint map.

The only place where :mod:`armstone.plan` meets the concrete task and reach classes; everything
downstream sees a :class:`LayerProblem`.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from armstone.io.artifact_files import FolderFile
from armstone.plan.chart import ChartBounds, reach_box
from armstone.plan.track import LayerTrack
from armstone.plan.validity import FootprintLookup, MotionChecker, ReachLookup, TaskValidity

if TYPE_CHECKING:
    from armstone.task import Layer, PrintedVolume, PrintTask
    from armstone.task.footprint import FootprintMap
    from armstone.task.footprint_perimeter import PerimeterFootprint

_SPEC_FORMAT = "armstone.plan.ValiditySpec/1"


@dataclass(frozen=True)
class ValiditySpec(FolderFile):
    """What isValid means for a task: set by the tcpp stage, reused unchanged by smooth and regions.

    Attributes
    ----------
    ri_bound : float
        Smallest RI of the print point.
    footprint_margin_m : float
        Added to every side of the robot's base box when checking it against printed material.
    footprint_resolution_m : float
        Cell side of the footprint map.
    footprint_yaw_bins : int
        Heading bins of the footprint map over [0, pi).
    resolution_m, resolution_rad : float
        Dense motion-check steps.
    track_step_m, anchor_smoothing_m, reach_extent_m, reach_step_m : float
        See :class:`TrackSettings`.
    footprint_probe_m, footprint_probe_rad : float
        Collision-only probes around each state: the footprint shifted this far ahead, behind,
        left and right, and turned by +- this yaw, must be free too (0: no probes).
    footprint_check : str
        ``"rectangle"``: the whole base box (grown by the margin) must be off earlier material
        (:class:`~armstone.task.footprint.FootprintMap`); ``"perimeter"``: only points on its outline,
        at most ``footprint_spacing_m`` apart (:class:`~armstone.task.footprint_perimeter.PerimeterFootprint`),
        which lets the base straddle beads lower than ``base_clearance_m``.
    footprint_spacing_m : float
        Largest spacing of the perimeter points (``"perimeter"`` only).
    base_clearance_m : float
        Height of the base's belly above the floor; ``"perimeter"`` refuses a taller print.
    branch : str
        IK branch class whose RI counts (:mod:`armstone.robot.branches`): a class name, ``"home"``
        (the class of the robot's ``q_home``) or ``"any"`` (every class, the map's plain RI).
    """

    FILE = "validity.json"
    WHAT = "isValid's definition"

    ri_bound: float = 0.4
    footprint_margin_m: float = 0.02
    footprint_resolution_m: float = 0.01
    footprint_yaw_bins: int = 90
    resolution_m: float = 0.02
    resolution_rad: float = 0.02
    track_step_m: float = 0.0025
    anchor_smoothing_m: float = 0.25
    reach_extent_m: float = 1.5
    reach_step_m: float = 0.01
    branch: str = "home"
    footprint_probe_m: float = 0.0
    footprint_probe_rad: float = 0.0
    footprint_check: str = "rectangle"
    footprint_spacing_m: float = 0.03
    base_clearance_m: float = 0.1005

    def probes(self) -> np.ndarray:
        """The probe offsets ``(dx, dy, dyaw)`` in the base frame, (k, 3); (0, 3) when off."""
        m, a = self.footprint_probe_m, self.footprint_probe_rad
        rows = ([(m, 0.0, 0.0), (-m, 0.0, 0.0), (0.0, m, 0.0), (0.0, -m, 0.0)] if m > 0 else []) + \
            ([(0.0, 0.0, a), (0.0, 0.0, -a)] if a > 0 else [])
        return np.array(rows, dtype=float).reshape(-1, 3)

    @property
    def track(self) -> TrackSettings:
        return TrackSettings(self.track_step_m, self.anchor_smoothing_m, self.reach_extent_m, self.reach_step_m)

    def save(self, path: str | Path) -> None:
        body = {"format": _SPEC_FORMAT, **asdict(self)}
        Path(path).write_text(json.dumps(body, indent=2, sort_keys=True) + "\n")

    @classmethod
    def load(cls, path: str | Path) -> ValiditySpec:
        body = json.loads(Path(path).read_text())
        if body.pop("format", None) != _SPEC_FORMAT:
            raise ValueError(f"{path}: not a {_SPEC_FORMAT} file")
        return cls(**body)


def build_footprint(
    volume: PrintedVolume, base_size_m: np.ndarray, spec: ValiditySpec
) -> FootprintMap | PerimeterFootprint:
    """The footprint lookup of the robot's base box (grown by the margin) over the whole print:
    the whole rectangle or its perimeter points, as ``spec.footprint_check`` says.

    Raises
    ------
    ValueError
        For ``"perimeter"`` when the print is taller than ``spec.base_clearance_m``, or an unknown check.
    """
    length = float(base_size_m[0]) + 2.0 * spec.footprint_margin_m
    width = float(base_size_m[1]) + 2.0 * spec.footprint_margin_m
    if spec.footprint_check == "perimeter":
        from armstone.task.footprint_perimeter import PerimeterFootprint

        return PerimeterFootprint.build(volume, length, width, spec.footprint_spacing_m, spec.base_clearance_m,
                                        spec.footprint_resolution_m)
    if spec.footprint_check != "rectangle":
        raise ValueError(f"unknown footprint_check {spec.footprint_check!r}: use 'rectangle' or 'perimeter'")
    from armstone.task.footprint import FootprintMap

    return FootprintMap.build(volume, length, width, spec.footprint_resolution_m, margin_m=1.0,
                              yaw_bins=spec.footprint_yaw_bins)


def task_problems(
    task: PrintTask, reach: ReachLookup, footprint: FootprintLookup, spec: ValiditySpec, layers: list[int] | None = None
) -> dict[int, LayerProblem]:
    """:func:`layer_problem` of the given layers (all when None), by layer index."""
    chosen = range(task.n_layers) if layers is None else layers
    return {i: layer_problem(task.layers[i], reach, footprint, spec.ri_bound, spec.track, spec.probes())
            for i in chosen}


@dataclass(frozen=True)
class TrackSettings:
    """How a layer is tabulated and where the chart's offset box comes from.

    Attributes
    ----------
    step_m : float
        Table spacing in ``s`` (at most the task's sample spacing).
    smoothing_m : float
        Gaussian standard deviation, in ``s``, of the anchor (see :mod:`armstone.plan.track`).
    reach_extent_m : float
        Half-width of the square around the base searched for reachable print points.
    reach_step_m : float
        Grid step of that search.
    """

    step_m: float = 0.0025
    smoothing_m: float = 0.25
    reach_extent_m: float = 1.5
    reach_step_m: float = 0.01


@dataclass
class LayerProblem:
    """Everything the planner, smoother and regions need for one layer.

    Attributes
    ----------
    layer : int
    track : LayerTrack
    bounds : ChartBounds
    validity : TaskValidity
    """

    layer: int
    track: LayerTrack
    bounds: ChartBounds
    validity: TaskValidity

    def checker(self, resolution_m: float, resolution_rad: float) -> MotionChecker:
        """A dense motion checker over this layer's isValid."""
        return MotionChecker(self.validity, resolution_m, resolution_rad)


def layer_problem(
    layer: Layer,
    reach: ReachLookup,
    footprint: FootprintLookup,
    ri_bound: float,
    settings: TrackSettings,
    probes: np.ndarray | None = None,
) -> LayerProblem:
    """Compose isValid and the chart of one task layer.

    Parameters
    ----------
    layer : armstone.task.Layer
    reach : ReachLookup
        :class:`armstone.reach.ReachabilityMap`.
    footprint : FootprintLookup
        :class:`armstone.task.FootprintMap` of the whole task.
    ri_bound : float
    settings : TrackSettings
    probes : ndarray, shape (k, 3), optional
        Collision-only footprint probes (:class:`~armstone.plan.validity.TaskValidity`).
    """
    from armstone.task import order

    track = LayerTrack(layer.xyz_m, layer.s_m, settings.step_m, settings.smoothing_m)
    validity = TaskValidity(track, reach, footprint, order(layer.index, 0.0), ri_bound, probes)
    # the heights to search at, to the search grid's step (a layer is usually one height)
    z = np.unique(np.round(layer.xyz_m[:, 2] / settings.reach_step_m) * settings.reach_step_m)
    lo, hi = reach_box(reach, z, ri_bound, settings.reach_extent_m, settings.reach_step_m, track.max_anchor_offset_m())
    bounds = ChartBounds(track.s0, track.s1, lo, hi)
    return LayerProblem(layer.index, track, bounds, validity)


def path_checks(
    nodes: np.ndarray,
    problem: LayerProblem,
    checker: MotionChecker,
    clearance_step_m: float,
    clearance_max_m: float,
) -> dict[str, float]:
    """Dense checks of a finished path: the states the motion checker would check, all of them.

    Parameters
    ----------
    nodes : ndarray, shape (k, 4)
    problem : LayerProblem
    checker : MotionChecker
        Its resolution sets the density of the RI and contact checks.
    clearance_step_m : float
        Exact clearance (slower) is measured at states this far apart in ``s`` and base position.
    clearance_max_m : float
        Clearance is reported up to this cap.

    Returns
    -------
    dict
        ``dense_states``, ``min_ri``, ``valid_fraction`` (1.0: every dense state valid),
        ``contact_states`` (states whose footprint may touch earlier material), ``min_clearance_m``.
    """
    dense = checker.densify(nodes)
    ri = problem.validity.ri(dense)
    flags = problem.validity.reasons(dense)
    sub = MotionChecker(problem.validity, clearance_step_m, np.pi).densify(nodes)
    clearance = problem.validity.clearance(sub, max_m=clearance_max_m)
    return {
        "dense_states": float(len(dense)),
        "min_ri": float(ri.min()),
        "valid_fraction": float(np.mean(flags == 0)),
        "contact_states": float(np.sum((flags & 2) != 0)),
        "reach_fail_states": float(np.sum((flags & 1) != 0)),
        "min_clearance_m": float(clearance.min()),
        "clearance_states": float(len(sub)),
    }
