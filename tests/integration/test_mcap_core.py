"""Every kind of MCAP armstone writes, read by Foxglove's own TypeScript reader (@mcap/core, with
protobufjs decoding each message from the schema in the file): two layer logs on one timeline
with the arm, and the ROS 2 bag's MCAP. Needs node and tests/js/node_modules (scripts/setup.sh)."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
JS = ROOT / "tests" / "js"
sys.path.insert(0, str(ROOT / "tests" / "unit" / "sim"))


def _read_with_mcap_core(paths: list[Path]) -> list[dict]:
    node = shutil.which("node")
    if node is None or not (JS / "node_modules" / "@mcap" / "core").is_dir():
        pytest.fail("node or tests/js/node_modules is missing: run ./scripts/setup.sh (it installs both)")
    r = subprocess.run([node, str(JS / "read_mcap.mjs"), *map(str, paths)], capture_output=True, text=True,
                       timeout=300, cwd=JS)
    out = json.loads(r.stdout)
    assert r.returncode == 0, [o.get("error") for o in out]
    return out


def test_mcap_core_reads_every_log_with_official_schemas(tmp_path):
    from test_sim_trace import random_trace

    from armstone.io.ros2_bag import BagLayer, write_ros2_bag
    from armstone.io.run_clock import layer_starts_ns, run_start_ns
    from armstone.robot.model import RobotModel
    from armstone.sim.layer_log import LogRates, write_layer_log
    from armstone.sim.log_robot import robot_for_log

    model = RobotModel.load(ROOT / "tests" / "data" / "armstone_robot" / "robot.json")
    robot = robot_for_log(model.urdf_path, model.joint_names, [model.package_dir])
    rng = np.random.default_rng(0)
    traces = [random_trace(rng, n=n, nb=2) for n in (250, 180)]
    for L, tr in enumerate(traces):
        tr.layer = L
    starts = layer_starts_ns([tr.duration_s for tr in traces], 0.01, run_start_ns("2026-01-01T00:00:00Z"))
    logs = [write_layer_log(tmp_path / f"layer{L}.mcap", tr, LogRates(100.0, 100.0, 1.0, 0.005),
                            print_path_xyz=tr.ee_ref[:, :3], base_path_xyyaw=tr.base_ref, start_ns=starts[L], robot=robot,
                            earlier_beads_xyz=[t.ee_true[:, :3] for t in traces[:L]])
            for L, tr in enumerate(traces)]
    bag = tmp_path / "bag"
    write_ros2_bag(bag, [BagLayer(t.t_s, t.q, t.u_cmd, t.base_true, t.base_ref, t.ee_true, t.ee_ref) for t in traces],
                   starts, model.joint_names)
    read = _read_with_mcap_core([*logs, bag / "bag.mcap"])
    layer0, layer1, rosbag = read
    for log in (layer0, layer1):
        assert log["library"].startswith("foxglove-sdk-python")
        ch = log["channels"]
        for topic, name in [("/tf", "FrameTransforms"), ("/scene/robot", "SceneUpdate"), ("/scene/bead", "SceneUpdate"),
                            ("/scene/reference", "SceneUpdate"), ("/log", "Log")]:
            assert ch[topic] == {"schema": f"foxglove.{name}", "schemaEncoding": "protobuf", "messageEncoding": "protobuf"}
        assert ch["/robot_description"]["schema"] == "std_msgs/msg/String"
        assert log["messageCount"] == sum(t["count"] for t in log["topics"].values())
        # The arm: every URDF link has a frame on /tf, and each moving link a mesh in the scene.
        tfs = log["topics"]["/tf"]["firstMessage"]["transforms"]
        children = {t["childFrameId"] for t in tfs}
        assert {"base", "mobile_base", "link_base", *(f"link{i}" for i in range(1, 7)), "nozzle"} <= children
        ents = log["topics"]["/scene/robot"]["firstMessage"]["entities"]
        meshes = {e["frameId"] for e in ents if e.get("models")}
        assert meshes == {"link_base", *(f"link{i}" for i in range(1, 7))}
        assert all(e["models"][0]["data"]["bytes"] > 10_000 for e in ents if e.get("models"))
        assert log["metadata"]["armstone.layer"]["mode"] == "hybrid"
    # One timeline: layer 1's first message is one 10 ms tick after layer 0's last sample.
    t0 = {k: (int(v["first"]), int(v["last"])) for k, v in layer0["topics"].items()}
    t1 = {k: (int(v["first"]), int(v["last"])) for k, v in layer1["topics"].items()}
    assert t0["/tf"][0] == 1767225600 * 10**9
    assert t1["/tf"][0] == t0["/tf"][1] + 10_000_000
    assert layer0["topics"]["/tf"]["count"] == 250 and layer1["topics"]["/tf"]["count"] == 180
    # The ROS 2 bag's MCAP: ROS 2 message definitions, CDR, the same timeline.
    assert {c["schema"] for c in rosbag["channels"].values()} == {
        "trajectory_msgs/msg/JointTrajectory", "geometry_msgs/msg/TwistStamped", "tf2_msgs/msg/TFMessage",
        "nav_msgs/msg/Path"}
    assert all(c["messageEncoding"] == "cdr" for c in rosbag["channels"].values())
    assert rosbag["topics"]["/base/cmd_vel"]["count"] == 430
    assert int(rosbag["topics"]["/base/cmd_vel"]["first"]) == t0["/tf"][0]
    assert int(rosbag["topics"]["/base/cmd_vel"]["last"]) == t1["/tf"][1]
