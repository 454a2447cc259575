"""The ``simulate`` stage end to end through the real store: files, metrics, resume, divergence.

Upstream artifacts are made here from domain objects (a two-layer task of short zig-zag bands, the
committed robot, a base reference following the band and constant asymmetric regions), committed through the
store as the real upstream stages would; the stage then runs for real: pybullet, the whole-body
MPC, the MCAP writer.
"""

from __future__ import annotations

import hashlib
import shutil
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from stage_runner import run_stage

from armstone.errors import InputError
from armstone.pipeline.artifact import is_timing_file
from armstone.pipeline.errors import StageFailed
from armstone.pipeline.store import Store

ROOT = Path(__file__).resolve().parents[2]
ROBOT_DIR = ROOT / "tests" / "data" / "armstone_robot"
LENGTH_M, SPEED = 0.24, 0.03  # 0.35 m of zig-zag, 11.7 s a layer
REGION_R_MINUS, REGION_R_PLUS = (0.03, 0.06, 0.09), (0.09, 0.06, 0.12)  # (x m, y m, yaw rad)


def _task(n_layers: int = 2):
    from armstone.task.layer import NOZZLE_DOWN_WXYZ, Layer
    from armstone.task.print_task import PrintTask

    layers = []
    for L in range(n_layers):
        s = np.arange(0.0, LENGTH_M + 1e-9, 0.0025)
        sign = 1 if L % 2 == 0 else -1  # the zig-zag tilts the other way on odd layers
        x = 0.85 + sign * 0.01 * np.sin(2 * np.pi * s / 0.04)
        xyz = np.column_stack([x, -0.1 + s, np.full(len(s), 0.006 * L + 0.016)])
        arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(xyz, axis=0), axis=1))])
        layers.append(Layer(L, xyz, np.tile(NOZZLE_DOWN_WXYZ, (len(s), 1)), arc, arc / SPEED,
                            np.ones(len(s), bool), 0.006 * (L + 1), 0.006))
    return PrintTask("band", layers, 0.006, 0.006, SPEED, 0.0025, 0.01)


def _artifact(store: Store, kind: str, writers: dict):
    key = hashlib.sha256(f"{kind}:{sorted(writers)}".encode()).hexdigest()
    if store.has(key):
        return store.lookup(key)
    staging = store.begin(key)
    for name, write in writers.items():
        write(staging.writer.path(name))
    return store.commit(staging, None, {"stage": kind, "name": kind, "config": {}, "inputs": {}, "metrics": {}})


def _inputs(store: Store, walk_away_mps: float = 0.0, n_layers: int = 2):
    """Upstream artifacts of an ``n_layers`` task; ``walk_away_mps`` sends layer 1's base reference away
    from the band after 3 s (a reference the arm cannot follow)."""
    from armstone.plan.reference import BaseReference
    from armstone.plan.regions import FeasibleRegions

    task = _task(n_layers)
    smooth, regions = {}, {}
    for layer in task.layers:
        t = np.arange(0.0, layer.t_s[-1] + 0.05, 0.1)
        s = np.interp(t, layer.t_s, layer.s_m)
        y = np.interp(t, layer.t_s, layer.xyz_m[:, 1])
        x = -walk_away_mps * np.maximum(t - 3.0, 0.0) if layer.index == 1 else np.zeros(len(t))
        xyyaw = np.column_stack([x, y, np.zeros(len(t))])
        nodes = np.column_stack([xyyaw[[0, -1]], s[[0, -1]]])
        ref = BaseReference(layer.index, t, xyyaw, s, 10.0, nodes, nodes)
        lo, hi = np.tile(REGION_R_MINUS, (len(t), 1)), np.tile(REGION_R_PLUS, (len(t), 1))
        r = np.minimum(lo, hi)
        reg = FeasibleRegions(layer.index, s, r, hi, lo, np.ones(len(t), bool), t, r, lo, hi, "asymmetric",
                              (0.03, 0.03), (0.25, 0.2))
        smooth[f"layer{layer.index}/reference.npz"] = ref.save
        regions[f"layer{layer.index}/regions.npz"] = reg.save

    def robot(name):
        return lambda p: shutil.copyfile(ROBOT_DIR / name, p)

    robot_files = {str(p.relative_to(ROBOT_DIR)): robot(str(p.relative_to(ROBOT_DIR)))
                   for p in ROBOT_DIR.rglob("*") if p.is_file()}
    return {
        "task": _artifact(store, f"slice{n_layers}", {"task.npz": task.save}),
        "robot": _artifact(store, "robot", robot_files),
        "smooth": _artifact(store, f"smooth{walk_away_mps}", smooth),
        "regions": _artifact(store, "regions", regions),
    }


