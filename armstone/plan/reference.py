"""The base reference x_b_ref(t) (Sec. IV-B): the smoothed base path, time-stamped through s.

"Using the process variable s_i, x_b,i is interpolated and time-stamped to match the print
trajectory." The task layer gives ``t(s)`` (its samples ``s_m``, ``t_s``; the print speed is
constant); the reference samples ``t`` uniformly at the MPC's rate, finds ``s(t)`` on the layer and
interpolates the base nodes linearly in ``s`` (the straight motions that TCPP, shortcut and relax
checked).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from armstone.io.artifact_files import LayerFile, open_npz

_FORMAT = "armstone.plan.BaseReference/1"


@dataclass
class BaseReference(LayerFile):
    """A layer's time-stamped base reference.

    Attributes
    ----------
    layer : int
        0-based layer index.
    t_s : ndarray, shape (m,)
        Time from the layer's start, on the task layer's clock (its ``t_s``); uniform at
        ``rate_hz`` except that the last step may be shorter so that the reference ends with the layer.
    xyyaw : ndarray, shape (m, 3)
        Base pose ``x, y`` (m, world) and yaw (rad, unwrapped).
    s_m : ndarray, shape (m,)
        The print path's arc length at each time.
    rate_hz : float
        Sampling rate of ``t_s``.
    nodes : ndarray, shape (k, 4)
        The base path it interpolates, ``x, y, theta, s`` (after shortcut and relax).
    nodes_shortcut : ndarray, shape (j, 4)
        The path after shortcut, before relax (for plots and comparison).
    stats : dict
        Smoothing statistics (floats).
    """

    FILE = "reference.npz"
    WHAT = "the base reference"

    layer: int
    t_s: np.ndarray
    xyyaw: np.ndarray
    s_m: np.ndarray
    rate_hz: float
    nodes: np.ndarray
    nodes_shortcut: np.ndarray
    stats: dict[str, float] = field(default_factory=dict)

    @property
    def quat_wxyz(self) -> np.ndarray:
        """Base orientation as quaternions ``(w, x, y, z)`` about world z, shape (m, 4)."""
        half = 0.5 * self.xyyaw[:, 2]
        z = np.zeros_like(half)
        return np.stack([np.cos(half), z, z, np.sin(half)], axis=1)

    def velocity(self) -> np.ndarray:
        """Finite-difference velocity ``vx, vy`` (m/s, world) and yaw rate (rad/s), shape (m-1, 3)."""
        return np.diff(self.xyyaw, axis=0) / np.diff(self.t_s)[:, None]

    def save(self, path: str | Path) -> None:
        with Path(path).open("wb") as f:
            np.savez(
                f,
                format=np.array(_FORMAT),
                layer=np.array(self.layer),
                t_s=self.t_s,
                xyyaw=self.xyyaw,
                s_m=self.s_m,
                rate_hz=np.array(self.rate_hz),
                nodes=self.nodes,
                nodes_shortcut=self.nodes_shortcut,
                stats=np.array(json.dumps(self.stats, sort_keys=True)),
            )

    @classmethod
    def load(cls, path: str | Path) -> BaseReference:
        with open_npz(path, cls.WHAT) as d:
            if str(d["format"]) != _FORMAT:
                raise ValueError(f"{path}: not a {_FORMAT} file")
            return cls(
                layer=int(d["layer"]),
                t_s=d["t_s"],
                xyyaw=d["xyyaw"],
                s_m=d["s_m"],
                rate_hz=float(d["rate_hz"]),
                nodes=d["nodes"],
                nodes_shortcut=d["nodes_shortcut"],
                stats=json.loads(str(d["stats"])),
            )


def time_grid(t0: float, t1: float, rate_hz: float) -> np.ndarray:
    """Uniform times from ``t0`` at ``rate_hz``, ending exactly at ``t1``: shape (m,)."""
    if rate_hz <= 0.0 or not t1 > t0:
        raise ValueError(f"need rate_hz > 0 and t1 > t0, got {rate_hz}, [{t0}, {t1}]")
    n = int(np.floor((t1 - t0) * rate_hz + 1e-9))
    t = t0 + np.arange(n + 1) / rate_hz
    if t1 - t[-1] > 1e-9:
        t = np.append(t, t1)
    else:
        t[-1] = t1
    return t


def interpolate_nodes(nodes: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Base poses ``x, y, yaw`` (n, 3) at ``s`` (n,) on the straight motions between nodes (k, 4)."""
    nodes = np.asarray(nodes, dtype=float)
    s = np.asarray(s, dtype=float)
    return np.stack([np.interp(s, nodes[:, 3], nodes[:, k]) for k in range(3)], axis=-1)


