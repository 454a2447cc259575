"""The MPC's clearance to the print against a low lift, through the simulate stage (issue 17).

A two-layer zig-zag band whose nozzle path rides only 1 mm over each layer: the plant's sag (up to
about 4 mm at full stretch; about 2 mm with this band's reach, together with the jitter) reaches further than that, and the MPC's kinematic model sees
neither. With ``mpc.print_clearance`` off the nozzle enters the bead; with it on (the default) it
stays out. pybullet, the whole-body MPC and the store run for real; upstream artifacts are made
from domain objects as in ``test_simulate_stage.py``.
"""

from __future__ import annotations

import hashlib
import shutil
from pathlib import Path

import numpy as np
import pytest
from stage_runner import run_stage

from armstone.pipeline.store import Store

ROOT = Path(__file__).resolve().parents[2]
ROBOT_DIR = ROOT / "tests" / "data" / "armstone_robot"
LENGTH_M, SPEED, LIFT_M, H = 0.24, 0.03, 0.001, 0.006  # 11.7 s a layer, the path 1 mm over its layer


def _task():
    from armstone.task.layer import NOZZLE_DOWN_WXYZ, Layer
    from armstone.task.print_task import PrintTask

    layers = []
    for L in range(2):
        s = np.arange(0.0, LENGTH_M + 1e-9, 0.0025)
        sign = 1 if L % 2 == 0 else -1
        x = 0.85 + sign * 0.01 * np.sin(2 * np.pi * s / 0.04)
        xyz = np.column_stack([x, -0.1 + s, np.full(len(s), H * (L + 1) + LIFT_M)])
        arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(xyz, axis=0), axis=1))])
        layers.append(Layer(L, xyz, np.tile(NOZZLE_DOWN_WXYZ, (len(s), 1)), arc, arc / SPEED,
                            np.ones(len(s), bool), H * (L + 1), H))
    return PrintTask("low-lift band", layers, 0.006, H, SPEED, 0.0025, LIFT_M)


def _artifact(store: Store, kind: str, writers: dict):
    key = hashlib.sha256(f"clearance:{kind}:{sorted(writers)}".encode()).hexdigest()
    if store.has(key):
        return store.lookup(key)
    staging = store.begin(key)
    for name, write in writers.items():
        write(staging.writer.path(name))
    return store.commit(staging, None, {"stage": kind, "name": kind, "config": {}, "inputs": {}, "metrics": {}})


def _inputs(store: Store):
    from armstone.plan.reference import BaseReference
    from armstone.plan.regions import FeasibleRegions

    task = _task()
    smooth, regions = {}, {}
    for layer in task.layers:
        t = np.arange(0.0, layer.t_s[-1] + 0.05, 0.1)
        s = np.interp(t, layer.t_s, layer.s_m)
        y = np.interp(t, layer.t_s, layer.xyz_m[:, 1])
        xyyaw = np.column_stack([np.zeros(len(t)), y, np.zeros(len(t))])
        nodes = np.column_stack([xyyaw[[0, -1]], s[[0, -1]]])
        smooth[f"layer{layer.index}/reference.npz"] = BaseReference(layer.index, t, xyyaw, s, 10.0, nodes, nodes).save
        r = np.full((len(t), 3), 0.06)
        reg = FeasibleRegions(layer.index, s, r, r, r, np.ones(len(t), bool), t, r, r, r, "symmetric",
                              (0.03, 0.03), (0.25, 0.2))
        regions[f"layer{layer.index}/regions.npz"] = reg.save

    def robot(name):
        return lambda p: shutil.copyfile(ROBOT_DIR / name, p)

    robot_files = {str(p.relative_to(ROBOT_DIR)): robot(str(p.relative_to(ROBOT_DIR)))
                   for p in ROBOT_DIR.rglob("*") if p.is_file()}
    return {
        "task": _artifact(store, "slice", {"task.npz": task.save}),
        "robot": _artifact(store, "robot", robot_files),
        "smooth": _artifact(store, "smooth", smooth),
        "regions": _artifact(store, "regions", regions),
    }


@pytest.mark.slow
def test_clearance_keeps_the_nozzle_out_of_the_print_that_it_enters_without(tmp_path):
    from armstone.stages.simulate import STAGE

    store = Store(tmp_path / "store")
    inputs = _inputs(store)
    base = {"layers": [0, 1], "seed": 0, "mpc": {"mode": "hybrid"}, "log": {"mcap": False, "csv": False}}
    off = run_stage(STAGE, {**base, "mpc": {"mode": "hybrid", "print_clearance": False}}, inputs, tmp_path,
                    store=store).metrics
    on = run_stage(STAGE, base, inputs, tmp_path, store=store).metrics
    for L in (0, 1):
        assert off[f"layer{L}.diverged"] == 0 and on[f"layer{L}.diverged"] == 0
        assert on[f"layer{L}.print_penetration_max_mm"] == 0.0, on
        assert on[f"layer{L}.print_clearance_min_mm"] > 0.0
    # without the term the nozzle goes into the bead: the test fails if the plant's errors stop reaching it
    assert max(off[f"layer{L}.print_penetration_max_mm"] for L in (0, 1)) > 0.0, {k: v for k, v in {**off, **{"on." + k: v for k, v in on.items()}}.items() if "print" in k or "ee_m" in k}
    # the price: the nozzle rides higher than its path, so the tracking error grows
    assert on["layer1.ee_mean_mm"] > off["layer1.ee_mean_mm"]
