"""The simulate stage's layer keys (armstone/stages/simulate_memo.py): every config key that reaches a
layer's closed loop changes that layer's key; a fault in another layer, the log and the metrics'
settings do not.

Each leaf of the default config is changed in turn (a bool flipped, a number scaled, a choice
swapped) and the layer key compared, built as the stage builds it (``_run_settings``); the keys
that leave it alone are listed below with why, so a setting that stops reaching the key fails here.
"""

from __future__ import annotations

import typing
from dataclasses import replace

import numpy as np
import pytest

from armstone.sim.session import LayerReference
from armstone.stages.faults_config import fault_run
from armstone.stages.simulate import STAGE, SimulateConfig, _run_settings
from armstone.stages.simulate_memo import layer_key, plain

INPUTS = {"task": "t" * 64, "robot": "r" * 64, "irm": "i" * 64}

#: Config keys that do not reach a layer's closed loop, and why.
NOT_IN_THE_LOOP = {
    "layers": "which layers run: each layer's loop is its own",
    "start_branch": "resolved against the plan before the loop; the resolved class is in the key (test below)",
    "contact_rate_hz": "a metric of the files, recomputed from the stored result",
    # the latency is in ticks of the kind in use (external): the other kinds' delays do not reach it
    "delay.base_measurement_s.odometry": "the delay of another localisation kind",
    "delay.base_measurement_s.slam": "the delay of another localisation kind",
    # issue 17's retiming: its limits reach a layer only when it is on (test below)
    "retime.lateral_accel_mps2": "the retiming's limit, used only with retime.enabled",
    "retime.tangential_accel_mps2": "the retiming's limit, used only with retime.enabled",
    "retime.curvature_window_m": "the retiming's window, used only with retime.enabled",
}


#: Blocks the stage derives from the stored result, never handed to the loop: the log, and issue 17's
#: extruder model (bead-width metrics of the trace; where the block exists)...
DERIVED = ("log.", "extruder.")
#: ...but for what the loop records for the extruder: the nozzle speed the MPC's plan predicts a dead
#: time ahead (trace field nozzle_speed_plan), recorded while the extruder is on.
EXTRUDER_IN_THE_LOOP = ("extruder.enabled", "extruder.delay_s")


def _ref(layer: int, shift: float = 0.0) -> LayerReference:
    t = np.linspace(0.0, 10.0, 41)
    xyz = np.column_stack([0.85 + 0 * t, -0.1 + 0.03 * t + shift, np.full_like(t, 0.016 + 0.006 * layer)])
    quat = np.tile([0.0, 1.0, 0.0, 0.0], (len(t), 1))
    return LayerReference(layer, t, 0.03 * t, xyz, quat, np.ones(len(t), bool), t, np.zeros((len(t), 3)),
                          t, np.full((len(t), 3), 0.05), np.full((len(t), 3), 0.06))


def _key(cfg: SimulateConfig, layer: int = 0, ref: LayerReference | None = None, branch: str | None = "elbow_up",
         inputs: dict | None = None) -> str:
    run = _run_settings(cfg, branch)
    if cfg.faults.events:
        run = replace(run, faults=fault_run(cfg.faults))
    return layer_key(STAGE.version, run, ref or _ref(layer), inputs or INPUTS)


def _leaves(d: dict, prefix: str = ""):
    for k, v in d.items():
        if isinstance(v, dict):
            yield from _leaves(v, f"{prefix}{k}.")
        else:
            yield f"{prefix}{k}", v


def _annotation(path: str):
    model: typing.Any = SimulateConfig
    ann = None
    for part in path.split("."):
        ann = model.model_fields[part].annotation
        model = ann
    return ann


#: Values to try where the default gives none (None, a free string).
OTHER_VALUES = {"layers": [[0]], "q_start": [[0.0, -1.0, 1.0, 0.0, 1.0, 0.0]], "mpc.base_weights": [[1.0, 2.0, 3.0]],
                "mpc.qp_backend": ["osqp"]}


