"""Faults mid-print end to end (issue 18): every real stage on a short version of the smoke task.

Layer 0 meets five faults one after another (e-stop, pose dropout, pose jump, forced MPC failure
and a slip burst of 30 cm, beyond the regions' 24 cm cap so it leaves its region wherever it
happens). With recovery each is detected, the rest of the layer is re-planned with the real TCPP
(OMPL), smoothing and regions, and the layer completes; without recovery the same faults leave
it incomplete. Layer 1 has no fault: its simulated files are those of the run without any faults,
and it is not simulated again (the stage finds its closed loop in the store's memo).
(A base stall is left to pipelines/faults.yaml: on a layer whose base crawls at millimetres a
second, a stall is only felt where its region is narrow, and this short task has no such spot.)
"""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
pytestmark = pytest.mark.slow

TASK = """name: faults-mini
source:
  kind: parametric
  layers: 2
  outline: {kind: polyline, points_m: [[-0.5, -0.2], [-0.2, -0.2]]}
  pattern: {kind: cross_hatch, width_m: 6 cm, pitch_m: 1 cm, tilt_rad: 15 deg, alternate: true, corner_radius_m: 33 mm}
bead_width_m: 6 mm
layer_height_m: 6 mm
lift_m: 1 cm
speed_mps: 3 cm/s
spacing_m: 2.5 mm
"""

FAULTS = """events:
  - {kind: estop, layer: 0, t_s: 5, duration_s: 1}
  - {kind: loc_dropout, layer: 0, t_s: 12, duration_s: 1}
  - {kind: loc_jump, layer: 0, t_s: 19, duration_s: 1, size_m: 0.05}
  - {kind: mpc_failure, layer: 0, t_s: 26, duration_s: 0.5}
  - {kind: wheel_slip, layer: 0, t_s: 33, duration_s: 0.5, size_m: 0.3, direction_rad: 1.5708}
recovery: {max_recoveries: 5}
"""


def _sim(name: str, extra: str) -> str:
    return f"""  {name}:
    uses: simulate
    inputs: {{task: task, robot: robot, smooth: smooth, regions: regions, irm: irm}}
    config:
      - {ROOT}/configs/sim/default.yaml
      - {{include: {ROOT}/configs/mpc/default.yaml, at: mpc}}
      - {{include: {ROOT}/configs/mpc/hybrid.yaml, at: mpc}}
      - {{include: {ROOT}/configs/sim/localisation/external.yaml, at: localisation}}
{extra}"""


def _pipeline(work: Path) -> Path:
    (work / "task.yaml").write_text(TASK)
    (work / "faults.yaml").write_text(FAULTS)
    up = f"""name: faults-mini
stages:
  task: {{uses: slice, config: {work}/task.yaml}}
  robot: {{uses: robot, config: {ROOT}/configs/robot/armstone.yaml}}
  irm: {{uses: irm, inputs: {{robot: robot}}, config: {ROOT}/configs/irm/coarse.yaml}}
  plan: {{uses: tcpp, inputs: {{task: task, irm: irm, robot: robot}}, config: {ROOT}/configs/tcpp/default.yaml}}
  smooth: {{uses: smooth, inputs: {{tcpp: plan, task: task, irm: irm, robot: robot}}, config: {ROOT}/configs/tcpp/smooth.yaml}}
  regions: {{uses: regions, inputs: {{smooth: smooth, task: task, irm: irm, robot: robot}}, config: {ROOT}/configs/tcpp/regions.yaml}}
"""
    sims = (_sim("sim-clean", "      - {log: {mcap: false}}\n")
            + _sim("sim-faults", f"      - {{include: {work}/faults.yaml, at: faults}}\n      - {{log: {{robot: false}}}}\n")
            + _sim("sim-norecover", f"      - {{include: {work}/faults.yaml, at: faults}}\n"
                                    "      - {layers: [0], faults: {recovery: {enabled: false}}, log: {mcap: false}}\n"))
    tail = """  eval-faults: {uses: evaluate, inputs: {task: task, simulate: sim-faults, regions: regions, smooth: smooth}}
  eval-norecover: {uses: evaluate, inputs: {task: task, simulate: sim-norecover, regions: regions, smooth: smooth}}
  report:
    uses: report
    inputs: {evaluations: [eval-faults, eval-norecover], simulations: [sim-faults, sim-norecover], task: [task]}
"""
    path = work / "pipeline.yaml"
    path.write_text(up + sims + tail)
    return path


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory):
    work = tmp_path_factory.mktemp("faults")
    env = {k: v for k, v in os.environ.items() if not k.startswith("ARMSTONE_")}
    r = subprocess.run([sys.executable, "-m", "armstone", "pipeline", "run", str(_pipeline(work)), "--workers", "2"],
                       cwd=work, env=env, text=True, capture_output=True, timeout=1200)
    assert r.returncode == 0, r.stdout[-4000:] + r.stderr[-4000:]
    (folder,) = list((work / "runs" / "faults-mini").iterdir())
    status = json.loads((folder / "status.json").read_text())
    keys = {d["stage"]: d["key"] for d in status["decisions"]}
    return work, json.loads((folder / "metrics.json").read_text()), keys