def _mpc(mode: str) -> dict:
    return {"mode": mode}


def _config(**over):
    cfg = {"layers": [0, 1], "mpc": _mpc("hybrid"), "seed": 3}
    cfg.update(over)
    return cfg


@pytest.fixture()
def store(tmp_path):
    return Store(tmp_path / "store")


def _stage():
    from armstone.stages.simulate import STAGE

    return STAGE


@pytest.mark.slow
def test_layers_files_and_metrics(tmp_path, store):
    from armstone.io.commands_csv import read_commands_csv
    from armstone.sim.bead import DepositedBead
    from armstone.sim.trace import GRID, SimTrace, stored_values

    from armstone.io.run_clock import DEFAULT_RUN_START_UTC, run_start_ns

    art = run_stage(_stage(), _config(), _inputs(store), tmp_path, store=store)
    layer_start = run_start_ns(DEFAULT_RUN_START_UTC)
    for L in (0, 1):
        for name in ("trace.npz", "bead.npz", "log.mcap", "commands.csv"):
            assert art.exists(f"layer{L}/{name}")
        tr = SimTrace.load(art.path(f"layer{L}/trace.npz"))
        assert tr.layer == L and tr.meta["status"] == "complete" and tr.meta["mode"] == "hybrid"
        assert tr.duration_s == pytest.approx(_task().layers[L].t_s[-1], abs=0.011)
        m = art.metrics
        for k in ("ee_mean_mm", "ee_std_mm", "ee_max_mm", "outside_region_share", "solve_time_median_ms",
                  "solve_time_p99_ms", "realtime_factor", "base_contact_share"):
            assert f"layer{L}.{k}" in m
        assert 0.05 < m[f"layer{L}.ee_mean_mm"] < 5.0  # the error sources are on: not zero, not lost
        # the metric is taken before the trace is written; the file's poses keep half a micrometre
        assert m[f"layer{L}.ee_mean_mm"] == pytest.approx(tr.ee_error_m().mean() * 1e3, abs=1e-3)
        np.testing.assert_array_equal(tr.region_r_minus, stored_values("region_r_minus", np.tile(REGION_R_MINUS, (len(tr), 1))))
        np.testing.assert_array_equal(tr.region_r_plus, stored_values("region_r_plus", np.tile(REGION_R_PLUS, (len(tr), 1))))
        assert m[f"layer{L}.outside_region_share"] == pytest.approx(tr.outside_region().mean())
        assert m[f"layer{L}.base_contact_share"] == 0.0  # the base stays clear of the band
        bead = DepositedBead.load(art.path(f"layer{L}/bead.npz"))
        np.testing.assert_allclose(bead.xyz_m, tr.ee_true[:, :3], rtol=0, atol=GRID / 2)  # the bead is the true path
        header, data = read_commands_csv(art.path(f"layer{L}/commands.csv"))
        assert len(header) == 10 and data.shape == (len(tr), 10)
        # the trace's commands on the 2^-20 grid (half a step, 4.8e-7), the CSV's to 1e-6 (5e-7)
        np.testing.assert_allclose(data[:, 1:], tr.u_cmd, rtol=0, atol=5e-7 + GRID / 2)
        with open(art.path(f"layer{L}/log.mcap"), "rb") as f:
            reader = make_reader(f)
            summary = reader.get_summary()
            topics = {c.topic for c in summary.channels.values()}
            tf_times = [m.log_time for _, c, m in reader.iter_messages(topics=["/tf"])]
        assert {"/tf", "/errors", "/solver", "/scene/bead", "/scene/reference"} <= topics
        assert ("/scene/earlier_beads" in topics) == (L == 1)  # layer 0's actual bead is layer 1's obstacle
        # One timeline: layer 1 starts a tick after layer 0's last sample; /tf at the config's rate.
        from armstone.sim.timeline import rate_ticks
        from armstone.stages.simulate import LogConfig

        t_ns = layer_start + np.round(tr.t_s * 1e9).astype(np.int64)
        every = rate_ticks(tr.t_s, LogConfig().transform_rate_hz)  # the default, 25 Hz
        assert tf_times == t_ns[every].tolist() and tf_times[0] == layer_start
        assert {"/robot_description", "/scene/robot"} <= topics
        layer_start = int(t_ns[-1]) + 10_000_000


