"""The ``tcpp``, ``smooth`` and ``regions`` stages end to end through the real store.

Upstream artifacts are made from the real domain objects and committed through the store as the
real upstream stages would: a two-layer task (a 1 m band of the paper's cross-hatch, out and back),
the committed test robot, and a reachability map built from it by the real builder (coarse, to
keep the test short). The stages then plan with OMPL, smooth, time-stamp and compute regions.
"""

from __future__ import annotations

import hashlib
import shutil
from pathlib import Path

import numpy as np
import pytest
from stage_runner import run_stage

from armstone.errors import InputError
from armstone.pipeline.errors import StageFailed
from armstone.pipeline.store import Store

ROOT = Path(__file__).resolve().parents[2]
ROBOT_DIR = ROOT / "tests" / "data" / "armstone_robot"

pytestmark = pytest.mark.slow


def _task(length_m: float = 1.0):
    from armstone.task import outline
    from armstone.task.parametric import PAPER_PATTERN, PAPER_PROCESS, parametric_task

    return parametric_task("band", outline.polyline([[0.0, 0.0], [length_m, 0.0]]), PAPER_PATTERN, 2,
                           PAPER_PROCESS, reverse_odd_layers=True)


def _artifact(store: Store, kind: str, tag: str, writers: dict):
    key = hashlib.sha256(f"{kind}:{tag}".encode()).hexdigest()
    if store.has(key):
        return store.lookup(key)
    staging = store.begin(key)
    for name, write in writers.items():
        write(staging.writer.path(name))
    return store.commit(staging, None, {"stage": kind, "name": kind, "config": {}, "inputs": {}, "metrics": {}})


def _copy_robot(dst: Path) -> None:
    for p in ROBOT_DIR.rglob("*"):
        if p.is_file():
            target = dst.parent / p.relative_to(ROBOT_DIR)
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(p, target)


@pytest.fixture(scope="module")
def upstream(tmp_path_factory):
    """Store and the task, robot and irm artifacts (the map is built once for the module)."""
    from armstone.reach import MapSettings, build_reachability_map
    from armstone.robot import RobotModel
    from armstone.task import PrintedVolume

    root = tmp_path_factory.mktemp("plan")
    model = RobotModel.load(ROBOT_DIR / "robot.json")
    rm = build_reachability_map(model, MapSettings(resolution_m=0.05, n_directions_all=8, n_directions_print=9,
                                                   n_yaw=4, forward_samples=20000, chunks=2))
    rm_file = root / "rm.npz"
    rm.save(rm_file)
    task = _task()

    def make(store: Store, task=task, tag="band"):
        t = _artifact(store, "slice", tag, {
            "task.npz": task.save,
            "volume.npz": lambda p: PrintedVolume.from_task(task).save(p),
        })
        r = _artifact(store, "robot", "test-robot", {"robot.json": _copy_robot})
        i = _artifact(store, "irm", "coarse", {"rm.npz": lambda p: shutil.copyfile(rm_file, p)})
        return {"task": t, "irm": i, "robot": r}

    return root, make


def _files(art) -> dict[str, bytes]:
    return {name: (art.dir / name).read_bytes() for name in art.files()}


