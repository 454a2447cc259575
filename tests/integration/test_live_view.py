"""The live view over the Foxglove SDK's WebSocket server on loopback: a client connects, subscribes,
and receives the robot's frames (official foxglove.FrameTransforms, protobuf) as the layer steps."""

from __future__ import annotations

import json
import struct
import time
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]


class _State:
    def __init__(self, k: int) -> None:
        self.base_xyyaw = np.array([0.01 * k, 0.0, 0.02 * k])
        self.q = np.full(6, 0.01 * k)
        self.ee = np.array([0.6 + 0.01 * k, 0.0, 0.05, 0.0, 1.0, 0.0, 0.0])


def _decoder(schema_b64: str, name: str):
    import base64

    from google.protobuf import descriptor_pb2, descriptor_pool, message_factory

    pool = descriptor_pool.DescriptorPool()
    for f in descriptor_pb2.FileDescriptorSet.FromString(base64.b64decode(schema_b64)).file:
        pool.Add(f)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(name))


@pytest.fixture()
def live():
    from armstone.io.foxglove_live import live_context, start_live, stop_live

    port = start_live("127.0.0.1", 0)
    yield port, live_context()
    stop_live()


@pytest.fixture()
def live_waiting():
    """A live server whose simulation waits (up to 60 s) for a client's subscription to /tf."""
    from armstone.io.foxglove_live import live_context, start_live, stop_live

    port = start_live("127.0.0.1", 0, wait_s=60.0)
    yield port, live_context()
    stop_live()


def test_a_loopback_client_receives_the_layer_as_it_runs(live):
    import websocket

    from armstone.robot.model import RobotModel
    from armstone.sim.live_view import LivePlant, LiveView
    from armstone.sim.log_robot import robot_for_log

    port, context = live
    model = RobotModel.load(ROOT / "tests" / "data" / "armstone_robot" / "robot.json")
    view = LiveView(context, robot_for_log(model.urdf_path, model.joint_names, [model.package_dir]), rate_hz=100.0)

    class Plant:  # stands in for the pybullet plant: what LivePlant wraps and passes through
        dt = 0.01

        def __init__(self):
            self.k = 0

        def step(self, u):
            self.k += 1
            return _State(self.k)

    plant = LivePlant(Plant(), view)
    assert plant.dt == 0.01
    start = 1767225600 * 10**9
    view.begin_layer(0, start, 0.01, np.zeros((10, 3)), np.zeros((10, 3)))
    plant.step(np.zeros(9))  # the channels exist once something was published
    ws = websocket.create_connection(f"ws://127.0.0.1:{port}", subprotocols=["foxglove.sdk.v1"], timeout=10)
    try:
        info = json.loads(ws.recv())
        assert info["op"] == "serverInfo"
        channels = {}
        while "/tf" not in channels:
            msg = json.loads(ws.recv())
            if msg["op"] == "advertise":
                channels.update({c["topic"]: c for c in msg["channels"]})
        tf = channels["/tf"]
        assert (tf["schemaName"], tf["encoding"]) == ("foxglove.FrameTransforms", "protobuf")
        assert channels["/scene/robot"]["schemaName"] == "foxglove.SceneUpdate"
        ws.send(json.dumps({"op": "subscribe", "subscriptions": [{"id": 7, "channelId": tf["id"]}]}))
        cls = _decoder(tf["schema"], "foxglove.FrameTransforms")
        got = []
        for _ in range(50):
            plant.step(np.zeros(9))
        while len(got) < 20:
            frame = ws.recv()
            if isinstance(frame, bytes) and frame[0] == 1:
                sub, log_time = struct.unpack_from("<IQ", frame, 1)
                assert sub == 7
                got.append((log_time, cls.FromString(frame[13:])))
    finally:
        ws.close()
        view.close()
    times = [t for t, _ in got]
    assert times == sorted(times) and all(t > start for t in times)
    t, msg = got[-1]
    k = round((t - start) / 1e7)  # the step this message shows
    frames = {(x.parent_frame_id, x.child_frame_id): x for x in msg.transforms}
    assert {("world", "base"), ("base", "nozzle_true"), ("link_base", "link1"), ("link6", "nozzle")} <= set(frames)
    assert frames[("world", "base")].translation.x == pytest.approx(0.01 * k)


def test_waiting_for_a_subscriber_times_out_without_a_client():
    from armstone.io.foxglove_live import start_live, stop_live, wait_for_subscriber

    assert wait_for_subscriber("/tf")  # no server: nothing to wait for
    start_live("127.0.0.1", 0, wait_s=0.3)
    try:
        assert not wait_for_subscriber("/tf")
    finally:
        stop_live()
    with pytest.raises(ValueError, match="wait_s"):
        start_live("127.0.0.1", 0, wait_s=-1.0)


def test_live_is_off_by_default():
    from armstone.io.foxglove_live import live_context

    assert live_context() is None


@pytest.mark.slow
def test_the_simulate_stage_serves_its_layer_live_while_it_runs(tmp_path, live_waiting):
    """A real simulation (pybullet, the MPC) with the live server on: a loopback client subscribed
    to /tf receives the robot's frames while the layer runs; the layer's files are as without it. The
    stage waits for the client's subscription (``--live-wait``), so no frame goes before it."""
    import threading

    import websocket
    from stage_runner import run_stage
    from test_simulate_stage import _config, _inputs, _stage

    from armstone.io.run_clock import DEFAULT_RUN_START_UTC, run_start_ns
    from armstone.pipeline.store import Store

    port, _ = live_waiting
    got: list[int] = []
    stop = threading.Event()
    ws = websocket.create_connection(f"ws://127.0.0.1:{port}", subprotocols=["foxglove.sdk.v1"], timeout=1)

    def client():
        subscribed = False
        while True:
            try:
                frame = ws.recv()
            except websocket.WebSocketTimeoutException:
                if stop.is_set():  # the run is over and a second passed without a frame: all are in
                    return
                continue
            except websocket.WebSocketException:
                return
            if isinstance(frame, str):
                msg = json.loads(frame)
                if msg["op"] == "advertise" and not subscribed:
                    tf = [c for c in msg["channels"] if c["topic"] == "/tf"]
                    if tf:
                        subscribe = json.dumps({"op": "subscribe", "subscriptions": [{"id": 1, "channelId": tf[0]["id"]}]})
                        ws.send(subscribe)
                        subscribed = True
                elif msg["op"] == "status" and "unknown channel" in msg.get("message", "").lower() and subscribed:
                    # the SDK's server can answer a subscription sent straight after its advertise
                    # before it has the channel in its own books (seen under CI's load): ask again
                    time.sleep(0.05)
                    ws.send(subscribe)
            elif frame[0] == 1:
                got.append(struct.unpack_from("<IQ", frame, 1)[1])

    thread = threading.Thread(target=client, daemon=True)
    thread.start()
    store = Store(tmp_path / "store")
    try:
        art = run_stage(_stage(), _config(layers=[0]), _inputs(store), tmp_path, store=store)
    finally:
        stop.set()
        thread.join(timeout=10)
        ws.close()
    assert art.metrics["layer0.diverged"] == 0.0
    start = run_start_ns(DEFAULT_RUN_START_UTC)
    # every frame of the layer, 30 a simulated second: the stage waited for the subscription
    assert len(got) >= int(30 * art.metrics["layer0.simulated_s"]), (len(got), art.metrics["layer0.simulated_s"])
    assert got == sorted(got) and start < got[0] and got[-1] <= start + 12 * 10**9
