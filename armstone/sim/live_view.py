"""A layer shown live while it is simulated, through a Foxglove SDK context a live server serves.

:class:`LivePlant` wraps the plant: after each step it hands the true state to :class:`LiveView`,
which publishes, on the run's timeline, ``/tf`` (``world -> base``, ``base -> nozzle_true`` and
every URDF joint at ``rate_hz`` of simulated time), the bead laid so far (``/scene/bead``, once a
simulated second), and at the layer's start (and every ``repeat_s`` for late viewers) the robot
(``/robot_description``, ``/scene/robot``) and the layer's reference path. Nothing here touches the
layer's files: the MCAP log is written afterwards from the trace, the same with or without a live
view.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from armstone.io.foxglove_log import FoxgloveLog, encode_frame_transforms
from armstone.sim.log_robot import RobotForLog, link_frames


class LiveView:
    """Publish layers as they run into ``context`` (see :func:`armstone.io.foxglove_live.live_context`).

    Parameters
    ----------
    context : foxglove.Context
    robot : RobotForLog, optional
    rate_hz : float
        Frames a second of simulated time.
    repeat_s : float
        The robot and the reference are published again this often (simulated s).
    bead_width_m : float
    """

    def __init__(self, context: Any, robot: RobotForLog | None, *, rate_hz: float = 30.0, repeat_s: float = 5.0,
                 bead_width_m: float = 0.006, base_size_m=(0.8, 0.62, 0.3)) -> None:
        self.log = FoxgloveLog(None, context=context)
        self.robot, self.rate_hz, self.repeat_s = robot, rate_hz, repeat_s
        self.bead_width_m, self.base_size_m = bead_width_m, base_size_m
        self.layer, self.start_ns, self.dt_s, self.k = 0, 0, 0.01, 0
        self._next_tf = self._next_bead = self._next_static = 0.0
        self._bead: list[np.ndarray] = []
        self._bead_from = 0
        self._path = np.zeros((0, 3))
        self._base_path = np.zeros((0, 3))

    def announce(self) -> None:
        """Advertise the ``/tf`` channel before the first frame, so a client can subscribe before the
        layer starts (the channels are otherwise made at their first message)."""
        from foxglove.messages import FrameTransforms

        s = FrameTransforms.get_schema()
        self.log.channel("/tf", s.name, s.encoding, s.data, "protobuf")

    def begin_layer(self, layer: int, start_ns: int, dt_s: float, print_path_xyz: np.ndarray,
                    base_path_xyyaw: np.ndarray) -> None:
        """A new layer starts at ``start_ns`` on the run's timeline; the plant steps every ``dt_s``."""
        self.layer, self.start_ns, self.dt_s, self.k = layer, int(start_ns), float(dt_s), 0
        self._next_tf = self._next_bead = self._next_static = 0.0
        self._bead, self._bead_from = [], 0
        self._path = np.asarray(print_path_xyz, dtype=float)
        self._base_path = np.asarray(base_path_xyyaw, dtype=float)
        self.log.log(self.start_ns, 2, f"layer {layer}: started")

    def _now_ns(self) -> int:
        return self.start_ns + int(round(self.k * self.dt_s * 1e9))

    def _static(self, t_ns: int) -> None:
        from armstone.sim.layer_log import line_entity, robot_entities, thin_polyline

        if self.robot is not None:
            self.log.robot_description(t_ns, self.robot.urdf)
        self.log.scene("/scene/robot", t_ns, robot_entities(t_ns, self.robot, self.base_size_m, self.bead_width_m))
        base = np.column_stack([self._base_path[:, :2], np.zeros(len(self._base_path))])
        self.log.scene("/scene/reference", t_ns, [
            line_entity(t_ns, "print_path", "world", thin_polyline(self._path, 0.005), (0.2, 0.5, 1.0, 0.6), self.bead_width_m),
            line_entity(t_ns, "base_reference", "world", thin_polyline(base, 0.005), (0.2, 0.8, 0.3, 0.8), 0.01)])

    def step(self, state: Any) -> None:
        """The plant's true state after a step (``base_xyyaw``, ``q``, ``ee``)."""
        from armstone.io.ros2_bag import base2nozzle
        from armstone.sim.layer_log import line_entity

        self.k += 1
        t_s = self.k * self.dt_s
        t_ns = self._now_ns()
        ee = np.asarray(state.ee, dtype=float)
        self._bead.append(ee[:3].copy())
        if t_s + 1e-9 >= self._next_static:
            self._static(t_ns)
            self._next_static += self.repeat_s
        if t_s + 1e-9 >= self._next_tf:
            self._next_tf += 1.0 / self.rate_hz
            b = np.asarray(state.base_xyyaw, dtype=float)[None]
            p, q = base2nozzle(b, ee[None])
            h = 0.5 * b[0, 2]
            frames = [("world", "base"), ("base", "nozzle_true")]
            xyz = [np.array([b[0, 0], b[0, 1], 0.0]), p[0]]
            quat = [np.array([np.cos(h), 0.0, 0.0, np.sin(h)]), q[0]]
            if self.robot is not None:
                lf, lx, lq = link_frames(self.robot, np.asarray(state.q, dtype=float)[None])
                frames += [("base", self.robot.root_link), *lf]
                xyz += [np.zeros(3), *lx[0]]
                quat += [np.array([1.0, 0.0, 0.0, 0.0]), *lq[0]]
            xyz_a, quat_a = np.stack(xyz)[None], np.stack(quat)[None]
            xyzw = np.concatenate([quat_a[..., 1:], quat_a[..., :1]], axis=-1)
            self.log.transforms("/tf", np.array([t_ns]), encode_frame_transforms(np.array([t_ns]), frames, xyz_a, xyzw))
        if t_s + 1e-9 >= self._next_bead:
            self._next_bead += 1.0
            pts = np.asarray(self._bead[max(self._bead_from - 1, 0):])
            if len(pts) >= 2:
                self.log.scene("/scene/bead", t_ns, [line_entity(t_ns, f"layer{self.layer}_bead{self.k:08d}", "world",
                                                                  pts, (0.85, 0.35, 0.25, 1.0), self.bead_width_m)])
            self._bead_from = len(self._bead)

    def end_layer(self, status: str) -> None:
        self.log.log(self._now_ns(), 2 if status == "complete" else 4, f"layer {self.layer}: {status}")

    def close(self) -> None:
        self.log.close()


class LivePlant:
    """A plant that shows each step in a :class:`LiveView`; everything else is the wrapped plant's."""

    def __init__(self, plant: Any, view: LiveView) -> None:
        self._plant, self._view = plant, view

    def step(self, u: np.ndarray) -> Any:
        state = self._plant.step(u)
        self._view.step(state)
        return state

    def __getattr__(self, name: str) -> Any:
        return getattr(self._plant, name)