def _candidates(path: str, v):
    if path in OTHER_VALUES:
        return OTHER_VALUES[path]
    if isinstance(v, bool):
        return [not v]
    if isinstance(v, int):
        return [v + 1, v * 2, v - 1]
    if isinstance(v, float):
        return [v * 2.0 if v else 0.5, v * 0.5, v + 0.1, v + 1.0]
    if isinstance(v, list):
        return [[x * 2.0 for x in v]]
    if isinstance(v, str):
        args = typing.get_args(_annotation(path))
        return [a for a in args if isinstance(a, str) and a != v]
    return []


def _set(d: dict, path: str, value) -> dict:
    out = {k: (dict(v) if isinstance(v, dict) else v) for k, v in d.items()}
    node, parts = out, path.split(".")
    for part in parts[:-1]:
        node[part] = {k: (dict(v) if isinstance(v, dict) else v) for k, v in node[part].items()}
        node = node[part]
    node[parts[-1]] = value
    return out


def _changes_key(base: dict, path: str, value) -> bool | None:
    """Whether setting ``path`` to ``value`` changes layer 0's key (None: not a valid config)."""
    try:
        cfg = SimulateConfig.model_validate(_set(base, path, value))
        return _key(cfg) != _key(SimulateConfig.model_validate(base))
    except (ValueError, TypeError):
        return None


def test_every_key_that_reaches_the_loop_changes_the_layer_key():
    base = SimulateConfig().model_dump(mode="json")
    unchanged, tried = [], 0
    for path, v in _leaves(base):
        if path.startswith(DERIVED + ("faults.",)) and path not in EXTRUDER_IN_THE_LOOP:
            continue  # what is derived from the stored result: below; faults: their own tests
        results = [_changes_key(base, path, c) for c in _candidates(path, v)]
        results = [r for r in results if r is not None]
        tried += 1
        if not any(results):
            unchanged.append(path)
    assert tried >= 80
    assert sorted(unchanged) == sorted(NOT_IN_THE_LOOP), "keys that leave the layer key alone: " + ", ".join(unchanged)


def test_the_other_kinds_delays_reach_the_key_when_their_kind_is_used():
    for kind in ("odometry", "slam"):
        base = SimulateConfig(localisation={"kind": kind}).model_dump(mode="json")
        assert _changes_key(base, f"delay.base_measurement_s.{kind}", 0.05)


def test_what_is_derived_from_the_stored_result_leaves_the_layer_key_alone():
    base = SimulateConfig().model_dump(mode="json")
    tried = 0
    for path, v in _leaves(base):
        if path.startswith(DERIVED) and path != "log.start_time_utc" and path not in EXTRUDER_IN_THE_LOOP:
            for c in _candidates(path, v):
                changed = _changes_key(base, path, c)
                assert changed in (False, None), path
                tried += changed is False
    assert tried >= 10
    assert _changes_key(base, "log.start_time_utc", "2027-01-01T00:00:00Z") is False


def test_start_pose_resolved_branch_robot_and_reference_are_in_the_key():
    cfg = SimulateConfig()
    k = _key(cfg)
    assert _key(SimulateConfig(q_start=[0.0, -1.0, 1.0, 0.0, 1.0, 0.0])) != k
    assert _key(cfg, branch="elbow_down") != k and _key(cfg, branch=None) != k
    assert _key(cfg, inputs={**INPUTS, "robot": "x" * 64}) != k
    assert _key(cfg, ref=_ref(0, shift=1e-9)) != k  # the layer's own reference, by content
    assert _key(cfg, ref=_ref(1)) != k and _key(cfg, layer=1) != k
    # the task and map reach a layer only through its re-plan, i.e. when it has a fault
    assert _key(cfg, inputs={**INPUTS, "task": "x" * 64, "irm": "y" * 64}) == k


def _faults(*events, **blocks) -> dict:
    return {"events": [dict(e) for e in events], **blocks}


E0 = {"kind": "estop", "layer": 0, "t_s": 5.0, "duration_s": 1.0}
E1 = {"kind": "loc_jump", "layer": 1, "t_s": 3.0, "duration_s": 1.0, "size_m": 0.05}


