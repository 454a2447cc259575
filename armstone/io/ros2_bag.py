"""A ROS 2 bag (MCAP storage) of simulated layers in standard messages, written with ``rosbags``.

Topics, on the run's timeline (:mod:`armstone.io.run_clock`; every layer after the one before):

``/arm/joint_trajectory`` (``trajectory_msgs/msg/JointTrajectory``, one per layer at its start)
    Every tick of the layer as a point: ``positions`` the joint positions (rad), ``velocities``
    the commanded joint velocities (rad/s), ``time_from_start`` from the layer start.
``/base/cmd_vel`` (``geometry_msgs/msg/TwistStamped``, every tick, frame ``base``)
    The commanded base velocity in the base frame: ``linear.x, linear.y`` (m/s), ``angular.z`` (rad/s).
``/tf`` (``tf2_msgs/msg/TFMessage``, ``tf_rate_hz``)
    ``world -> base`` (true pose), ``base -> nozzle`` (true nozzle, sag and jitter included),
    ``world -> nozzle_reference``.
``/reference/nozzle_path``, ``/reference/base_path`` (``nav_msgs/msg/Path``, one per layer at its start, frame ``world``)
    The reference nozzle poses and base poses at ``path_rate_hz``.

ROS quaternions are ``(x, y, z, w)``; armstone's arrays are ``(w, x, y, z)``: converted here.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

TYPES = {
    "/arm/joint_trajectory": "trajectory_msgs/msg/JointTrajectory",
    "/base/cmd_vel": "geometry_msgs/msg/TwistStamped",
    "/tf": "tf2_msgs/msg/TFMessage",
    "/reference/nozzle_path": "nav_msgs/msg/Path",
    "/reference/base_path": "nav_msgs/msg/Path",
}


@dataclass(frozen=True)
class BagLayer:
    """One simulated layer, as the bag needs it (every array sampled at ``t_s``).

    Attributes
    ----------
    t_s : ndarray, shape (n,)
        Time from the layer start, s.
    q : ndarray, shape (n, j)
        Joint positions, rad.
    u_cmd : ndarray, shape (n, 3 + j)
        Commanded ``(v_x, v_y, omega, qd_1 .. qd_j)``, base frame, m/s and rad/s.
    base_true, base_ref : ndarray, shape (n, 3)
        True and reference base pose ``(x, y, yaw)`` in the world.
    ee_true, ee_ref : ndarray, shape (n, 7)
        True and reference nozzle pose ``(x, y, z, qw, qx, qy, qz)`` in the world.
    """

    t_s: np.ndarray
    q: np.ndarray
    u_cmd: np.ndarray
    base_true: np.ndarray
    base_ref: np.ndarray
    ee_true: np.ndarray
    ee_ref: np.ndarray


def base2nozzle(base_xyyaw: np.ndarray, world_nozzle: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The nozzle pose in the base frame, from both in the world.

    Parameters
    ----------
    base_xyyaw : ndarray, shape (n, 3)
    world_nozzle : ndarray, shape (n, 7)
        ``(x, y, z, qw, qx, qy, qz)``.

    Returns
    -------
    xyz : ndarray, shape (n, 3)
    quat_wxyz : ndarray, shape (n, 4)
    """
    b = np.asarray(base_xyyaw, dtype=np.float64)
    p = np.asarray(world_nozzle, dtype=np.float64)
    c, s = np.cos(b[:, 2]), np.sin(b[:, 2])
    dx, dy = p[:, 0] - b[:, 0], p[:, 1] - b[:, 1]
    xyz = np.column_stack([c * dx + s * dy, -s * dx + c * dy, p[:, 2]])
    # q_base^-1 * q_nozzle with q_base a yaw: (cos h, 0, 0, -sin h) times (w, x, y, z).
    ch, sh = np.cos(0.5 * b[:, 2]), np.sin(0.5 * b[:, 2])
    w, x, y, z = p[:, 3], p[:, 4], p[:, 5], p[:, 6]
    q = np.column_stack([ch * w + sh * z, ch * x + sh * y, ch * y - sh * x, ch * z - sh * w])
    return xyz, q


def _every(t_s: np.ndarray, rate_hz: float) -> np.ndarray:
    """Indices of the samples kept at ``rate_hz`` (the first at or after each 1/rate step)."""
    if rate_hz <= 0 or len(t_s) == 0:
        return np.zeros(0, dtype=np.int64)
    slot = np.floor((t_s - t_s[0]) * rate_hz + 1e-9).astype(np.int64)
    keep = np.ones(len(t_s), dtype=bool)
    keep[1:] = slot[1:] != slot[:-1]
    return np.flatnonzero(keep)


