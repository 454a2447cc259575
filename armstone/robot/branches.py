"""IK branch classes of a 6R arm: shoulder, elbow and wrist signs.

A nozzle pose has several arm configurations; continuous motion cannot pass from one class to
another without crossing a singularity (an outstretched elbow, a wrist at ``q5 = 0``, the wrist
centre over joint 1's axis), which an MPC tracking a layer does not do. The class of a
configuration is three signs, read from its joint frames:

- **shoulder** ``front`` / ``back``: the wrist centre lies ahead of joint 1's axis along link 1's
  facing direction (``x`` of joint 1 turned by ``q1``), or behind it (reaching over the shoulder);
- **elbow** ``up`` / ``down``: the elbow lies above or below the line from the shoulder (joint 2)
  to the wrist centre (joint 5), in world-vertical terms;
- **wrist** ``pos`` / ``neg``: the sign of ``q5``.

All three are unchanged by turning joint 1, so a class found at the map's canonical azimuth holds
at every azimuth. Class ids are ``4 * back + 2 * down + neg`` (0 = ``front-up-pos``).
"""

from __future__ import annotations

import numpy as np

BRANCH_NAMES = tuple(f"{s}-{e}-{w}" for s in ("front", "back") for e in ("up", "down") for w in ("pos", "neg"))


def branch_id(name: str) -> int:
    """The id of a class name (``"front-up-pos"`` -> 0); ValueError names the valid ones."""
    try:
        return BRANCH_NAMES.index(name)
    except ValueError:
        raise ValueError(f"unknown branch class {name!r}; the classes are {', '.join(BRANCH_NAMES)}") from None


def branch_classes_from_frames(q: np.ndarray, arm2link: np.ndarray) -> np.ndarray:
    """Class ids of configurations from their link frames.

    Parameters
    ----------
    q : ndarray, shape (..., n)
        Joint angles (``n >= 5``; joint 1 turns about the arm frame's z axis).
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
    neg = q[..., 4] < 0.0
    return (4 * back + 2 * down + neg).astype(np.int8)


def branch_classes(kin, q: np.ndarray) -> np.ndarray:
    """Class ids of configurations ``q`` (..., n) of an ``ArmKinematics``. -> (...) int8."""
    q = np.asarray(q, dtype=np.float64)
    return branch_classes_from_frames(q, kin.fk_links(q))
