"""A layer's MCAP log read back: official foxglove.* protobuf schemas, the arm's frames and visuals,
times on the run's timeline at the configured rates, metadata as key/values."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from test_sim_trace import random_trace

from armstone.robot.rotations import matrix_from_quat_wxyz, quat_wxyz_from_matrix
from armstone.sim.layer_log import LogRates, log_values, write_layer_log
from armstone.sim.trace import GRID

ROOT = Path(__file__).resolve().parents[3]
ROBOT_JSON = ROOT / "tests" / "data" / "armstone_robot" / "robot.json"
START = 1767225600 * 10**9  # 2026-01-01T00:00:00Z


def decoder(schema):
    """A protobuf class for an MCAP schema record (a FileDescriptorSet)."""
    from google.protobuf import descriptor_pb2, descriptor_pool, message_factory

    pool = descriptor_pool.DescriptorPool()
    for f in descriptor_pb2.FileDescriptorSet.FromString(schema.data).file:
        pool.Add(f)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(schema.name))


def read(path):
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        msgs = list(reader.iter_messages(log_time_order=True))
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
    by: dict[str, list] = {}
    classes = {}
    for schema, ch, m in msgs:
        if schema.encoding == "protobuf":
            cls = classes.setdefault(schema.id, decoder(schema))
            by.setdefault(ch.topic, []).append((m.log_time, cls.FromString(m.data)))
        else:
            by.setdefault(ch.topic, []).append((m.log_time, m.data))
    return summary, by, meta


def _trace(n=400):
    rng = np.random.default_rng(0)
    tr = random_trace(rng, n=n, nb=3)
    tr.ee_true[:, 3:] = quat_wxyz_from_matrix(matrix_from_quat_wxyz(tr.ee_true[:, 3:]))
    return tr


@pytest.fixture(scope="module")
def robot():
    from armstone.robot.model import RobotModel
    from armstone.sim.log_robot import robot_for_log

    m = RobotModel.load(ROBOT_JSON)
    return m, robot_for_log(m.urdf_path, m.joint_names, [m.package_dir])


def test_topics_schemas_times_and_frames(tmp_path, robot):
    model, rob = robot
    tr = _trace()
    path = write_layer_log(tmp_path / "log.mcap", tr, LogRates(100.0, 50.0, 1.0, 0.005),
                           print_path_xyz=tr.ee_ref[:, :3], base_path_xyyaw=tr.base_ref,
                           earlier_beads_xyz=[np.random.default_rng(1).normal(size=(50, 3))], start_ns=START, robot=rob)
    summary, by, meta = read(path)
    schema_of = {c.topic: (summary.schemas[c.schema_id].name, summary.schemas[c.schema_id].encoding, c.message_encoding)
                 for c in summary.channels.values()}
    official = {t: ("foxglove." + n, "protobuf", "protobuf") for t, n in [
        ("/scene/reference", "SceneUpdate"), ("/scene/earlier_beads", "SceneUpdate"), ("/scene/robot", "SceneUpdate"),
        ("/scene/bead", "SceneUpdate"), ("/tf", "FrameTransforms"), ("/log", "Log")]}
    assert schema_of == {**official, "/robot_description": ("std_msgs/msg/String", "ros2msg", "cdr"),
                         **{t: (n, "protobuf", "protobuf") for t, n in [
                             ("/errors", "armstone.TrackingError"), ("/state", "armstone.RobotState"),
                             ("/solver", "armstone.SolverStats")]}}
    t_ns = START + np.round(tr.t_s * 1e9).astype(np.int64) - int(round(tr.t_s[0] * 1e9))
    assert [t for t, _ in by["/tf"]] == t_ns.tolist()  # every tick at 100 Hz, from the layer's start
    assert [t for t, _ in by["/errors"]] == t_ns[::2].tolist()  # 50 Hz
    assert [t for t, _ in by["/solver"]] == t_ns[tr.mpc_update].tolist()
    assert min(t for msgs in by.values() for t, _ in msgs) == START
    k = 123
    tfs = by["/tf"][k][1].transforms
    pairs = [(x.parent_frame_id, x.child_frame_id) for x in tfs]
    assert pairs[:4] == [("world", "base"), ("base", "nozzle_true"), ("world", "base_estimate"),
                         ("world", "nozzle_reference")]
    assert pairs[4:] == [("base", "mobile_base"), ("mobile_base", "link_base"), *[
        (p, f"link{i}") for i, p in enumerate(["link_base", "link1", "link2", "link3", "link4", "link5"], 1)],
        ("link6", "nozzle")]
    assert all(x.timestamp.seconds * 10**9 + x.timestamp.nanos == t_ns[k] for x in tfs)

    def T(x):
        A = np.eye(4)
        A[:3, :3] = matrix_from_quat_wxyz([x.rotation.w, x.rotation.x, x.rotation.y, x.rotation.z])
        A[:3, 3] = [x.translation.x, x.translation.y, x.translation.z]
        return A

    # Every double is on the trace's 2^-20 grid in float32 (log_values leaves it as it is).
    vals = np.array([[x.translation.x, x.translation.y, x.translation.z, x.rotation.w, x.rotation.x, x.rotation.y,
                      x.rotation.z] for x in tfs])
    np.testing.assert_array_equal(log_values(vals), vals)
    # world -> base -> nozzle_true is the true nozzle; chaining the links is the FK of the true joints. Each
    # value is off by at most half a grid step (GRID / 2 = 4.8e-7): per transform 4.8e-7 m of translation and
    # about 2 x 4 x 4.8e-7 rad of rotation, which a lever of at most 1.5 m turns into 6e-6 m; ten transforms
    # chained (world .. nozzle), 6.5e-5 m at most.
    bound = 10 * (GRID / 2 + 1.5 * 8 * GRID / 2)
    np.testing.assert_allclose((T(tfs[0]) @ T(tfs[1]))[:3, 3], tr.ee_true[k, :3], atol=2 * (GRID / 2 + 1.5 * 8 * GRID / 2))
    chain = T(tfs[0])
    for x in tfs[4:]:
        chain = chain @ T(x)
    from armstone.robot.kinematics import WholeBodyKinematics

    fk = WholeBodyKinematics.from_model(model).world2nozzle(tr.base_true[k], tr.q[k])
    np.testing.assert_allclose(chain[:3, 3], fk[:3, 3] if fk.shape == (4, 4) else fk[:3], atol=bound)
    # The arm's visuals: a mesh per moving link, embedded, each locked to its link's frame.
    ents = by["/scene/robot"][0][1].entities
    models = {e.frame_id: e.models[0] for e in ents if e.models}
    assert set(models) == {"link_base", *(f"link{i}" for i in range(1, 7))}
    assert all(m.media_type == "model/stl" and len(m.data) > 10_000 for m in models.values())
    assert all(e.frame_locked for e in ents)
    urdf = by["/robot_description"][0][1]
    assert urdf[:4] == b"\x00\x01\x00\x00" and b"<robot" in urdf and urdf.endswith(b"\x00")
    err = by["/errors"][10][1]
    v = tr.ee_error_m()[20] * 1e3
    assert abs(err.ee_error_mm - v) <= GRID / 2 + v * 2.0**-24  # half a grid step, then float32's rounding
    log = by["/log"][0][1]
    assert log.level == 2 and "complete" in log.message
    assert meta["armstone.layer"]["layer"] == str(tr.layer)


def test_a_diverged_layer_logs_an_error(tmp_path):
    tr = _trace(50)
    tr.meta.update(status="diverged", message="end-effector error 0.2 m")
    path = write_layer_log(tmp_path / "log.mcap", tr, LogRates(0.0, 0.0, 0.0, 0.005),
                           print_path_xyz=tr.ee_ref[:, :3], base_path_xyyaw=tr.base_ref)
    _, by, _ = read(path)
    assert "/tf" not in by and "/errors" not in by  # rate 0 leaves a topic out
    log = by["/log"][0][1]
    assert log.level == 4 and "end-effector error 0.2 m" in log.message


def test_layer_facts_are_key_values_in_the_metadata(tmp_path):
    tr = _trace(20)
    tr.meta.update(error_sources=["friction", "slip"], delay_ticks={"arm_measurement": 1, "compute": 3})
    path = write_layer_log(tmp_path / "log.mcap", tr, LogRates(100.0, 100.0, 1.0, 0.005),
                           print_path_xyz=tr.ee_ref[:, :3], base_path_xyyaw=tr.base_ref)
    _, _, meta = read(path)
    m = meta["armstone.layer"]
    assert m["layer"] == str(tr.layer) and m["mode"] == "hybrid" and m["status"] == "complete"
    assert m["error_sources"] == "friction, slip"  # not a Python repr
    assert m["delay_ticks.arm_measurement"] == "1" and m["delay_ticks.compute"] == "3"


def test_same_trace_same_bytes(tmp_path, robot):
    tr = _trace(120)
    for name in ("a", "b"):
        write_layer_log(tmp_path / f"{name}.mcap", tr, LogRates(100.0, 100.0, 1.0, 0.005),
                        print_path_xyz=tr.ee_ref[:, :3], base_path_xyyaw=tr.base_ref, start_ns=START, robot=robot[1])
    assert (tmp_path / "a.mcap").read_bytes() == (tmp_path / "b.mcap").read_bytes()


def test_the_shipped_foxglove_layout_names_only_what_a_log_has(tmp_path, robot):
    """armstone/io/foxglove_layout.json (named in the README): every topic, message path and frame it
    uses is in a layer's log."""
    import json
    import re

    layout = json.loads((ROOT / "armstone" / "io" / "foxglove_layout.json").read_text())
    tr = _trace(60)
    path = write_layer_log(tmp_path / "log.mcap", tr, LogRates(100.0, 100.0, 1.0, 0.005),
                           print_path_xyz=tr.ee_ref[:, :3], base_path_xyyaw=tr.base_ref,
                           earlier_beads_xyz=[tr.ee_true[:20, :3]], start_ns=START, robot=robot[1])
    _, by, _ = read(path)
    panels = layout["configById"]
    three = panels["3D!armstone"]
    assert set(three["topics"]) <= set(by)
    frames = {x.child_frame_id for x in by["/tf"][0][1].transforms} | {"world"}
    assert three["followTf"] in frames and three["layers"]["grid"]["frameId"] in frames
    for key, cfg in panels.items():
        for p in cfg.get("paths", []):
            topic, field = re.fullmatch(r"(/[\w/]+)\.(\w+)", p["value"]).groups()
            assert hasattr(by[topic][0][1], field), p["value"]
    assert panels["RosOut!log"]["topicToRender"] in by
    ids = set(re.findall(r'"([\w]+![\w]+)"', json.dumps(layout["layout"])))
    assert ids == set(panels)
