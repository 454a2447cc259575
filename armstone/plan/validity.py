"""isValid(b) of TCPP (Sec. IV-A) and dense motion checks built on it.

A base state ``b = (x, y, theta, s)`` of layer ``L`` is valid when

1. *reach*: the print point ``p(s)`` seen from the base pose has a reachability index
   ``RI >= ri_bound`` (the authors' planner uses 0.4), and
2. *collision*: the base footprint covers no material printed before ``(L, s)``: earlier layers
   whole, this layer up to ``s`` (print order ``order(L, s)``, see :mod:`armstone.task`).

The planner, shortcut, relax and the feasible regions only need the two calls of
:class:`StateValidity`; :class:`TaskValidity` composes them from a reachability map and a
footprint map, and any object with the same two methods (a test corridor, a transit's
footprint-only check) can stand in.
"""

from __future__ import annotations

import math
from typing import Protocol

import numpy as np

from armstone.plan.track import LayerTrack

#: Bit flags returned by :meth:`TaskValidity.reasons`.
REACH = 1
COLLISION = 2

#: Motions with at most this many checked states are checked one state at a time: below it the
#: scalar path is cheaper than a vectorised call. Speed only; results do not depend on it.
_SCALAR_UP_TO = 4
#: Longer motions are checked on every ``_COARSE_STRIDE``-th state first, so that an invalid
#: motion is usually rejected after a fraction of its states. Speed only.
_COARSE_STRIDE = 8


class StateValidity(Protocol):
    """What the planner asks of a validity checker."""

    def is_valid(self, x: float, y: float, theta: float, s: float) -> bool:
        """One state; must be cheap (it is called hundreds of thousands of times)."""
        ...

    def valid_many(self, states: np.ndarray) -> np.ndarray:
        """States ``(x, y, theta, s)`` of shape (n, 4) -> (n,) bool."""
        ...

    def reasons(self, states: np.ndarray) -> np.ndarray:
        """Why each state (n, 4) is invalid: ``REACH | COLLISION`` bits, 0 where valid, (n,) uint8."""
        ...


class ReachLookup(Protocol):
    """The part of :class:`armstone.reach.ReachabilityMap` that isValid uses."""

    def ri_at(self, points_world: np.ndarray, base_xyyaw: np.ndarray, which: str = "print") -> np.ndarray: ...

    def ri_scalar(self, px: float, py: float, pz: float, x: float, y: float, yaw: float) -> float: ...


class FootprintLookup(Protocol):
    """The part of :class:`armstone.task.FootprintMap` that isValid uses."""

    def first_order(self, x: np.ndarray, y: np.ndarray, yaw: np.ndarray) -> np.ndarray: ...

    def first_order_scalar(self, x: float, y: float, yaw: float) -> float: ...

    def clearance(
        self, x: np.ndarray, y: np.ndarray, yaw: np.ndarray, order: np.ndarray, max_m: float = 1.0
    ) -> np.ndarray: ...