def write_ros2_bag(
    path: str | Path,
    layers: Sequence[BagLayer],
    starts_ns: Sequence[int],
    joint_names: Sequence[str],
    *,
    tf_rate_hz: float = 100.0,
    path_rate_hz: float = 10.0,
) -> dict[str, int]:
    """Write the bag folder ``path`` (it must not exist) and return the message count per topic.

    Parameters
    ----------
    layers : sequence of BagLayer
    starts_ns : sequence of int
        Each layer's start on the run's timeline (:func:`armstone.io.run_clock.layer_starts_ns`).
    joint_names : sequence of str
        The arm's joints, in the order of ``q``.
    tf_rate_hz, path_rate_hz : float
        Rate of ``/tf`` and of the reference paths' poses, Hz.
    """
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    if len(layers) != len(starts_ns):
        raise ValueError(f"{len(layers)} layers but {len(starts_ns)} start times")
    ts = get_typestore(Stores.ROS2_HUMBLE)
    T = ts.types
    Time, Duration, Header = T["builtin_interfaces/msg/Time"], T["builtin_interfaces/msg/Duration"], T["std_msgs/msg/Header"]
    Vector3, Quaternion = T["geometry_msgs/msg/Vector3"], T["geometry_msgs/msg/Quaternion"]
    Point, Pose, PoseStamped = T["geometry_msgs/msg/Point"], T["geometry_msgs/msg/Pose"], T["geometry_msgs/msg/PoseStamped"]
    Twist, TwistStamped = T["geometry_msgs/msg/Twist"], T["geometry_msgs/msg/TwistStamped"]
    Transform, TransformStamped = T["geometry_msgs/msg/Transform"], T["geometry_msgs/msg/TransformStamped"]
    TFMessage, PathMsg = T["tf2_msgs/msg/TFMessage"], T["nav_msgs/msg/Path"]
    JointTrajectory, JointTrajectoryPoint = T["trajectory_msgs/msg/JointTrajectory"], T["trajectory_msgs/msg/JointTrajectoryPoint"]

    def stamp(t_ns: int):
        sec, nsec = divmod(int(t_ns), 1_000_000_000)
        return Time(sec=sec, nanosec=nsec)

    def header(t_ns: int, frame: str):
        return Header(stamp=stamp(t_ns), frame_id=frame)

    def quat(wxyz) -> object:
        return Quaternion(x=float(wxyz[1]), y=float(wxyz[2]), z=float(wxyz[3]), w=float(wxyz[0]))

    def yaw_quat(yaw: float) -> object:
        return Quaternion(x=0.0, y=0.0, z=float(np.sin(0.5 * yaw)), w=float(np.cos(0.5 * yaw)))

    def tf(t_ns: int, parent: str, child: str, xyz, q) -> object:
        return TransformStamped(header=header(t_ns, parent), child_frame_id=child,
                                transform=Transform(translation=Vector3(x=float(xyz[0]), y=float(xyz[1]), z=float(xyz[2])),
                                                    rotation=q))

    counts = {topic: 0 for topic in TYPES}
    path = Path(path)
    with Writer(path, version=8, storage_plugin=StoragePlugin.MCAP) as w:
        conns = {topic: w.add_connection(topic, msgtype, typestore=ts) for topic, msgtype in TYPES.items()}

        def put(topic: str, t_ns: int, msg: object) -> None:
            w.write(conns[topic], int(t_ns), ts.serialize_cdr(msg, TYPES[topic]))
            counts[topic] += 1

        for layer, start in zip(layers, starts_ns):
            t = np.asarray(layer.t_s, dtype=np.float64)
            if len(t) == 0:
                continue
            t_ns = start + np.round((t - t[0]) * 1e9).astype(np.int64)
            n_j = len(joint_names)
            q, u = np.asarray(layer.q, float), np.asarray(layer.u_cmd, float)
            if q.shape != (len(t), n_j) or u.shape != (len(t), 3 + n_j):
                raise ValueError(f"q must be ({len(t)}, {n_j}) and u_cmd ({len(t)}, {3 + n_j}); got {q.shape}, {u.shape}")
            # The layer's arm trajectory: one message holding every tick.
            points = []
            for i in range(len(t)):
                sec, nsec = divmod(int(t_ns[i] - start), 1_000_000_000)
                points.append(JointTrajectoryPoint(positions=q[i].copy(), velocities=u[i, 3:].copy(),
                                                   accelerations=np.zeros(0), effort=np.zeros(0),
                                                   time_from_start=Duration(sec=sec, nanosec=nsec)))
            put("/arm/joint_trajectory", start,
                JointTrajectory(header=header(start, "base"), joint_names=list(joint_names), points=points))
            for path_topic, poses in (("/reference/nozzle_path", layer.ee_ref), ("/reference/base_path", layer.base_ref)):
                idx = _every(t, path_rate_hz)
                stamped = []
                for i in idx:
                    p = poses[i]
                    if path_topic == "/reference/nozzle_path":
                        pose = Pose(position=Point(x=float(p[0]), y=float(p[1]), z=float(p[2])), orientation=quat(p[3:]))
                    else:
                        pose = Pose(position=Point(x=float(p[0]), y=float(p[1]), z=0.0), orientation=yaw_quat(p[2]))
                    stamped.append(PoseStamped(header=header(int(t_ns[i]), "world"), pose=pose))
                put(path_topic, start, PathMsg(header=header(start, "world"), poses=stamped))
            bt = np.asarray(layer.base_true, float)
            b2n_xyz, b2n_q = base2nozzle(bt, layer.ee_true)
            ref = np.asarray(layer.ee_ref, float)
            with_tf = np.zeros(len(t), dtype=bool)
            with_tf[_every(t, tf_rate_hz)] = True
            for i in range(len(t)):  # in time order
                tn = int(t_ns[i])
                put("/base/cmd_vel", tn, TwistStamped(
                    header=header(tn, "base"),
                    twist=Twist(linear=Vector3(x=float(u[i, 0]), y=float(u[i, 1]), z=0.0),
                                angular=Vector3(x=0.0, y=0.0, z=float(u[i, 2])))))
                if with_tf[i]:
                    put("/tf", tn, TFMessage(transforms=[
                        tf(tn, "world", "base", (bt[i, 0], bt[i, 1], 0.0), yaw_quat(bt[i, 2])),
                        tf(tn, "base", "nozzle", b2n_xyz[i], quat(b2n_q[i])),
                        tf(tn, "world", "nozzle_reference", ref[i, :3], quat(ref[i, 3:])),
                    ]))
    return counts