@pytest.mark.slow
def test_interrupted_run_resumes_to_the_same_bytes(tmp_path, store, monkeypatch):
    import armstone.sim.session as session
    from armstone.sim.trace import SimTrace

    inputs = _inputs(store)
    full = run_stage(_stage(), _config(), inputs, tmp_path / "a", store=Store(tmp_path / "other"))
    # Interrupt the same run in a second store while it simulates layer 1.
    real = session.simulate_print_layer

    def interrupt_on_layer1(ref, *a, **k):
        if ref.layer == 1:
            raise KeyboardInterrupt
        return real(ref, *a, **k)

    monkeypatch.setattr(session, "simulate_print_layer", interrupt_on_layer1)
    with pytest.raises(KeyboardInterrupt):
        run_stage(_stage(), _config(), inputs, tmp_path / "b", store=store)
    monkeypatch.setattr(session, "simulate_print_layer", real)
    resumed = run_stage(_stage(), _config(), inputs, tmp_path / "b", store=store)
    assert resumed.manifest["resumed_units"] == ["layer0"]
    # every data file is the same, byte for byte; only the wall-clock sidecars differ
    data = [f for f in full.files() if not is_timing_file(f)]
    assert resumed.files() == full.files() and {"layer0/timings.npz", "layer1/timings.npz"} <= set(full.files())
    for name in data:
        assert full.path(name).read_bytes() == resumed.path(name).read_bytes(), name
    for L in (0, 1):
        a = SimTrace.load(full.path(f"layer{L}/trace.npz"), full.path(f"layer{L}/timings.npz"))
        assert np.isfinite(a.solve_time_s[a.mpc_update]).all() and a.meta["wall_time_s"] > 0
    # the reused layer keeps its wall-clock (and CPU) figures in the resumed run's metrics
    assert {"layer0.wall_s", "layer0.solve_time_median_ms", "layer1.wall_s", "layer0.cpu_s",
            "layer0.realtime_factor_cpu"} <= set(resumed.timings)
    assert 0 < resumed.timings["layer0.cpu_s"] and resumed.timings["layer0.realtime_factor_cpu"] == pytest.approx(
        resumed.metrics["layer0.simulated_s"] / resumed.timings["layer0.cpu_s"])
    assert all(np.isfinite(resumed.metrics[k]) for k in resumed.timings)


@pytest.mark.slow
def test_layers_in_parallel_give_the_serial_run_and_resume(tmp_path, store, monkeypatch):
    """Two workers simulate the layers at once (a process pool): the same files, byte for byte,
    and the same metrics as one after the other. A parallel run resuming an interrupted one
    reuses its finished layer and matches too."""
    import armstone.sim.session as session

    inputs = _inputs(store)
    serial = run_stage(_stage(), _config(), inputs, tmp_path / "a", store=Store(tmp_path / "serial"))
    parallel = run_stage(_stage(), _config(), inputs, tmp_path / "b", store=Store(tmp_path / "parallel"), workers=2)
    data = [f for f in serial.files() if not is_timing_file(f)]
    assert parallel.files() == serial.files() and "layer1/log.mcap" in data
    for name in data:
        assert serial.path(name).read_bytes() == parallel.path(name).read_bytes(), name
    def results(art):
        return {k: v for k, v in art.metrics.items() if k not in art.timings}

    assert results(parallel) == results(serial) and "layer1.ee_mean_mm" in results(serial)
    assert {"layer0.cpu_s", "layer1.cpu_s"} <= set(parallel.timings)
    # interrupted in layer 1 (one worker, in this process), resumed with two workers
    real = session.simulate_print_layer

    def interrupt_on_layer1(ref, *a, **k):
        if ref.layer == 1:
            raise KeyboardInterrupt
        return real(ref, *a, **k)

    monkeypatch.setattr(session, "simulate_print_layer", interrupt_on_layer1)
    with pytest.raises(KeyboardInterrupt):
        run_stage(_stage(), _config(), inputs, tmp_path / "c", store=store)
    monkeypatch.setattr(session, "simulate_print_layer", real)
    resumed = run_stage(_stage(), _config(), inputs, tmp_path / "c", store=store, workers=2)
    assert resumed.manifest["resumed_units"] == ["layer0"]
    for name in data:
        assert serial.path(name).read_bytes() == resumed.path(name).read_bytes(), name