def test_plan_smooth_regions_end_to_end(upstream, tmp_path):
    from armstone.plan.path import BasePath, Transits
    from armstone.plan.problem import ValiditySpec
    from armstone.plan.reference import BaseReference
    from armstone.plan.regions import FeasibleRegions
    from armstone.stages.regions import STAGE as REGIONS
    from armstone.stages.smooth import STAGE as SMOOTH
    from armstone.stages.tcpp import STAGE as TCPP
    from armstone.task import PrintTask

    _, make = upstream
    store = Store(tmp_path / "store")
    ins = make(store)
    plan = run_stage(TCPP, {"seed": 1}, ins, tmp_path, store=store)
    files = plan.files()
    for L in (0, 1):
        for name in ("nodes.npz", "stats.json", "path.png"):
            assert f"layer{L}/{name}" in files
    assert {"transits.npz", "validity.json"} <= set(files)
    m = plan.metrics
    assert m["layers_planned"] == 2.0
    for L in (0, 1):
        assert m[f"layer{L}.success"] == 1.0
        assert m[f"layer{L}.valid_fraction"] == 1.0 and m[f"layer{L}.contact_states"] == 0.0
        assert m[f"layer{L}.min_ri"] >= 0.4
        assert m[f"layer{L}.graph_vertices"] >= 2 * m[f"layer{L}.graph_vertices_first"]
        assert m[f"layer{L}.time_to_first_s"] > 0
    task = PrintTask.load(ins["task"].path("task.npz"))
    paths = [BasePath.load(plan.path(f"layer{L}/nodes.npz")) for L in (0, 1)]
    transits = Transits.load(plan.path("transits.npz"))
    assert len(transits.items) == 1
    assert np.allclose(transits.items[0].xyyaw[0], paths[0].nodes[-1, :3])
    assert np.allclose(transits.items[0].xyyaw[-1, :2], paths[1].nodes[0, :2])
    assert ValiditySpec.load(plan.path("validity.json")).ri_bound == 0.4

    smooth = run_stage(SMOOTH, {"seed": 1}, {"tcpp": plan, **ins}, tmp_path, store=store)
    for L in (0, 1):
        ref = BaseReference.load(smooth.path(f"layer{L}/reference.npz"))
        layer = task.layers[L]
        assert ref.t_s[0] == layer.t_s[0] and ref.t_s[-1] == layer.t_s[-1]
        assert np.allclose(np.diff(ref.t_s)[:-1], 1 / 30.0)
        assert np.allclose(ref.s_m, layer.s_at_time(ref.t_s))
        assert len(ref.nodes) <= len(paths[L].nodes)
        sm = smooth.metrics
        assert sm[f"layer{L}.valid_fraction"] == 1.0 and sm[f"layer{L}.contact_states"] == 0.0
        assert sm[f"layer{L}.path_length"] <= sm[f"layer{L}.path_length_tcpp"] + 1e-9
        assert sm[f"layer{L}.base_speed_max_mps"] < 0.5
    assert (smooth.dir / "validity.json").read_bytes() == (plan.dir / "validity.json").read_bytes()

    regions = run_stage(REGIONS, {}, {"smooth": smooth, **ins}, tmp_path, store=store)
    for L in (0, 1):
        ref = BaseReference.load(smooth.path(f"layer{L}/reference.npz"))
        reg = FeasibleRegions.load(regions.path(f"layer{L}/regions.npz"))
        assert np.array_equal(reg.t_s, ref.t_s) and reg.r.shape == (len(ref.t_s), 3)
        assert np.all(reg.r[:, :2] <= 0.25 + 1e-12) and np.all(reg.r[:, 2] <= 0.2 + 1e-12)
        assert np.all(reg.r >= 0) and reg.node_is_path_node.sum() == len(ref.nodes)
        assert regions.metrics[f"layer{L}.region_mean_rx_m"] > 0
        assert f"layer{L}/regions.png" in regions.files()
        # the default shape: each side's own extent, never inside Eq. 7's symmetric region
        assert reg.shape == "asymmetric"
        assert np.all(reg.r_minus >= reg.r - 1e-12) and np.all(reg.r_plus >= reg.r - 1e-12)
        lo, hi = reg.bounds_at(ref.t_s)
        np.testing.assert_allclose(lo, reg.r_minus)
        np.testing.assert_allclose(hi, reg.r_plus)
        for j in range(3):  # interpolated in s from the points' own sides, like r
            np.testing.assert_allclose(reg.r_minus[:, j], np.interp(ref.s_m, reg.node_s, reg.node_r_minus[:, j]))
            np.testing.assert_allclose(reg.r_plus[:, j], np.interp(ref.s_m, reg.node_s, reg.node_r_plus[:, j]))
        m = regions.metrics
        assert m[f"layer{L}.region_zero_width_fraction"] <= m[f"layer{L}.region_zero_fraction"]

    # the paper's shape: Eq. 7's r on both sides; the same extents, another artifact
    sym = run_stage(REGIONS, {"shape": "symmetric"}, {"smooth": smooth, **ins}, tmp_path, store=store)
    assert sym.key != regions.key
    for L in (0, 1):
        a = FeasibleRegions.load(regions.path(f"layer{L}/regions.npz"))
        b = FeasibleRegions.load(sym.path(f"layer{L}/regions.npz"))
        assert b.shape == "symmetric" and np.array_equal(b.r_minus, b.r) and np.array_equal(b.r_plus, b.r)
        for name in ("node_r", "node_r_plus", "node_r_minus", "r"):
            assert np.array_equal(getattr(a, name), getattr(b, name))


