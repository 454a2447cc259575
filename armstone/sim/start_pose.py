"""The arm's configuration at a layer's start: the nozzle on the first print point, its axis along
the reference's nozzle axis (yaw about the nozzle free), from the base's start pose.

The robot package's :class:`~armstone.robot.ik.NozzleIK` solves it (placo; joint limits and
self-collision respected, restarts from seeded draws); an unreachable first point is the user's
input to fix, so it is reported as :class:`~armstone.errors.InputError`.
"""

from __future__ import annotations

import numpy as np

from armstone.errors import InputError
from armstone.robot.model import RobotModel
from armstone.robot.rotations import matrix_from_quat_wxyz


def start_configuration(
    model: RobotModel,
    base_xyyaw: np.ndarray,
    nozzle_xyz_m: np.ndarray,
    nozzle_quat_wxyz: np.ndarray,
    *,
    seed: int = 0,
    candidate_seeds: int = 192,
    restarts: int = 16,
    branch: str | None = None,
) -> np.ndarray:
    """Joint positions putting the nozzle on ``nozzle_xyz_m`` with the axis of ``nozzle_quat_wxyz``.

    Parameters
    ----------
    model : RobotModel
    base_xyyaw : ndarray, shape (3,)
        The base pose, held.
    nozzle_xyz_m : ndarray, shape (3,)
        Target nozzle tip in the world.
    nozzle_quat_wxyz : ndarray, shape (4,)
        Target nozzle orientation; only its z axis matters.
    seed : int
        Seed of the IK's restarts.
    candidate_seeds, restarts : int
        How hard the IK searches (see :class:`~armstone.robot.ik.NozzleIK`). Beside the base the only
        collision-free branch is often a rare one; the reachability map counts it, so the start
        search must find it too.
    branch : str, optional
        Only a solution of this IK branch class (:mod:`armstone.robot.branches`) counts: the class
        the layer was planned for, which the MPC cannot leave while it prints.

    Returns
    -------
    q : ndarray, shape (n_joints,)

    Raises
    ------
    InputError
        If no collision-free solution within the joint limits reaches the point.
    """
    from armstone.robot.branch_names import branch_id
    from armstone.robot.ik import NozzleIK

    axis = matrix_from_quat_wxyz(np.asarray(nozzle_quat_wxyz, dtype=np.float64))[:, 2]
    cls = None if branch is None else branch_id(branch)
    ik = NozzleIK(model, seed=seed, candidate_seeds=candidate_seeds, restarts=restarts)
    res = ik.solve_world(np.asarray(nozzle_xyz_m, float), np.asarray(base_xyyaw, float), axis, branch=cls)
    if not res.success:
        why = f"in self-collision ({res.collisions})" if res.collisions else f"{res.pos_err_m * 1e3:.1f} mm short"
        if branch is not None:
            why += f"; only IK branch class {branch!r} was accepted, the class the layer was planned in"
        raise InputError(
            f"the first print point {np.round(nozzle_xyz_m, 4).tolist()} cannot be reached from the base start "
            f"pose {np.round(base_xyyaw, 4).tolist()} (best IK answer {why}); move the base start or give the "
            "arm's start configuration (q_start)"
        )
    return centred_in_range(res.q, model.q_lower, model.q_upper)


def centred_in_range(q: np.ndarray, q_lower: np.ndarray, q_upper: np.ndarray) -> np.ndarray:
    """The same arm pose with each joint turned by whole turns toward the middle of its range.

    Joints with more than a turn of range (the xArm's 1, 4 and 6 span +-2 pi) reach the same pose at
    ``q`` and ``q +- 2 pi``; IK may return the one at a limit, where the MPC's joint barrier would
    start at its boundary.

    Parameters
    ----------
    q, q_lower, q_upper : ndarray, shape (n,)

    Returns
    -------
    ndarray, shape (n,)
    """
    q = np.asarray(q, dtype=np.float64).copy()
    mid = 0.5 * (np.asarray(q_lower) + np.asarray(q_upper))
    turns = np.round((mid - q) / (2.0 * np.pi))
    shifted = q + 2.0 * np.pi * turns
    ok = (shifted >= q_lower) & (shifted <= q_upper)
    q[ok] = shifted[ok]
    return q
