"""Fault injection (armstone.sim.faults) and detection (armstone.sim.fault_detect) on the real plant.

The plant is the committed robot in pybullet with its base drive; the controller is the
differential-IK stand-in of sim_helpers, so each test takes a second or two.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from sim_helpers import DiffIKController, load_robot, make_plant, straight_line

from armstone.robot import WholeBodyKinematics
from armstone.sim.fault_detect import FaultDetector
from armstone.sim.fault_settings import DetectionSettings, FaultEvent
from armstone.sim.faults import FaultyController, FaultyLocalisation, FaultyPlant, ForcedSolverFailure, LayerFaults
from armstone.sim.localisation import ExternalTracking
from armstone.sim.loop import run_layer
from armstone.sim.start_pose import start_configuration


@pytest.fixture(scope="module")
def model():
    return load_robot()


def _faults(*events: FaultEvent, seed: int = 0) -> LayerFaults:
    return LayerFaults(list(events), 0, seed)


def test_events_are_checked_and_random_onsets_follow_the_seed():
    with pytest.raises(ValueError, match="unknown fault kind"):
        FaultEvent(kind="meteor")
    with pytest.raises(ValueError, match="duration_s"):
        FaultEvent(kind="estop", duration_s=0.0)
    ev = [FaultEvent(kind="estop", t_s=30.0, t_jitter_s=60.0), FaultEvent(kind="base_stall", layer=1)]
    a, b, c = (LayerFaults(ev, 0, s) for s in (0, 0, 1))
    assert len(a.items) == 1  # the layer-1 event is not layer 0's
    assert a.items[0].t0_s == b.items[0].t0_s != c.items[0].t0_s
    onsets = [LayerFaults(ev, 0, s).items[0].t0_s for s in range(20)]
    assert all(30.0 <= t <= 90.0 for t in onsets) and np.ptp(onsets) > 20.0
    f = a.items[0]
    assert a.active("estop", f.t0_s) is f and a.active("estop", f.t1_s) is None
    assert a.cleared_at(f.t0_s + 1.0) == f.t1_s and a.cleared_at(f.t1_s + 1.0) == f.t1_s + 1.0


def _drive(model, faults: LayerFaults, u: np.ndarray, seconds: float):
    """Base poses and joints under a constant command ``u`` through the faulty plant."""
    rng = np.random.default_rng(0)
    plant = make_plant(model, rng)
    try:
        fp = FaultyPlant(plant, faults)
        fp.reset(0.0, np.zeros(3), model.q_home)
        poses, qs = [], []
        for _ in range(int(round(seconds / plant.dt))):
            st = fp.step(u)
            poses.append(st.base_xyyaw)
            qs.append(st.q)
        return np.array(poses), np.array(qs)
    finally:
        plant.close()


def test_a_stalled_base_stays_put_and_moves_again_after_the_stall(model):
    u = np.zeros(9)
    u[0] = 0.1
    poses, _ = _drive(model, _faults(FaultEvent(kind="base_stall", t_s=0.0, duration_s=0.5)), u, 1.0)
    assert np.allclose(poses[:49], 0.0)
    assert poses[-1, 0] > 0.02  # free again: 0.1 m/s for the last half second, less the wheels' lag
    free, _ = _drive(model, _faults(), u, 1.0)
    assert free[-1, 0] > poses[-1, 0] + 0.04


def test_a_slip_burst_drifts_its_size_in_its_direction_unseen_by_the_wheels(model):
    ev = FaultEvent(kind="wheel_slip", t_s=0.2, duration_s=0.3, size_m=0.05, direction_rad=math.pi / 2)
    poses, _ = _drive(model, _faults(ev), np.zeros(9), 1.0)
    assert poses[-1, 1] == pytest.approx(0.05, abs=1e-3) and abs(poses[-1, 0]) < 1e-9
    assert np.allclose(poses[:19], 0.0)


def test_the_estop_stops_base_and_arm(model):
    u = np.full(9, 0.05)
    poses, qs = _drive(model, _faults(FaultEvent(kind="estop", t_s=0.0, duration_s=1.0)), u, 0.8)
    assert np.abs(poses).max() < 1e-9
    assert np.abs(qs[-1] - qs[0]).max() < 0.01  # the servo holds (jitter off): no 0.04 rad of motion
    _, moving = _drive(model, _faults(), u, 0.8)
    assert np.abs(moving[-1] - moving[0]).max() > 0.03


def test_jump_and_dropout_of_the_localisation():
    rng = np.random.default_rng(0)
    f = _faults(FaultEvent(kind="loc_jump", t_s=0.1, duration_s=0.2, size_m=0.05),
                FaultEvent(kind="loc_dropout", t_s=0.5, duration_s=0.2))
    loc = FaultyLocalisation(ExternalTracking(0.0, 0.0, rng), f)
    loc.reset(np.zeros(3))
    est, age = [], []
    for k in range(1, 100):
        truth = np.array([0.01 * k, 0.0, 0.0])
        est.append(loc.update(0.01 * k, truth, np.zeros(3), 0.01) - truth)
        age.append(loc.pose_age_s)
    est, age = np.array(est), np.array(age)
    # (tick times k * 0.01 s meet the window's ends within rounding: the edges are left out)
    assert np.allclose(est[10:28, 0], 0.05) and np.allclose(est[:8], 0.0) and np.allclose(est[30:48], 0.0)
    assert age[50:68].max() == pytest.approx(0.18, abs=0.011) and np.all(age[70:] == 0)
    assert est[55, 0] < -0.05  # the held pose lags the moving truth


def test_the_solver_fails_inside_its_window_only():
    class Ctl:
        barrier_names = ()

        def update(self, t, x):
            return "policy"

    c = FaultyController(Ctl(), _faults(FaultEvent(kind="mpc_failure", t_s=1.0, duration_s=0.5)))
    assert c.update(0.9, None) == "policy" and c.update(1.5, None) == "policy"
    with pytest.raises(ForcedSolverFailure, match="mpc_failure"):
        c.update(1.2, None)


def _loop(model, faults: LayerFaults, settings: DetectionSettings, resume_after=False):
    """A 4 s straight line under the differential-IK controller, watched by the detector."""
    rng = np.random.default_rng(1)
    tl, _ = straight_line(4.0)
    plant = make_plant(model, rng)
    try:
        fp = FaultyPlant(plant, faults)
        loc = FaultyLocalisation(ExternalTracking(0.0, 0.0, rng), faults)
        det = FaultDetector(settings, tl, fp, loc)
        q0 = start_configuration(model, tl.base_ref[0], tl.ee_ref[0, :3], tl.ee_ref[0, 3:])
        ctl = FaultyController(DiffIKController(WholeBodyKinematics.from_model(model), tl), faults)
        tr = run_layer(0, fp, loc, ctl, tl, tl.base_ref[0], q0, mpc_rate_hz=30.0, max_ee_error_m=0.2, monitor=det)
        if not resume_after:
            return tr, None
        state, est = fp.current_state(), loc.last.copy()
        k = len(tr) - 1
        rest = type(tl)(*(a[k:] for a in (tl.t_s, tl.s_m, tl.ee_ref, tl.extruding, tl.base_ref, tl.region_r_minus,
                                          tl.region_r_plus)))
        more = run_layer(0, fp, loc, DiffIKController(WholeBodyKinematics.from_model(model), tl), rest, est, state.q,
                         mpc_rate_hz=30.0, max_ee_error_m=0.2, resume=(state, est))
        return tr, more
    finally:
        plant.close()


@pytest.mark.parametrize("event, reason", [
    (FaultEvent(kind="estop", t_s=1.0, duration_s=1.0), "e-stop"),
    (FaultEvent(kind="loc_dropout", t_s=1.0, duration_s=1.0), "no pose"),
    (FaultEvent(kind="loc_jump", t_s=1.0, duration_s=1.0, size_m=0.05), "jumped"),
    (FaultEvent(kind="base_stall", t_s=1.0, duration_s=2.5), "feasible region"),
    (FaultEvent(kind="wheel_slip", t_s=1.0, duration_s=0.2, size_m=0.1, direction_rad=math.pi / 2), "region"),
])
def test_each_fault_is_detected_and_the_segment_stops_there(model, event, reason):
    tr, _ = _loop(model, _faults(event), DetectionSettings())
    assert tr.meta["status"] == "stopped" and reason in tr.meta["message"]
    t_stop = float(tr.t_s[-1])
    assert 1.0 <= t_stop < 1.0 + event.duration_s + 0.2
    bound = DetectionSettings().pose_timeout_s if event.kind == "loc_dropout" else 0.0
    if event.kind in ("estop", "loc_jump", "loc_dropout"):  # signals: at once (the dropout after its timeout)
        assert t_stop == pytest.approx(1.0 + bound, abs=0.015)


def test_the_nozzle_error_window_and_no_false_stop_without_faults(model):
    clean, _ = _loop(model, _faults(), DetectionSettings())
    assert clean.meta["status"] == "complete"
    err = clean.ee_error_m()
    tight = DetectionSettings(ee_error_m=float(np.percentile(err[50:], 10)), ee_window_s=0.2)
    tr, _ = _loop(model, _faults(), tight)
    assert tr.meta["status"] == "stopped" and "nozzle error" in tr.meta["message"]
    over = err[: len(tr)] > tight.ee_error_m
    assert over[-21:].all()  # it waited out the window


def test_a_stopped_loop_resumes_from_the_plant_as_it_is(model):
    tr, more = _loop(model, _faults(FaultEvent(kind="estop", t_s=1.0, duration_s=0.05)), DetectionSettings(),
                     resume_after=True)
    assert more.meta["status"] == "complete"
    assert more.t_s[0] == tr.t_s[-1]  # the stop tick is where the next segment starts
    assert np.array_equal(more.base_true[0], tr.base_true[-1]) and np.array_equal(more.q[0], tr.q[-1])


def test_the_faults_block_checks_its_keys_and_is_off_without_events():
    from pydantic import ValidationError

    from armstone.stages.faults_config import FaultsConfig, fault_run

    with pytest.raises(ValidationError, match="kind"):
        FaultsConfig.model_validate({"events": [{"kind": "meteor"}]})
    with pytest.raises(ValidationError, match="sise_m"):
        FaultsConfig.model_validate({"events": [{"kind": "loc_jump", "sise_m": 0.05}]})
    assert fault_run(FaultsConfig()) is None
    run = fault_run(FaultsConfig.model_validate({"events": [{"kind": "wheel_slip", "t_s": "3 s", "size_m": "5 cm"}],
                                                 "recovery": {"enabled": False}}))
    assert run.events[0].t_s == 3.0 and run.events[0].size_m == pytest.approx(0.05) and not run.recovery.enabled


def test_the_faults_pipeline_runs_every_kind_once_and_requires_its_recovery():
    from pathlib import Path

    from armstone.pipeline.spec import load_pipeline
    from armstone.sim.fault_settings import FAULT_KINDS
    from armstone.stages import registry

    root = Path(__file__).resolve().parents[3]
    pipe = load_pipeline(root / "pipelines" / "faults.yaml", registry())
    sims = {n: s for n, s in pipe.stages.items() if s.kind == "simulate"}
    kinds = sorted(e.kind for s in sims.values() for e in s.config.faults.events)
    assert kinds == sorted(FAULT_KINDS)
    for s in sims.values():
        assert s.config.layers == [0] and s.config.faults.recovery.enabled and s.inputs["irm"] == "irm"
        assert len(s.require) == 2  # recovered, and no extrusion out of the region
    evals = [s for s in pipe.stages.values() if s.kind == "evaluate"]
    assert len(evals) == len(FAULT_KINDS) and all(len(s.require) == 2 for s in evals)  # complete, covered