class TaskValidity:
    """isValid for one layer: reach to ``p(s)`` and a footprint free of earlier material.

    Parameters
    ----------
    track : LayerTrack
        The layer's print path.
    reach : ReachLookup
        Reachability map (RI of a print point seen from a base pose).
    footprint : FootprintLookup
        Footprint map of the whole printed volume (print order of the earliest material under
        the base footprint).
    order_at_s0 : float
        Print order of this layer's ``s = 0``; the order at ``s`` is ``order_at_s0 + s``.
    ri_bound : float
        Smallest acceptable RI (dimensionless, 0..1), of the map's ``"print"`` set (nozzle-down
        poses, yaw free), the set its scalar lookup reads.
    probes : ndarray, shape (k, 3), optional
        Collision-only probes ``(dx, dy, dyaw)`` in the base frame: the footprint must also be free
        at each probe pose (the authors' planner: +-3 cm ahead, behind, left and right and
        +-0.03 rad, ``to6FakesAround`` in TCPPBasic +RRT/Node.m, used by ``isValid7``).
    """

    def __init__(
        self,
        track: LayerTrack,
        reach: ReachLookup,
        footprint: FootprintLookup,
        order_at_s0: float,
        ri_bound: float,
        probes: np.ndarray | None = None,
    ) -> None:
        self.track = track
        self.reach = reach
        self.footprint = footprint
        self.order_at_s0 = float(order_at_s0)
        self.ri_bound = float(ri_bound)
        self._ri = reach.ri_scalar
        self._fo = footprint.first_order_scalar
        self._p = track.point_scalar
        self.probes = np.zeros((0, 3)) if probes is None else np.asarray(probes, dtype=float).reshape(-1, 3)
        self._probes = [tuple(map(float, r)) for r in self.probes]

    def is_valid(self, x: float, y: float, theta: float, s: float) -> bool:
        px, py, pz = self._p(s)
        if self._ri(px, py, pz, x, y, theta) < self.ri_bound:
            return False
        need = self.order_at_s0 + s
        if self._fo(x, y, theta) < need:
            return False
        if self._probes:
            c, sn = math.cos(theta), math.sin(theta)
            for dx, dy, dyaw in self._probes:
                if self._fo(x + c * dx - sn * dy, y + sn * dx + c * dy, theta + dyaw) < need:
                    return False
        return True

    def _first_order(self, states: np.ndarray) -> np.ndarray:
        """Print order of the earliest material under the footprint and under every probe, (n,)."""
        x, y, th = states[:, 0], states[:, 1], states[:, 2]
        first = self.footprint.first_order(x, y, th)
        c, sn = np.cos(th), np.sin(th)
        for dx, dy, dyaw in self._probes:
            first = np.minimum(first, self.footprint.first_order(x + c * dx - sn * dy, y + sn * dx + c * dy, th + dyaw))
        return first

    def valid_many(self, states: np.ndarray) -> np.ndarray:
        states = np.asarray(states, dtype=float).reshape(-1, 4)
        ok = self.ri(states) >= self.ri_bound
        idx = np.flatnonzero(ok)
        if len(idx):
            sub = states[idx]
            ok[idx] = self._first_order(sub) >= self.order_at_s0 + sub[:, 3]
        return ok

    def reasons(self, states: np.ndarray) -> np.ndarray:
        """Why each state is invalid: ``REACH | COLLISION`` bit flags, 0 where valid, (n,) uint8."""
        states = np.asarray(states, dtype=float).reshape(-1, 4)
        out = np.zeros(len(states), dtype=np.uint8)
        if len(states) == 0:
            return out
        out[self.ri(states) < self.ri_bound] |= REACH
        out[self._first_order(states) < self.order_at_s0 + states[:, 3]] |= COLLISION
        return out

    def ri(self, states: np.ndarray) -> np.ndarray:
        """RI of ``p(s)`` from each base state, (n,) float."""
        states = np.asarray(states, dtype=float).reshape(-1, 4)
        points = self.track.point(states[:, 3])
        return np.asarray(self.reach.ri_at(points, states[:, :3], which="print"), dtype=float)

    def clearance(self, states: np.ndarray, max_m: float) -> np.ndarray:
        """Distance in metres (capped at ``max_m``) from the footprint to material printed before each state, (n,)."""
        states = np.asarray(states, dtype=float).reshape(-1, 4)
        order = self.order_at_s0 + states[:, 3]
        return np.asarray(
            self.footprint.clearance(states[:, 0], states[:, 1], states[:, 2], order, max_m=max_m), dtype=float
        )