def time_stamp(
    layer: int,
    nodes: np.ndarray,
    layer_s_m: np.ndarray,
    layer_t_s: np.ndarray,
    rate_hz: float,
    nodes_shortcut: np.ndarray | None = None,
    stats: dict[str, float] | None = None,
) -> BaseReference:
    """Time-stamp a base path (k, 4) on a task layer's clock.

    Parameters
    ----------
    layer : int
    nodes : array-like, shape (k, 4)
        ``x, y, theta, s``; its ``s`` must span the layer's.
    layer_s_m, layer_t_s : array-like, shape (n,)
        The task layer's arc length and time at each sample (both increasing).
    rate_hz : float
        The MPC's rate (the paper: 30 Hz).
    """
    nodes = np.asarray(nodes, dtype=float)
    s_task = np.asarray(layer_s_m, dtype=float)
    t_task = np.asarray(layer_t_s, dtype=float)
    if np.any(np.diff(t_task) <= 0.0):
        raise ValueError("the layer's t_s must increase strictly")
    if nodes[0, 3] > s_task[0] + 1e-9 or nodes[-1, 3] < s_task[-1] - 1e-9:
        raise ValueError(
            f"base path covers s in [{nodes[0, 3]:.6f}, {nodes[-1, 3]:.6f}] m but the layer spans "
            f"[{s_task[0]:.6f}, {s_task[-1]:.6f}] m"
        )
    t = time_grid(float(t_task[0]), float(t_task[-1]), rate_hz)
    s = np.interp(t, t_task, s_task)
    return BaseReference(
        layer=layer,
        t_s=t,
        xyyaw=interpolate_nodes(nodes, s),
        s_m=s,
        rate_hz=float(rate_hz),
        nodes=nodes,
        nodes_shortcut=nodes if nodes_shortcut is None else np.asarray(nodes_shortcut, dtype=float),
        stats=dict(stats or {}),
    )


def motion_stats(ref: BaseReference) -> dict[str, float]:
    """Speed and acceleration the reference implies (finite differences at its rate)."""
    v = ref.velocity()
    speed = np.hypot(v[:, 0], v[:, 1])
    dt_mid = 0.5 * (ref.t_s[2:] - ref.t_s[:-2])
    acc = np.diff(v, axis=0) / dt_mid[:, None] if len(v) > 1 else np.zeros((0, 3))
    lin_acc = np.hypot(acc[:, 0], acc[:, 1])
    return {
        "base_speed_max_mps": float(speed.max()),
        "base_speed_mean_mps": float(speed.mean()),
        "base_yaw_rate_max_radps": float(np.abs(v[:, 2]).max()),
        "base_accel_max_mps2": float(lin_acc.max()) if len(lin_acc) else 0.0,
        "base_accel_p95_mps2": float(np.percentile(lin_acc, 95)) if len(lin_acc) else 0.0,
        "base_yaw_accel_max_radps2": float(np.abs(acc[:, 2]).max()) if len(acc) else 0.0,
        "duration_s": float(ref.t_s[-1] - ref.t_s[0]),
    }
