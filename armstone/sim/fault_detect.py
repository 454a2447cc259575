"""Detection of a fault while a layer prints: what the runtime watches, and when it stops extruding.

Each tick :class:`FaultDetector` looks at what the robot's runtime knows and returns why it stops
the print, or None:

- the e-stop is pressed (a signal: at once);
- no pose has arrived for ``pose_timeout_s`` (the localisation's message stream);
- the pose estimate moved further between two ticks than the base can (``jump_m``): a jump;
- while extruding, the estimated base leaves its feasible region by more than ``region_margin_m``
  (``region_margin_rad`` in yaw) on any axis;
- while extruding, the nozzle's error exceeds ``ee_error_m`` for longer than ``ee_window_s``
  (the simulation reads the true nozzle, as a nozzle tracker on the robot would);
- a solve of the MPC fails (the closed loop raises; :mod:`armstone.sim.recovery` catches it).

A stop ends the loop's segment (:func:`armstone.sim.loop.run_layer`'s ``monitor``): from that tick
on nothing is extruded.
"""

from __future__ import annotations

import math

import numpy as np

from armstone.sim.fault_settings import DetectionSettings


class FaultDetector:
    """The runtime's watch over one loop segment (its ``monitor``).

    Parameters
    ----------
    settings : DetectionSettings
    timeline : armstone.sim.timeline.LayerTimeline
        The segment's references (base reference, region bounds, extrusion flags, nozzle reference).
    plant : armstone.sim.faults.FaultyPlant or Plant
        Asked ``estop_active(t)`` when it has that method.
    localisation : armstone.sim.faults.FaultyLocalisation or any
        Its ``pose_age_s`` when it has one.
    region_frame : {"world", "reference"}
        Axes of the regions' x and y bounds.
    """

    def __init__(self, settings: DetectionSettings, timeline, plant, localisation, region_frame: str = "world") -> None:
        self.s, self.tl, self.plant, self.loc = settings, timeline, plant, localisation
        self.reference_frame = region_frame == "reference"
        self.prev_est: np.ndarray | None = None
        self.ee_over_since: float | None = None
        self.margin = np.array([settings.region_margin_m, settings.region_margin_m, settings.region_margin_rad])
        self.ee2 = settings.ee_error_m ** 2

    def __call__(self, k: int, t: float, state, est: np.ndarray) -> str | None:
        s = self.s
        estop = getattr(self.plant, "estop_active", None)
        if estop is not None and estop(t):
            return "e-stop pressed"
        if getattr(self.loc, "pose_age_s", 0.0) > s.pose_timeout_s:
            return f"no pose for {self.loc.pose_age_s:.2f} s > pose_timeout_s = {s.pose_timeout_s} s"
        prev, self.prev_est = self.prev_est, np.array(est, dtype=float)
        if prev is not None:
            d = math.hypot(est[0] - prev[0], est[1] - prev[1])
            if d > s.jump_m:
                return f"the pose estimate jumped {100 * d:.1f} cm in one tick > jump_m = {100 * s.jump_m:.1f} cm"
        tl = self.tl
        if not tl.extruding[k]:
            self.ee_over_since = None
            return None
        dev = np.asarray(est, dtype=float) - tl.base_ref[k]
        dev[2] = (dev[2] + math.pi) % (2.0 * math.pi) - math.pi
        if self.reference_frame:
            c, sn = math.cos(tl.base_ref[k, 2]), math.sin(tl.base_ref[k, 2])
            dev[0], dev[1] = c * dev[0] + sn * dev[1], -sn * dev[0] + c * dev[1]
        over = np.maximum(dev - tl.region_r_plus[k], -dev - tl.region_r_minus[k])
        if np.any(over > self.margin):
            axis = int(np.argmax(over - self.margin))
            return (f"the base left its feasible region on {'xy'[axis] if axis < 2 else 'yaw'} by "
                    f"{over[axis]:.3f} {'m' if axis < 2 else 'rad'}")
        e = state.ee[:3] - tl.ee_ref[k, :3]
        if float(e @ e) > self.ee2:
            if self.ee_over_since is None:
                self.ee_over_since = t
            if t - self.ee_over_since >= s.ee_window_s:
                return (f"nozzle error {1e3 * math.sqrt(float(e @ e)):.1f} mm > ee_error_m = "
                        f"{1e3 * s.ee_error_m:.1f} mm for {t - self.ee_over_since:.2f} s")
        else:
            self.ee_over_since = None
        return None
