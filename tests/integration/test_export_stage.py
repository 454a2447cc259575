"""The ``export`` stage through the real store: a simulate artifact of two layers in, a ROS 2 bag out,
read back with rosbags' reader (types, counts, one timeline), the same bytes on a second run."""

from __future__ import annotations

import hashlib
import shutil
from pathlib import Path

import numpy as np
import pytest

from armstone.pipeline.store import Store
from armstone.sim.trace import stored_values
from stage_runner import run_stage

ROOT = Path(__file__).resolve().parents[2]
ROBOT_DIR = ROOT / "tests" / "data" / "armstone_robot"


def _trace(layer: int, n: int, rng):
    from armstone.sim.trace import SimTrace

    t = np.arange(n) * 0.01
    base = np.column_stack([0.001 * np.arange(n), np.zeros(n), np.full(n, 0.1 * layer)])
    ee = np.column_stack([base[:, 0] + 0.6, np.zeros(n), np.full(n, 0.02), np.zeros((n, 1)), np.ones((n, 1)),
                          np.zeros((n, 2))])
    return SimTrace(layer, t, 0.03 * t, base, base, base, np.full((n, 3), np.inf), np.full((n, 3), np.inf),
                    np.zeros((n, 3)), rng.normal(size=(n, 6)), rng.normal(size=(n, 9)), ee, ee,
                    np.ones(n, bool), np.zeros((n, 0)), [], np.arange(n) % 3 == 0, np.full(n, np.nan),
                    np.zeros(n, int), {"status": "complete", "dt_s": 0.01})


def _artifact(store: Store, kind: str, writers: dict):
    key = hashlib.sha256(f"{kind}:{sorted(writers)}".encode()).hexdigest()
    if store.has(key):
        return store.lookup(key)
    staging = store.begin(key)
    for name, write in writers.items():
        write(staging.writer.path(name))
    return store.commit(staging, None, {"stage": kind, "name": kind, "config": {}, "inputs": {}, "metrics": {}})


def _inputs(store: Store):
    rng = np.random.default_rng(0)
    traces = {0: _trace(0, 301, rng), 2: _trace(2, 150, rng)}  # layer 1 was not simulated
    sim = {f"layer{L}/trace.npz": tr.save for L, tr in traces.items()}
    robot = {str(p.relative_to(ROBOT_DIR)): (lambda src: lambda dst: shutil.copyfile(src, dst))(p)
             for p in ROBOT_DIR.rglob("*") if p.is_file()}
    return {"simulate": _artifact(store, "simulate", sim), "robot": _artifact(store, "robot", robot)}, traces


def test_export_writes_a_bag_rosbags_reads_back(tmp_path):
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    from armstone.stages.export import STAGE

    store = Store(tmp_path / "store")
    inputs, traces = _inputs(store)
    art = run_stage(STAGE, {"start_time_utc": "2026-03-02T10:00:00Z", "tf_rate_hz": 20.0}, inputs, tmp_path,
                    store=store)
    assert art.exists("bag/metadata.yaml") and art.exists("bag/bag.mcap")
    m = art.metrics
    assert m["layers"] == 2 and m["messages.base.cmd_vel"] == 451 and m["messages.tf"] == 61 + 30  # 20 Hz: 3.00 s and 1.49 s
    ts = get_typestore(Stores.ROS2_HUMBLE)
    start = 1772445600 * 10**9  # 2026-03-02T10:00:00Z
    with Reader(art.path("bag")) as r:
        got = {c.topic: (c.msgtype, c.msgcount) for c in r.connections}
        assert got == {
            "/arm/joint_trajectory": ("trajectory_msgs/msg/JointTrajectory", 2),
            "/base/cmd_vel": ("geometry_msgs/msg/TwistStamped", 451),
            "/tf": ("tf2_msgs/msg/TFMessage", 91),
            "/reference/nozzle_path": ("nav_msgs/msg/Path", 2),
            "/reference/base_path": ("nav_msgs/msg/Path", 2),
        }
        assert r.start_time == start
        assert r.end_time == start + (300 + 1 + 149) * 10_000_000 + 1  # rosbags' end is exclusive
        trajs, twists = [], []
        for conn, t_ns, raw in r.messages():
            msg = ts.deserialize_cdr(raw, conn.msgtype)
            if conn.topic == "/arm/joint_trajectory":
                trajs.append((t_ns, msg))
            elif conn.topic == "/base/cmd_vel":
                twists.append(msg)
    names = [j for j in trajs[0][1].joint_names]
    from armstone.robot.model import RobotModel

    assert names == RobotModel.load(ROBOT_DIR / "robot.json").joint_names
    assert [t for t, _ in trajs] == [start, start + 301 * 10_000_000]  # layer 2 starts a tick after layer 0 ended
    # the bag carries the commands as the trace stores them (stored_values: float32 on the 2^-20 grid)
    np.testing.assert_array_equal(trajs[1][1].points[7].velocities, stored_values("u_cmd", traces[2].u_cmd[7, 3:]))
    assert twists[0].header.frame_id == "base"
    assert twists[5].twist.linear.x == stored_values("u_cmd", traces[0].u_cmd[5, 0])
    assert twists[5].twist.angular.z == stored_values("u_cmd", traces[0].u_cmd[5, 2])
    # Same config, fresh store: the same bytes (the run start is configured, not the wall clock).
    store2 = Store(tmp_path / "store2")
    art2 = run_stage(STAGE, {"start_time_utc": "2026-03-02T10:00:00Z", "tf_rate_hz": 20.0}, _inputs(store2)[0],
                     tmp_path / "b", store=store2)
    for f in ("bag/metadata.yaml", "bag/bag.mcap"):
        assert art.path(f).read_bytes() == art2.path(f).read_bytes()


def test_a_bad_start_time_is_named(tmp_path):
    from pydantic import ValidationError

    from armstone.stages.export import ExportConfig

    with pytest.raises(ValidationError, match="not an ISO 8601 date-time"):
        ExportConfig(start_time_utc="noon")
