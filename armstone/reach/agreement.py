"""How well the map predicts direct IK: random print points, RI above the bound vs placo IK success.

Points are drawn uniformly (seeded) in the annulus around joint 1's axis that the arm could
reach by distance alone (out to the map's reach bound), at print heights, outside the base
footprint; each is judged twice: the map says reachable when its print-set RI is at least
``ri_bound`` (from base pose (0, 0, 0)); :class:`armstone.robot.NozzleIK` says reachable when it
finds a collision-free solution with the nozzle exactly along -z. The two questions differ on
purpose -- RI >= 0.4 asks for a margin of tilts around -z -- so agreement is high but not 1.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

MapFn = Callable[[Callable[[Any], Any], Iterable[Any]], Iterable[Any]]


def sample_print_points(model, reach_m: float, n: int, rng: np.random.Generator,
                        z_range_m: tuple[float, float]) -> np.ndarray:
    """Uniform print points around the arm out to ``reach_m`` from joint 1's axis (the map's
    ``reach_bound_m``), outside the footprint. Shape (n, 3), base frame."""
    reach = float(reach_m)
    centre = model.base2arm[:2, 3]
    half = 0.5 * model.base_size_m[:2]
    out = np.zeros((0, 3))
    while len(out) < n:
        m = 2 * n
        r = reach * np.sqrt(rng.random(m))
        a = rng.uniform(-np.pi, np.pi, m)
        p = np.column_stack([centre[0] + r * np.cos(a), centre[1] + r * np.sin(a), rng.uniform(*z_range_m, m)])
        under = (np.abs(p[:, 0]) <= half[0]) & (np.abs(p[:, 1]) <= half[1])
        out = np.concatenate([out, p[~under]])
    return out[:n]


def _ik_chunk(args: tuple[str, np.ndarray, dict]) -> np.ndarray:
    """Worker: NozzleIK success of each point (base frame). Module level so that it pickles."""
    from armstone.robot.ik import NozzleIK
    from armstone.robot.model import RobotModel

    robot_json, points, kwargs = args
    ik = NozzleIK(RobotModel.load(robot_json), **kwargs)
    return np.array([ik.solve(p).success for p in points], dtype=bool)


@dataclass
class AgreementPlan:
    """The agreement check split into its IK pieces of work (:attr:`tasks`, ``(fn, arg)`` pairs for
    ``map_fn(call_task, ...)``; they need the robot only, not the map, so they may run beside the
    map's chunks) and the comparison with the map (:meth:`finish`)."""

    points: np.ndarray  # (n, 3) base frame
    ri_bound: float
    tasks: list[tuple[Callable[[Any], Any], Any]] = field(default_factory=list)

    def finish(self, rm, ik_results: Iterable[np.ndarray]) -> dict[str, Any]:
        """The verdicts of the map ``rm`` beside those of the tasks' IK (results in task order)."""
        pts = self.points
        ri = rm.ri_at(pts, np.zeros_like(pts), which="print")
        ik = np.concatenate([np.zeros(0, dtype=bool), *ik_results])
        irm = ri >= self.ri_bound
        return {
            "agreement": float(np.mean(irm == ik)),
            "agreement_any": float(np.mean((ri > 0) == ik)),
            "irm_yes_ik_yes": int(np.sum(irm & ik)),
            "irm_yes_ik_no": int(np.sum(irm & ~ik)),
            "irm_no_ik_yes": int(np.sum(~irm & ik)),
            "irm_no_ik_no": int(np.sum(~irm & ~ik)),
            "n_points": int(len(pts)),
            "points": pts,
            "ri": ri,
            "ik": ik,
        }


def plan_agreement(
    robot_json: str | Path,
    reach_m: float,
    *,
    n_points: int = 2000,
    seed: int = 0,
    ri_bound: float = 0.4,
    z_range_m: tuple[float, float] = (0.01, 0.05),
    ik_kwargs: dict | None = None,
    chunks: int = 8,
) -> AgreementPlan:
    """The points of :func:`ik_agreement` and its IK tasks (parameters as there; ``reach_m`` the
    map's ``reach_bound_m``). NozzleIK's answer for a point does not depend on the others
    (fresh seeds per call), so the chunking does not change the verdicts."""
    from armstone.robot.model import RobotModel

    model = RobotModel.load(robot_json)
    rng = np.random.default_rng(seed)
    pts = sample_print_points(model, reach_m, n_points, rng, z_range_m)
    parts = np.array_split(pts, max(1, min(chunks, len(pts))))
    tasks = [(_ik_chunk, (str(robot_json), p, dict(ik_kwargs or {}))) for p in parts]
    return AgreementPlan(points=pts, ri_bound=ri_bound, tasks=tasks)


def ik_agreement(
    robot_json: str | Path,
    rm,
    *,
    n_points: int = 2000,
    seed: int = 0,
    ri_bound: float = 0.4,
    z_range_m: tuple[float, float] = (0.01, 0.05),
    ik_kwargs: dict | None = None,
    chunks: int = 8,
    map_fn: MapFn = map,
) -> dict[str, Any]:
    """Compare the map's verdict with direct IK on random print points.

    Parameters
    ----------
    robot_json : str or Path
        The robot model (workers load it themselves: placo objects do not pickle).
    rm : ReachabilityMap
    n_points : int
    seed : int
    ri_bound : float
        The planner's RI lower bound (0.4, as the authors' planner).
    z_range_m : (float, float)
        Heights of the points above the floor (the paper's layers: 6 mm each plus a 1 cm lift).
    ik_kwargs : dict, optional
        :class:`NozzleIK` keywords (tolerances, restarts).
    chunks : int
        Pieces the points are split into for ``map_fn``.
    map_fn : callable

    Returns
    -------
    dict
        ``agreement`` (fraction), ``agreement_any`` (RI > 0 vs IK), the confusion counts
        ``irm_yes_ik_yes`` ..., ``n_points``, and the arrays ``points``, ``ri``, ``ik``.
    """
    plan = plan_agreement(robot_json, float(rm.stats.get("reach_bound_m", 0.9)), n_points=n_points, seed=seed,
                          ri_bound=ri_bound, z_range_m=z_range_m, ik_kwargs=ik_kwargs, chunks=chunks)
    return plan.finish(rm, map_fn(_ik_chunk, [arg for _, arg in plan.tasks]))