def test_every_fault_is_detected_and_the_layer_completes_with_recovery(run):
    _, m, _ = run
    sim, ev = m["sim-faults"], m["eval-faults"]
    assert sim["layer0.faults"] == 5 and sim["layer0.fault_stops"] == 5 and sim["layer0.recoveries"] == 5
    assert ev["layer0.complete"] == 1.0 and ev["layer0.s_covered_share"] >= 0.99
    assert sim["layer0.extruding_outside_region_share"] == 0.0
    assert 0.0 <= sim["layer0.detected_after_s"] < 0.5 and sim["layer0.seam_s_m"] > 0.0
    for i in range(5):
        assert sim[f"layer0.fault{i}.detected"] == 1.0 and sim[f"layer0.fault{i}.resumed"] == 1.0
        assert 0.0 <= sim[f"layer0.fault{i}.detected_after_s"] < 1.0
    assert sim["layer0.replan_time_max_s"] < 2.0  # wall-clock, but the bound with room on 2 cores
    assert m["report"]["fault_layers"] == 2 and m["report"]["fault_layers_complete"] == 1


def test_without_recovery_the_same_faults_leave_the_layer_incomplete(run):
    _, m, _ = run
    sim, ev = m["sim-norecover"], m["eval-norecover"]
    assert sim["layer0.fault_stops"] == 1 and sim["layer0.recoveries"] == 0 and sim["layer0.stopped"] == 1.0
    assert ev["layer0.complete"] == 0.0 and ev["layer0.s_covered_share"] < 0.99


def _files(work: Path, key: str, layer: int) -> dict[str, str]:
    d = work / ".armstone" / "artifacts" / key / f"layer{layer}"
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(d.iterdir())
            if p.name in ("trace.npz", "bead.npz", "commands.csv")}


def test_a_fault_in_layer_0_leaves_layer_1_as_without_faults(run):
    work, _, keys = run
    clean, faulted = _files(work, keys["sim-clean"], 1), _files(work, keys["sim-faults"], 1)
    assert len(clean) == 3 and clean == faulted
    assert _files(work, keys["sim-clean"], 0)["trace.npz"] != _files(work, keys["sim-faults"], 0)["trace.npz"]
    # and it was not simulated again: sim-faults found layer 1's closed loop in the memo sim-clean filled
    # (they differ in layer 0's faults and in the log, neither of which layer 1's loop is handed)
    memo = {name: {u["unit"]: u["reused"] for u in json.loads(
        (work / ".armstone" / "artifacts" / keys[name] / "manifest.json").read_text())["memo"]}
        for name in ("sim-clean", "sim-faults")}
    assert memo == {"sim-clean": {"layer0": False, "layer1": False}, "sim-faults": {"layer0": False, "layer1": True}}


def test_the_log_and_the_report_show_the_faults(run):
    work, _, keys = run
    from armstone.sim.trace import SimTrace

    tr = SimTrace.load_layer(work / ".armstone" / "artifacts" / keys["sim-faults"], 0)
    assert [f["kind"] for f in tr.meta["faults"]] == ["estop", "loc_dropout", "loc_jump", "mpc_failure", "wheel_slip"]
    assert [r["kind"] for r in tr.meta["recoveries"]] == [f["kind"] for f in tr.meta["faults"]]
    dt = tr.meta["dt_s"]
    for r in tr.meta["recoveries"]:
        # the blend starts where the robot is: no jump in either reference
        k = int(np.argmin(np.abs(tr.t_s - r["t_blend_s"])))
        assert np.linalg.norm(tr.ee_ref[k, :3] - tr.ee_true[k, :3]) < 1e-4
        assert np.abs(tr.base_ref[k] - tr.base_est[k]).max() < 1e-4
        end = int(np.searchsorted(tr.t_s, r["t_resume_s"] + 1.0))
        steps = np.linalg.norm(np.diff(tr.ee_ref[k:end, :3], axis=0), axis=1)
        assert steps.max() < 0.03 * dt * 1.5  # the blend and the resumed print: never faster than the print speed
        held = (tr.t_s >= r["t_detect_s"]) & (tr.t_s < r["t_blend_s"] - 1e-9)
        assert np.array_equal(tr.ee_ref[held], tr.ee_true[held])  # holding: nothing tracked
        assert not tr.extruding[(tr.t_s >= r["t_detect_s"]) & (tr.t_s < r["t_resume_s"] - 1e-9)].any()
    html = (work / ".armstone" / "artifacts" / keys["report"] / "report.html").read_text()
    assert "Faults mid-print" in html and "wheel_slip at 33 s" in html
    from mcap.reader import make_reader

    with (work / ".armstone" / "artifacts" / keys["sim-faults"] / "layer0" / "log.mcap").open("rb") as f:
        logs = [m.data for _, _, m in make_reader(f).iter_messages(topics=["/log"])]
    for i, kind in enumerate(["estop", "loc_dropout", "loc_jump", "mpc_failure", "wheel_slip"]):
        assert any(f"fault {i}: {kind}".encode() in d for d in logs)
    assert sum(b"stopped extruding" in d for d in logs) == 5 and sum(b"resumed at s" in d for d in logs) == 5
