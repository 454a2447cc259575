"""Retiming a print path so the nozzle slows where it turns (issue 17, item 3's option).

The task gives ``t(s)`` at a constant print speed. :func:`speed_profile` is the standard time-optimal
parameterisation of a path by a speed profile under two limits: the curvature limit
``v <= sqrt(a_lat / kappa)`` (a lateral acceleration) and, along the path, ``|dv/dt| <= a_t`` (a
forward pass, then a backward pass: ``v_{i+1}^2 <= v_i^2 + 2 a_t ds``), never above the task's own
speed. :func:`retimed_clock` integrates it into the new time of each sample (constant acceleration
between samples) and :class:`Retiming` maps any time on the task's clock onto the new one through
``s`` (the base reference, the feasible regions and the extruder's on/off all follow the path's
position, not the clock). A straight path at the print speed keeps its clock exactly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armstone.plan.retime_settings import RetimeSettings


def turn_curvature(xyz_m: np.ndarray, s_m: np.ndarray, window_m: float) -> np.ndarray:
    """Curvature at each sample, 1/m: the angle between the chords from half a window of arc behind to
    the sample and from it to half a window ahead, over half the window (exact on a circle: the chords'
    directions differ by the arc's angle; a corner is spread over the window, so it is finite). Ends take
    what is left of the window.

    Parameters
    ----------
    xyz_m : array-like, shape (n, 3) or (n, 2)
        The path's samples.
    s_m : array-like, shape (n,)
        Their arc length, strictly increasing.
    window_m : float

    Returns
    -------
    ndarray, shape (n,)
    """
    p = np.asarray(xyz_m, dtype=np.float64)
    s = np.asarray(s_m, dtype=np.float64)
    if p.ndim != 2 or len(p) != len(s):
        raise ValueError(f"need xyz_m of shape (n, d) and s_m of shape (n,), got {p.shape} and {s.shape}")
    if len(s) > 1 and np.any(np.diff(s) <= 0):
        raise ValueError("s_m must increase strictly")
    half = 0.5 * window_m
    s_back, s_ahead = np.maximum(s - half, s[0]), np.minimum(s + half, s[-1])
    at = lambda q: np.stack([np.interp(q, s, p[:, j]) for j in range(p.shape[1])], axis=1)  # noqa: E731
    a, b = p - at(s_back), at(s_ahead) - p
    cross = np.linalg.norm(np.cross(a, b), axis=1) if p.shape[1] == 3 else np.abs(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])
    angle = np.arctan2(cross, np.einsum("ij,ij->i", a, b))
    arc = 0.5 * (s_ahead - s_back)  # the chords' arcs, each half a window
    ok = (np.linalg.norm(a, axis=1) > 0) & (np.linalg.norm(b, axis=1) > 0)
    return np.where(ok, angle / np.where(ok, arc, 1.0), 0.0)


def speed_profile(s_m: np.ndarray, v_cap_mps: np.ndarray, kappa_per_m: np.ndarray, lateral_accel_mps2: float,
                  tangential_accel_mps2: float) -> np.ndarray:
    """The fastest speed at each sample under the caps, the curvature limit and the acceleration limit
    along the path (forward pass, then backward pass). The ends keep their caps (the task's reference
    starts and ends at its speed).

    Parameters
    ----------
    s_m, v_cap_mps, kappa_per_m : array-like, shape (n,)
        Arc length (increasing), the speed the task asks for (> 0), and the curvature (>= 0).
    lateral_accel_mps2, tangential_accel_mps2 : float
        Both > 0.

    Returns
    -------
    ndarray, shape (n,)
        Speeds, m/s, each > 0 and at most its cap.
    """
    s = np.asarray(s_m, dtype=np.float64)
    cap = np.asarray(v_cap_mps, dtype=np.float64)
    kappa = np.asarray(kappa_per_m, dtype=np.float64)
    if np.any(cap <= 0) or np.any(kappa < 0):
        raise ValueError("need v_cap_mps > 0 and kappa_per_m >= 0")
    if not (lateral_accel_mps2 > 0 and tangential_accel_mps2 > 0):
        raise ValueError(f"need accelerations > 0, got {lateral_accel_mps2}, {tangential_accel_mps2}")
    v2 = np.minimum(cap**2, lateral_accel_mps2 / np.maximum(kappa, 1e-300))
    two_a_ds = 2.0 * tangential_accel_mps2 * np.diff(s)
    for i in range(1, len(v2)):  # may not speed up faster than a_t
        v2[i] = min(v2[i], v2[i - 1] + two_a_ds[i - 1])
    for i in range(len(v2) - 2, -1, -1):  # nor slow down
        v2[i] = min(v2[i], v2[i + 1] + two_a_ds[i])
    return np.sqrt(v2)


def retimed_clock(s_m: np.ndarray, v_mps: np.ndarray, t0_s: float = 0.0) -> np.ndarray:
    """The time at each sample of a path run at speeds ``v_mps`` (constant acceleration between samples:
    ``dt = 2 ds / (v_i + v_{i+1})``), from ``t0_s``; shape (n,), strictly increasing."""
    ds = np.diff(np.asarray(s_m, dtype=np.float64))
    v = np.asarray(v_mps, dtype=np.float64)
    return t0_s + np.concatenate([[0.0], np.cumsum(2.0 * ds / (v[:-1] + v[1:]))])


@dataclass(frozen=True)
class Retiming:
    """A layer's new clock: the time of each of its samples on the task's clock and on the new one.

    Attributes
    ----------
    t_task_s, t_new_s : ndarray, shape (n,)
        Both strictly increasing, the same first value.
    v_mps : ndarray, shape (n,)
        The planned speed at each sample.
    """

    t_task_s: np.ndarray
    t_new_s: np.ndarray
    v_mps: np.ndarray

    def new_time(self, t_task_s: np.ndarray) -> np.ndarray:
        """Times on the task's clock mapped onto the new one (linearly between samples, the same
        ``s``; beyond the last sample shifted by the layer's added time)."""
        t = np.asarray(t_task_s, dtype=np.float64)
        out = np.interp(t, self.t_task_s, self.t_new_s)
        late = t > self.t_task_s[-1]
        return np.where(late, t + (self.t_new_s[-1] - self.t_task_s[-1]), out)

    @property
    def added_s(self) -> float:
        """What retiming adds to the layer, s."""
        return float((self.t_new_s[-1] - self.t_new_s[0]) - (self.t_task_s[-1] - self.t_task_s[0]))


def retime_layer(xyz_m: np.ndarray, s_m: np.ndarray, t_s: np.ndarray, settings: RetimeSettings) -> Retiming:
    """Retime a layer's samples (the task's ``xyz_m`` (n, 3), ``s_m``, ``t_s``, both (n,) strictly
    increasing): the speed the task asks for on each sample's stretches caps the profile of
    :func:`speed_profile` on the curvature of :func:`turn_curvature`."""
    s = np.asarray(s_m, dtype=np.float64)
    t = np.asarray(t_s, dtype=np.float64)
    if len(s) < 2:
        return Retiming(t.copy(), t.copy(), np.zeros(len(s)))
    if np.any(np.diff(t) <= 0):
        raise ValueError("the layer's t_s must increase strictly")
    seg = np.diff(s) / np.diff(t)
    cap = np.minimum(np.concatenate([[seg[0]], seg]), np.concatenate([seg, [seg[-1]]]))
    kappa = turn_curvature(xyz_m, s, settings.curvature_window_m)
    v = speed_profile(s, cap, kappa, settings.lateral_accel_mps2, settings.tangential_accel_mps2)
    t_new = retimed_clock(s, v, float(t[0]))
    return Retiming(t.copy(), t_new, v)
