"""The ROS 2 bag: read back with rosbags' own reader (types, counts, timeline), same bytes for the same input."""

from __future__ import annotations

import numpy as np
import pytest

from armstone.io.ros2_bag import TYPES, BagLayer, base2nozzle, write_ros2_bag
from armstone.io.run_clock import layer_starts_ns, run_start_ns

JOINTS = [f"joint{i}" for i in range(1, 7)]


def _layer(rng, n: int) -> BagLayer:
    t = np.arange(n) * 0.01
    yaw = rng.uniform(-np.pi, np.pi, n)
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    ee = np.column_stack([rng.normal(size=(n, 3)), q])
    base = np.column_stack([rng.normal(size=(n, 2)), yaw])
    return BagLayer(t, rng.normal(size=(n, 6)), rng.normal(size=(n, 9)), base, base + 0.01, ee, ee)


def test_bag_reads_back_with_types_counts_and_one_timeline(tmp_path):
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    rng = np.random.default_rng(0)
    layers = [_layer(rng, 230), _layer(rng, 120)]
    start = run_start_ns("2026-01-01T00:00:00Z")
    starts = layer_starts_ns([L.t_s[-1] for L in layers], 0.01, start)
    counts = write_ros2_bag(tmp_path / "bag", layers, starts, JOINTS, tf_rate_hz=50.0, path_rate_hz=10.0)
    ts = get_typestore(Stores.ROS2_HUMBLE)
    with Reader(tmp_path / "bag") as r:
        got = {c.topic: (c.msgtype, c.msgcount) for c in r.connections}
        assert {t: m for t, (m, _) in got.items()} == TYPES
        assert {t: n for t, (_, n) in got.items()} == counts
        assert counts["/base/cmd_vel"] == 350
        assert counts["/tf"] == 115 + 60          # 50 Hz of 100 Hz ticks
        assert counts["/arm/joint_trajectory"] == counts["/reference/nozzle_path"] == 2
        cmd_t, traj = [], []
        for conn, t_ns, raw in r.messages():
            msg = ts.deserialize_cdr(raw, conn.msgtype)
            if conn.topic == "/base/cmd_vel":
                cmd_t.append(t_ns)
                assert msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec == t_ns
            elif conn.topic == "/arm/joint_trajectory":
                traj.append(msg)
    assert list(traj[0].joint_names) == JOINTS
    assert len(traj[0].points) == 230 and len(traj[1].points) == 120
    np.testing.assert_allclose(traj[1].points[5].positions, layers[1].q[5])
    np.testing.assert_allclose(traj[1].points[5].velocities, layers[1].u_cmd[5, 3:])
    # One timeline: layer 1 starts one tick after layer 0's last sample; every step is 10 ms.
    assert cmd_t[0] == start == 1767225600 * 10**9
    np.testing.assert_array_equal(np.diff(cmd_t), 10_000_000)
    assert (tmp_path / "bag" / "metadata.yaml").is_file() and (tmp_path / "bag" / "bag.mcap").is_file()


def test_same_input_same_bytes(tmp_path):
    layers = [_layer(np.random.default_rng(1), 50)]
    for name in ("a", "b"):
        write_ros2_bag(tmp_path / name / "bag", layers, [0], JOINTS)
    for f in ("bag.mcap", "metadata.yaml"):
        assert (tmp_path / "a" / "bag" / f).read_bytes() == (tmp_path / "b" / "bag" / f).read_bytes()


def test_base2nozzle_inverts_the_base_pose():
    rng = np.random.default_rng(2)
    base = np.column_stack([rng.normal(size=(20, 2)), rng.uniform(-np.pi, np.pi, 20)])
    q = rng.normal(size=(20, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    ee = np.column_stack([rng.normal(size=(20, 3)), q])
    xyz, qb = base2nozzle(base, ee)
    c, s = np.cos(base[:, 2]), np.sin(base[:, 2])
    back = np.column_stack([base[:, 0] + c * xyz[:, 0] - s * xyz[:, 1], base[:, 1] + s * xyz[:, 0] + c * xyz[:, 1], xyz[:, 2]])
    np.testing.assert_allclose(back, ee[:, :3], atol=1e-12)
    # world quaternion = yaw(base) * q_base_nozzle
    ch, sh = np.cos(0.5 * base[:, 2]), np.sin(0.5 * base[:, 2])
    w, x, y, z = qb.T
    world = np.column_stack([ch * w - sh * z, ch * x - sh * y, ch * y + sh * x, ch * z + sh * w])
    np.testing.assert_allclose(world, ee[:, 3:], atol=1e-12)


def test_run_start_is_checked():
    assert run_start_ns("1970-01-01T00:00:01") == 10**9
    with pytest.raises(ValueError, match="not an ISO 8601"):
        run_start_ns("yesterday")
    with pytest.raises(ValueError, match="before 1970"):
        run_start_ns("1969-12-31T23:59:59Z")