def test_same_seed_same_bytes_and_a_resumed_run_matches(upstream, tmp_path, monkeypatch):
    import armstone.stages.tcpp as tcpp_stage

    _, make = upstream
    store_a = Store(tmp_path / "a")
    a = run_stage(tcpp_stage.STAGE, {"seed": 4}, make(store_a), tmp_path / "ra", store=store_a)

    # the second run dies after layer 0 is committed, then is run again and resumes
    store_b = Store(tmp_path / "b")
    ins_b = make(store_b)
    real = tcpp_stage._plan_job

    def dies_on_layer_1(job):
        if job["layer"] == 1:
            raise RuntimeError("killed")
        return real(job)

    monkeypatch.setattr(tcpp_stage, "_plan_job", dies_on_layer_1)
    with pytest.raises(StageFailed):
        run_stage(tcpp_stage.STAGE, {"seed": 4}, ins_b, tmp_path / "rb", store=store_b)
    monkeypatch.setattr(tcpp_stage, "_plan_job", real)
    b = run_stage(tcpp_stage.STAGE, {"seed": 4}, ins_b, tmp_path / "rb", store=store_b)
    assert b.manifest["resumed_units"] == ["layer0"]
    # the reused layer keeps its wall-clock figures (from its checkpoint), apart from the results
    for L in (0, 1):
        assert b.timings[f"layer{L}.time_to_first_s"] > 0 and f"layer{L}.time_to_first_s" in b.metrics
    assert b.timings["planning_time_s"] == pytest.approx(
        sum(v for k, v in b.timings.items() if k.endswith(".planning_time_s")))  # layers and transits
    assert b.timings["planning_time_s"] > b.timings["layer0.planning_time_s"] + b.timings["layer1.planning_time_s"] - 1e-9
    assert a.key == b.key
    assert _files(a) == _files(b)

    c = run_stage(tcpp_stage.STAGE, {"seed": 5}, make(store_a), tmp_path / "rc", store=store_a)
    assert c.key != a.key
    assert (c.dir / "layer0/nodes.npz").read_bytes() != (a.dir / "layer0/nodes.npz").read_bytes()

    # layers planned in parallel worker processes: the same bytes again
    store_d = Store(tmp_path / "d")
    d = run_stage(tcpp_stage.STAGE, {"seed": 4}, make(store_d), tmp_path / "rd", store=store_d, workers=2)
    assert _files(d) == _files(a)


def test_task_out_of_reach_is_an_input_error_before_planning(upstream, tmp_path, monkeypatch):
    """A band 2.2 m off the floor is out of the arm's reach: stop before planning, with a PNG."""
    from armstone.stages.tcpp import STAGE as TCPP
    from armstone.task.layer import Layer
    from armstone.task.print_task import PrintTask

    _, make = upstream
    task = _task()
    high = PrintTask(task.name, [Layer(l.index, l.xyz_m + [0, 0, 2.2], l.quat_wxyz, l.s_m, l.t_s, l.extruding,
                                       l.z_top_m, l.height_m) for l in task.layers],
                     task.bead_width_m, task.layer_height_m, task.speed_mps, task.spacing_m, task.lift_m)
    store = Store(tmp_path / "store")
    with pytest.raises(InputError, match="reachable with RI >= 0.4"):
        run_stage(TCPP, {}, make(store, high, "high"), tmp_path, store=store)


def test_stuck_layer_names_layer_s_reason_and_writes_a_picture(upstream, tmp_path, monkeypatch):
    """Part of layer 1 runs 2.2 m up, out of the arm's reach: layer, s, reason and a PNG of the spot."""
    from armstone.stages.tcpp import STAGE as TCPP
    from armstone.task.layer import Layer
    from armstone.task.print_task import PrintTask

    _, make = upstream
    task = _task()
    layers = list(task.layers)
    l1 = layers[1]
    xyz = l1.xyz_m.copy()
    xyz[(l1.s_m > 3.0) & (l1.s_m < 3.5), 2] += 2.2
    layers[1] = Layer(1, xyz, l1.quat_wxyz, l1.s_m, l1.t_s, l1.extruding, l1.z_top_m, l1.height_m)
    bad = PrintTask(task.name, layers, task.bead_width_m, task.layer_height_m, task.speed_mps, task.spacing_m,
                    task.lift_m)
    store = Store(tmp_path / "store")
    with pytest.raises(InputError) as err:
        run_stage(TCPP, {}, make(store, bad, "partly-high"), tmp_path, store=store)
    msg = str(err.value)
    assert "task 'band'" in msg and "layer 1 (reported as layer 2)" in msg and "reach:" in msg
    s = float(msg.split("s = ")[1].split(" m")[0])
    assert 3.0 <= s <= 3.0 + 0.1 + 1e-9  # the first pre-check point past the raised stretch's start
    png = Path(msg.split("Picture of the spot: ")[1].strip())
    assert png.is_file() and png.parent == store.root / "diagnostics" / "tcpp"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list((store.root / "artifacts").glob("*/layer0"))  # nothing of the failed stage is kept
    assert not list((store.root / "units").glob("*/layer0"))  # stopped before planning even layer 0
