"""Faults injected into a simulated layer: what happens to the robot, when, for how long.

Each :class:`FaultEvent` names a kind, the layer, its onset and its duration (and, for a drift or a
jump, its size and direction). The kinds, and what they do to the closed loop while active:

- ``base_stall``: the base is held (a cable under a wheel, a blocked motor): it does not move
  whatever it is commanded, and the wheel encoders report standstill.
- ``wheel_slip``: a burst of slip (a wet patch): the base drifts ``size_m`` along
  ``direction_rad`` (world) spread evenly over the burst; the wheel encoders do not see it.
- ``loc_jump``: the localisation jumps by ``size_m`` along ``direction_rad`` and reports the
  offset pose for ``duration_s`` (SLAM relocalised onto a wrong match), then is right again.
- ``loc_dropout``: no pose for ``duration_s``: the controller keeps reading the last one.
- ``estop``: the emergency stop: every command is zero (base and arm), extrusion stops.
- ``mpc_failure``: every MPC solve during the window fails (the solver raises).

:class:`FaultyPlant`, :class:`FaultyLocalisation` and :class:`FaultyController` wrap the loop's
plant, localisation and controller and apply the events of one layer (:class:`LayerFaults`);
nothing in the loop itself knows about them. An onset may be drawn at random
(``t_jitter_s``) from the layer's own stream (:func:`fault_rng`), so the same config gives the
same faults.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from armstone.errors import ArmstoneError
from armstone.sim.fault_settings import FaultEvent

class ForcedSolverFailure(ArmstoneError):
    """The MPC's solve was made to fail (an ``mpc_failure`` fault)."""


def fault_rng(seed: int, layer: int) -> np.random.Generator:
    """The generator of one layer's random fault onsets, from ``(seed, layer)`` only."""
    return np.random.default_rng(np.random.SeedSequence([int(seed), int(layer), 0xFA17]))


@dataclass(frozen=True)
class ActiveFault:
    """An event of the layer with its onset resolved: active on ``[t0_s, t1_s)``."""

    index: int
    kind: str
    t0_s: float
    t1_s: float
    size_m: float
    direction_rad: float

    def active(self, t: float) -> bool:
        return self.t0_s <= t < self.t1_s

    def as_dict(self) -> dict:
        return {"index": self.index, "kind": self.kind, "t_s": self.t0_s, "duration_s": self.t1_s - self.t0_s,
                "size_m": self.size_m, "direction_rad": self.direction_rad}


class LayerFaults:
    """The events of one layer, onsets resolved (in the order given), and queries by time."""

    def __init__(self, events: list[FaultEvent] | tuple[FaultEvent, ...], layer: int, seed: int,
                 t_start_s: float = 0.0) -> None:
        rng = fault_rng(seed, layer)
        self.items: list[ActiveFault] = []
        for i, e in enumerate(events):
            if e.layer != layer:
                continue
            t0 = t_start_s + e.t_s + (float(rng.uniform(0.0, e.t_jitter_s)) if e.t_jitter_s > 0 else 0.0)
            self.items.append(ActiveFault(i, e.kind, t0, t0 + e.duration_s, e.size_m, e.direction_rad))

    def __bool__(self) -> bool:
        return bool(self.items)

    def active(self, kind: str, t: float) -> ActiveFault | None:
        """The first event of ``kind`` active at ``t``, or None."""
        for f in self.items:
            if f.kind == kind and f.active(t):
                return f
        return None

    def any_active(self, t: float) -> ActiveFault | None:
        for f in self.items:
            if f.active(t):
                return f
        return None

    def cleared_at(self, t: float) -> float:
        """When every event active at or begun before ``t`` has ended, s (``t`` when none is active)."""
        ends = [f.t1_s for f in self.items if f.t0_s <= t + 1e-9 and f.t1_s > t]
        return max(ends, default=t)

    def as_list(self) -> list[dict]:
        return [f.as_dict() for f in self.items]


class FaultyPlant:
    """The plant with the layer's base stalls, slip bursts and e-stops applied (everything else passes)."""

    def __init__(self, plant, faults: LayerFaults) -> None:
        self.plant, self.faults = plant, faults
        self._zero: np.ndarray | None = None

    def __getattr__(self, name):
        return getattr(self.plant, name)

    def estop_active(self, t: float) -> bool:
        return self.faults.active("estop", t) is not None

    def step(self, u_cmd: np.ndarray):
        p, f = self.plant, self.faults
        t, dt = p.t, p.dt
        if f.active("estop", t) is not None:
            if self._zero is None:
                self._zero = np.zeros_like(u_cmd)
            u_cmd = self._zero
        if f.active("base_stall", t) is not None:
            u_cmd = np.concatenate([np.zeros(3), u_cmd[3:]])
            p.base.reset()  # wheels held: at rest, stuck, no command in flight
        slip = f.active("wheel_slip", t)
        if slip is not None:
            span = max(slip.t1_s - slip.t0_s, dt)
            step = slip.size_m * dt / span
            p.displace_base(step * math.cos(slip.direction_rad), step * math.sin(slip.direction_rad))
        return p.step(u_cmd)


class FaultyLocalisation:
    """The localisation with the layer's jumps and dropouts applied.

    ``pose_age_s`` is how old the pose the controller reads is (0 while poses arrive).
    """

    def __init__(self, localisation, faults: LayerFaults) -> None:
        self.inner, self.faults = localisation, faults
        self.last: np.ndarray | None = None
        self.pose_age_s = 0.0

    def reset(self, true_xyyaw: np.ndarray) -> np.ndarray:
        self.last = self.inner.reset(true_xyyaw)
        self.pose_age_s = 0.0
        return self.last

    def update(self, t_s: float, true_xyyaw: np.ndarray, odom_vel: np.ndarray, dt_s: float) -> np.ndarray:
        est = self.inner.update(t_s, true_xyyaw, odom_vel, dt_s)  # the source keeps running underneath
        if self.faults.active("loc_dropout", t_s) is not None and self.last is not None:
            self.pose_age_s += dt_s
            return self.last.copy()
        self.pose_age_s = 0.0
        jump = self.faults.active("loc_jump", t_s)
        if jump is not None:
            est = est + np.array([jump.size_m * math.cos(jump.direction_rad),
                                  jump.size_m * math.sin(jump.direction_rad), 0.0])
        self.last = est
        return est


class FaultyController:
    """The controller whose solves fail while an ``mpc_failure`` event is active."""

    def __init__(self, controller, faults: LayerFaults) -> None:
        self.inner, self.faults = controller, faults
        self.barrier_names = controller.barrier_names
        planned = getattr(controller, "planned_nozzle_speed", None)
        if planned is not None:  # the loop records the plan's nozzle speed for the extruder (armstone.sim.loop)
            self.planned_nozzle_speed = planned

    def reset(self, t: float, x: np.ndarray) -> None:
        self.inner.reset(t, x)

    def update(self, t: float, x: np.ndarray):
        f = self.faults.active("mpc_failure", t)
        if f is not None:
            raise ForcedSolverFailure(f"forced solver failure (fault {f.index}, mpc_failure at t = {f.t0_s:.2f} s)")
        return self.inner.update(t, x)

    def last_iterations(self) -> int:
        return self.inner.last_iterations()

    def last_barrier(self) -> np.ndarray:
        return self.inner.last_barrier()