def test_a_fault_changes_its_own_layer_key_only():
    clean = SimulateConfig()
    faulted = SimulateConfig(faults=_faults(E0, detection={"ee_error_m": 0.02}, recovery={"max_recoveries": 5}))
    assert _key(faulted, layer=1) == _key(clean, layer=1)
    assert _key(faulted, layer=0) != _key(clean, layer=0)
    both = SimulateConfig(faults=_faults(E0, E1))
    only1 = SimulateConfig(faults=_faults(E1))
    assert _key(both, layer=1) != _key(clean, layer=1)
    # a fault is named by its place in the list (fault<i> in the metrics and the log)
    assert _key(both, layer=1) != _key(only1, layer=1)
    assert _key(SimulateConfig(faults=_faults(E1, E0)), layer=1) == _key(only1, layer=1)


@pytest.mark.parametrize("path", [p for p, _ in _leaves(SimulateConfig().model_dump(mode="json")["faults"])
                                  if p != "events"])
def test_the_detection_and_recovery_settings_reach_a_faulted_layer_only(path):
    base = SimulateConfig(faults=_faults(E0)).model_dump(mode="json")
    v = dict(_leaves(base["faults"]))[path]
    for c in _candidates(f"faults.{path}", v):
        try:
            changed = SimulateConfig.model_validate(_set(base, f"faults.{path}", c))
        except ValueError:
            continue
        orig = SimulateConfig.model_validate(base)
        assert _key(changed, layer=0) != _key(orig, layer=0)
        assert _key(changed, layer=1) == _key(orig, layer=1)
        return
    pytest.fail(f"no valid change of faults.{path}")


def test_every_fault_event_field_reaches_its_layer_key():
    base = SimulateConfig(faults=_faults(E0))
    for field, value in {"kind": "base_stall", "t_s": 6.0, "t_jitter_s": 0.5, "duration_s": 2.0, "size_m": 0.1,
                         "direction_rad": 1.0}.items():
        changed = SimulateConfig(faults=_faults({**E0, field: value}))
        assert _key(changed) != _key(base), field


def test_a_faulted_layer_depends_on_what_its_replan_reads():
    from armstone.plan.replan import RegionParams
    from armstone.sim.layer_run import ReplanSource

    cfg = SimulateConfig(faults=_faults(E0))
    run = replace(_run_settings(cfg, None), faults=fault_run(cfg.faults))
    params = RegionParams(0.03, 0.03, 0.25, 0.2, 0.0, "asymmetric")
    src = ReplanSource("/a/task", "/a/irm", "/a/robot", None, params, 0)
    k0 = layer_key(STAGE.version, replace(run, replan=src), _ref(0), INPUTS)
    assert k0 != layer_key(STAGE.version, run, _ref(0), INPUTS)
    for inputs in ({**INPUTS, "irm": "y" * 64}, {**INPUTS, "task": "x" * 64}):
        assert layer_key(STAGE.version, replace(run, replan=src), _ref(0), inputs) != k0
    moved = replace(src, task_dir="/b/task", irm_dir="/b/irm", robot_dir="/b/robot")  # the same artifacts elsewhere
    assert layer_key(STAGE.version, replace(run, replan=moved), _ref(0), INPUTS) == k0
    other = replace(src, regions=replace(params, cap_m=0.3))
    assert layer_key(STAGE.version, replace(run, replan=other), _ref(0), INPUTS) != k0
    assert layer_key(STAGE.version, replace(run, replan=src), _ref(1), INPUTS) == layer_key(
        STAGE.version, run, _ref(1), INPUTS)  # layer 1 has no fault: no re-plan


def test_the_stage_version_is_in_the_key_and_unknown_values_are_refused():
    run = _run_settings(SimulateConfig(), None)
    assert layer_key("8", run, _ref(0), INPUTS) != layer_key("9", run, _ref(0), INPUTS)
    with pytest.raises(TypeError, match="cannot hold"):
        plain({"x": object()})


def test_the_retimings_limits_reach_the_key_when_it_is_on():
    base = SimulateConfig(retime={"enabled": True}).model_dump(mode="json")
    for path in ("retime.lateral_accel_mps2", "retime.tangential_accel_mps2", "retime.curvature_window_m"):
        assert _changes_key(base, path, 2.0 * _leaf(base, path)), path
    assert _key(SimulateConfig(retime={"enabled": True})) != _key(SimulateConfig())


def _leaf(d: dict, path: str):
    for part in path.split("."):
        d = d[part]
    return d