def wrap_angle(a: float) -> float:
    """``a`` wrapped to ``[-pi, pi)``."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def unwrap_nodes(nodes: np.ndarray) -> np.ndarray:
    """Copy of a node path (k, 4) whose consecutive yaws differ the short way round (< pi).

    This is the yaw a straight motion between the nodes turns through (see :class:`MotionChecker`).
    """
    nodes = np.array(nodes, dtype=float)
    for i in range(1, len(nodes)):
        nodes[i, 2] = nodes[i - 1, 2] + wrap_angle(nodes[i, 2] - nodes[i - 1, 2])
    return nodes


class MotionChecker:
    """Dense checks of the straight motion between two base states.

    The motion from ``a`` to ``b`` is linear in ``x``, ``y``, ``s`` and in ``theta`` the short way
    round. It is checked at evenly spaced states such that consecutive ones differ by at most
    ``resolution_m`` in base position and in ``s`` (the print point moves at most that far along
    the path) and by at most ``resolution_rad`` in yaw. ``a`` itself is not checked (it is a tree
    node, valid already); ``b`` is.

    Parameters
    ----------
    validity : StateValidity
    resolution_m : float
        Largest step between checked states in base position and in ``s``, metres.
    resolution_rad : float
        Largest step between checked states in yaw, radians.
    require_progress : bool
        Reject motions along which ``s`` does not increase (TCPP). A transit between layers,
        planned at a fixed ``s``, sets this to False.
    """

    def __init__(
        self, validity: StateValidity, resolution_m: float, resolution_rad: float, require_progress: bool = True
    ) -> None:
        if resolution_m <= 0.0 or resolution_rad <= 0.0:
            raise ValueError(f"motion resolutions must be > 0, got {resolution_m} m, {resolution_rad} rad")
        self.validity = validity
        self.resolution_m = float(resolution_m)
        self.resolution_rad = float(resolution_rad)
        self.inv_res_m = 1.0 / resolution_m
        self.inv_res_rad = 1.0 / resolution_rad
        self.require_progress = require_progress
        self.checked_states = 0

    def count(self, a: np.ndarray, b: np.ndarray) -> int:
        """Number of states checked on the motion from ``a`` to ``b`` (both (4,))."""
        dth = abs(wrap_angle(b[2] - a[2]))
        dxy = math.hypot(b[0] - a[0], b[1] - a[1])
        ds = abs(b[3] - a[3])
        return max(1, math.ceil(max(dxy * self.inv_res_m, ds * self.inv_res_m, dth * self.inv_res_rad)))

    def states(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """The states checked on the motion from ``a`` to ``b``: shape (k, 4), ending at ``b``."""
        a = np.asarray(a, dtype=float)
        b = np.asarray(b, dtype=float)
        k = self.count(a, b)
        lam = np.arange(1, k + 1, dtype=float) / k
        d = b - a
        d[2] = wrap_angle(d[2])
        out = a[None, :] + lam[:, None] * d[None, :]
        out[-1] = a + d
        return out

    def check(self, a: np.ndarray, b: np.ndarray) -> bool:
        """True when every checked state of the motion ``a -> b`` is valid."""
        if self.require_progress and not b[3] > a[3]:
            return False
        k = self.count(a, b)
        if k <= _SCALAR_UP_TO:
            d2 = wrap_angle(b[2] - a[2])
            ok = self.validity.is_valid
            for j in range(1, k + 1):
                lam = j / k
                self.checked_states += 1
                if not ok(
                    a[0] + lam * (b[0] - a[0]), a[1] + lam * (b[1] - a[1]), a[2] + lam * d2, a[3] + lam * (b[3] - a[3])
                ):
                    return False
            return True
        states = self.states(a, b)
        coarse = states[_COARSE_STRIDE - 1 :: _COARSE_STRIDE]
        self.checked_states += len(coarse)
        if not np.all(self.validity.valid_many(coarse)):
            return False
        mask = np.ones(len(states), dtype=bool)
        mask[_COARSE_STRIDE - 1 :: _COARSE_STRIDE] = False
        rest = states[mask]
        self.checked_states += len(rest)
        return bool(np.all(self.validity.valid_many(rest)))

    def check_path(self, nodes: np.ndarray) -> bool:
        """True when every motion between consecutive nodes (k, 4) is valid (and the first node)."""
        nodes = np.asarray(nodes, dtype=float)
        if not self.validity.is_valid(*nodes[0]):
            return False
        return all(self.check(nodes[i], nodes[i + 1]) for i in range(len(nodes) - 1))

    def densify(self, nodes: np.ndarray) -> np.ndarray:
        """Every checked state along a node path (k, 4), first node included: shape (m, 4)."""
        nodes = np.asarray(nodes, dtype=float)
        parts = [nodes[:1]] + [self.states(nodes[i], nodes[i + 1]) for i in range(len(nodes) - 1)]
        return np.concatenate(parts, axis=0)
