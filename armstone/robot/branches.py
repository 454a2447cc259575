"""IK branch classes of a 6R arm: shoulder and elbow signs (and the wrist sign, reported apart).

A nozzle pose has several arm configurations; continuous motion cannot pass from one class to
another without crossing a singularity (an outstretched elbow, the wrist centre over joint 1's
axis), which an MPC tracking a layer does not do. The class of a configuration is two signs, read
from its joint frames:

- **shoulder** ``front`` / ``back``: the wrist centre lies ahead of joint 1's axis along link 1's
  facing direction (``x`` of joint 1 turned by ``q1``), or behind it (reaching over the shoulder);
- **elbow** ``up`` / ``down``: the elbow lies above or below the line from the shoulder (joint 2)
  to the wrist centre (joint 5), in world-vertical terms.

Both are unchanged by turning joint 1, so a class found at the map's canonical azimuth holds at
every azimuth. Class ids are ``2 * back + down`` (0 = ``front-up``).

The wrist sign (``q5 > 0`` or not) is *not* part of the class: with the yaw about the nozzle free,
``q5`` passes through 0 by continuous motion (a simulated bowtie layer 1 crossed it 78 times, a
third of its samples on the other side, with no jump), so splitting the map by it would forbid
poses the controller reaches anyway. :func:`wrist_signs` gives it for diagnostics.
"""

from __future__ import annotations

import numpy as np


def branch_classes_from_frames(q: np.ndarray, arm2link: np.ndarray) -> np.ndarray:
    """Class ids of configurations from their link frames.

    Parameters
    ----------
    q : ndarray, shape (..., n)
        Joint angles (joint 1 turns about the arm frame's z axis).
    arm2link : ndarray, shape (..., n + 1, 3 or 4, 4)
        Frames of the moving links (``ArmKinematics.fk_links``); origins of links 2, 3 and 5 are
        the shoulder, the elbow and the wrist centre.

    Returns
    -------
    ndarray of int8, shape (...)
    """
    q = np.asarray(q, dtype=np.float64)
    F = np.asarray(arm2link, dtype=np.float64)
    S, E, W = F[..., 1, :3, 3], F[..., 2, :3, 3], F[..., 4, :3, 3]
    facing = np.stack([np.cos(q[..., 0]), np.sin(q[..., 0])], axis=-1)
    back = np.sum(W[..., :2] * facing, axis=-1) < 0.0
    u = W - S
    u = u / np.maximum(np.linalg.norm(u, axis=-1, keepdims=True), 1e-12)
    e = E - S
    perp = e - np.sum(e * u, axis=-1, keepdims=True) * u
    down = perp[..., 2] < 0.0
    return (2 * back + down).astype(np.int8)


def wrist_signs(q: np.ndarray) -> np.ndarray:
    """``+1`` where ``q5 > 0``, ``-1`` elsewhere (a diagnostic, not a class). (..., n) -> (...) int8."""
    return np.where(np.asarray(q, dtype=np.float64)[..., 4] > 0.0, 1, -1).astype(np.int8)


def branch_classes(kin, q: np.ndarray) -> np.ndarray:
    """Class ids of configurations ``q`` (..., n) of an ``ArmKinematics``. -> (...) int8."""
    q = np.asarray(q, dtype=np.float64)
    return branch_classes_from_frames(q, kin.fk_links(q))