@pytest.mark.slow
def test_more_layers_than_workers_give_the_serial_run_and_its_memo(tmp_path, store):
    """Three layers on two workers: this process writes layer 0's files while the workers simulate
    layers 1 and 2, whose files and metrics the workers make at the end, each from the beads before
    it; files, metrics and memo entries are those of the serial run, byte for byte."""
    inputs = _inputs(store, n_layers=3)
    config = _config(layers=[0, 1, 2])
    serial_store, parallel_store = Store(tmp_path / "serial"), Store(tmp_path / "parallel")
    serial = run_stage(_stage(), config, inputs, tmp_path / "a", store=serial_store)
    parallel = run_stage(_stage(), config, inputs, tmp_path / "b", store=parallel_store, workers=2)
    data = [f for f in serial.files() if not is_timing_file(f)]
    assert parallel.files() == serial.files() and "layer2/log.mcap" in data
    for name in data:
        assert serial.path(name).read_bytes() == parallel.path(name).read_bytes(), name
    assert ({k: v for k, v in parallel.metrics.items() if k not in parallel.timings}
            == {k: v for k, v in serial.metrics.items() if k not in serial.timings})
    assert {f"layer{L}.write_memo_s" for L in range(3)} <= set(parallel.timings)

    def memo_files(st: Store) -> dict[str, bytes]:
        root = st.root / "memo" / "simulate"
        return {p.relative_to(root).as_posix(): p.read_bytes() for p in sorted(root.rglob("result.npz"))}

    assert len(memo_files(serial_store)) == 3 and memo_files(parallel_store) == memo_files(serial_store)


@pytest.mark.slow
def test_a_diverged_layer_is_a_result_and_the_next_layers_run(tmp_path, store):
    from armstone.sim.trace import SimTrace

    inputs = _inputs(store, walk_away_mps=0.15)
    art = run_stage(_stage(), _config(), inputs, tmp_path, store=store)
    m = art.metrics
    assert m["layer0.diverged"] == 0.0 and "layer0.diverged_t_s" not in m
    assert m["layer1.diverged"] == 1.0 and 3.0 < m["layer1.diverged_t_s"] < _task().layers[1].t_s[-1]
    partial = SimTrace.load(art.path("layer1/trace.npz"))
    assert partial.meta["status"] == "diverged" and partial.meta["message"]
    assert partial.t_s[-1] == pytest.approx(m["layer1.diverged_t_s"])
    from foxglove.messages import Log  # noqa: F401  (the official schema the channel uses)
    from google.protobuf import descriptor_pb2, descriptor_pool, message_factory

    with open(art.path("layer1/log.mcap"), "rb") as f:
        logs = list(make_reader(f).iter_messages(topics=["/log"]))
    schema = logs[0][0]
    pool = descriptor_pool.DescriptorPool()
    for fd in descriptor_pb2.FileDescriptorSet.FromString(schema.data).file:
        pool.Add(fd)
    log = message_factory.GetMessageClass(pool.FindMessageTypeByName(schema.name)).FromString(logs[0][2].data)
    assert schema.name == "foxglove.Log" and log.level == 4 and "diverged" in log.message
    # Cached as any result: the same config gives it again without simulating.
    again = run_stage(_stage(), _config(), inputs, tmp_path / "again", store=store)
    assert again.key == art.key and again.metrics == art.metrics


@pytest.mark.slow
def test_a_config_change_recovers_from_a_divergence(tmp_path, store):
    inputs = _inputs(store)
    bad = run_stage(_stage(), _config(layers=[0], max_ee_error_m=0.001), inputs, tmp_path, store=store)
    assert bad.metrics["layer0.diverged"] == 1.0 and bad.metrics["layer0.diverged_t_s"] < 1.0
    art = run_stage(_stage(), _config(layers=[0], max_ee_error_m=0.15), inputs, tmp_path, store=store)
    assert art.metrics["layer0.diverged"] == 0.0 and art.exists("layer0/log.mcap")


def test_bad_layers_and_missing_regions_are_input_errors(tmp_path, store):
    inputs = _inputs(store)
    with pytest.raises(InputError, match="layers must be"):
        run_stage(_stage(), _config(layers=[0, 5]), inputs, tmp_path, store=store)
    no_regions = {k: v for k, v in inputs.items() if k != "regions"}
    with pytest.raises(InputError, match="needs feasible regions"):
        run_stage(_stage(), _config(mpc=_mpc("barrier")), no_regions, tmp_path, store=store)
    with pytest.raises(InputError, match="needs symmetric regions.*regions.shape: symmetric"):
        run_stage(_stage(), _config(mpc={"mode": "hybrid", "region_form": "abs"}), inputs, tmp_path, store=store)


@pytest.mark.slow
def test_ideal_config_leaves_only_the_controller_error(tmp_path, store):
    import yaml

    from armstone.sim.trace import SimTrace

    cfg = yaml.safe_load((ROOT / "configs/sim/default.yaml").read_text())
    ideal = yaml.safe_load((ROOT / "configs/sim/ideal.yaml").read_text())
    for k, v in ideal["errors"].items():
        cfg.setdefault("errors", {}).setdefault(k, {}).update(v)  # default.yaml leaves the blocks at their defaults out
    cfg["localisation"] = ideal["localisation"]
    cfg["delay"] = ideal["delay"]
    cfg.update(layers=[0], mpc=_mpc("hybrid"), log={**cfg["log"], "mcap": False, "csv": False})
    art = run_stage(_stage(), cfg, _inputs(store), tmp_path, store=store)
    tr = SimTrace.load(art.path("layer0/trace.npz"))
    assert tr.meta["error_sources"] == [] and set(tr.meta["delay_ticks"].values()) == {0}
    np.testing.assert_array_equal(tr.base_est, tr.base_true)
    m = art.metrics
    assert m["layer0.ee_mean_mm"] < 1.0 and m["layer0.ee_max_mm"] < 3.0
    assert m["layer0.joint_limit_hits"] == 0 and m["layer0.q_limit_margin_min_rad"] > 0
    assert not art.exists("layer0/log.mcap") and not art.exists("layer0/commands.csv")


@pytest.mark.slow
def test_retiming_slows_the_reference_where_the_zigzag_turns_and_the_bead_is_measured(tmp_path, store):
    from dataclasses import replace

    from armstone.plan.retime import retime_layer
    from armstone.plan.retime_settings import RetimeSettings
    from armstone.sim.extruder_settings import ExtruderSettings
    from armstone.sim.extrusion import bead_width_metrics
    from armstone.sim.trace import SimTrace

    inputs = _inputs(store)
    quiet = {"layers": [0], "log": {"mcap": False, "csv": False}, "extruder": {"flow": "fixed"}}
    off = run_stage(_stage(), _config(**quiet), inputs, tmp_path / "off", store=store)
    retime = RetimeSettings(enabled=True, lateral_accel_mps2=0.05)  # the zig-zag's 4 mm turns at 1.4 cm/s
    on = run_stage(_stage(), _config(**quiet, retime={"enabled": True, "lateral_accel_mps2": 0.05}), inputs,
                   tmp_path / "on", store=store)
    t_off, t_on = (SimTrace.load(a.path("layer0/trace.npz")) for a in (off, on))
    layer = _task().layers[0]
    new = retime_layer(layer.xyz_m, layer.s_m, layer.t_s, retime)
    assert "retime" not in t_off.meta and t_on.meta["retime"]["lateral_accel_mps2"] == 0.05
    assert t_off.duration_s == pytest.approx(layer.t_s[-1], abs=0.011)
    # the zig-zag's 4 mm turns are taken slower: the layer lasts what the profile says
    assert t_on.duration_s == pytest.approx(new.t_new_s[-1], abs=0.011) and t_on.duration_s > t_off.duration_s + 1.0
    np.testing.assert_allclose(t_on.s_m, np.interp(t_on.t_s, new.t_new_s, layer.s_m), atol=1e-6)
    ref_speed = np.diff(t_on.s_m) / np.diff(t_on.t_s)
    assert ref_speed.min() < 0.7 * SPEED and ref_speed.max() <= SPEED * (1 + 1e-6)
    for art in (off, on):
        assert all(np.isfinite(art.metrics[f"layer0.bead_width_{k}_mm"]) for k in ("mean", "std", "min", "max"))
    # the fixed flow follows the retimed speed: the same trace at the design rate lays more where it slows
    fixed = ExtruderSettings(flow="fixed")
    assert on.metrics["layer0.bead_width_mean_mm"] == pytest.approx(
        bead_width_metrics(t_on, fixed, 0.006, 0.006, SPEED)["bead_width_mean_mm"])
    constant = bead_width_metrics(replace(t_on, meta={k: v for k, v in t_on.meta.items() if k != "retime"}), fixed,
                                  0.006, 0.006, SPEED)
    assert constant["bead_width_mean_mm"] > 1.1 * on.metrics["layer0.bead_width_mean_mm"]
    assert constant["bead_over_share"] > on.metrics["layer0.bead_over_share"]


def test_retiming_is_off_by_default():
    from armstone.stages.simulate import SimulateConfig, _run_settings

    cfg = SimulateConfig()
    assert not cfg.retime.enabled and _run_settings(cfg, None).retime is None
    assert _run_settings(SimulateConfig(retime={"enabled": True}), None).retime.enabled
