"""The evaluate and report stages through the real store, on a real task and recorded traces.

The simulation upstream is a stand-in stage that writes real ``SimTrace``/``DepositedBead`` files
of a known error (a lag, a rigid offset, white noise), so what evaluate must measure is known;
the real simulator is exercised by its own tests and by the pipelines.
"""

from __future__ import annotations

import json
import re

import numpy as np
import pytest
from pydantic import Field
from stage_runner import run_stage

from armstone.errors import InputError
from armstone.pipeline.stage import InputSpec, StageConfig, StageDef
from armstone.stages.evaluate import STAGE as EVALUATE
from armstone.stages.report import STAGE as REPORT

RATE_HZ = 20.0


class SliceStub(StageConfig):
    layers: int = 3


def _slice(ctx):
    from armstone.task import outline, parametric_task
    from armstone.task.parametric import PAPER_PATTERN, PAPER_PROCESS

    task = parametric_task("mini-bowtie", outline.bowtie((0.8, 0.4), 0.06), PAPER_PATTERN, ctx.config.layers,
                           PAPER_PROCESS)
    task.save(ctx.out.path("task.npz"))
    return {"layers": float(task.n_layers)}


class MpcStub(StageConfig):
    base_mode: str = "hybrid"


class LocStub(StageConfig):
    kind: str = "external"


class SimStub(StageConfig):
    seed: int = 0
    layers: list[int] = Field(default_factory=lambda: [0, 1])
    lag_s: float = 0.2
    offset_m: list[float] = Field(default_factory=lambda: [0.003, -0.002, -0.002])
    noise_m: float = 0.0003
    region_m: float | None = 0.05
    path_shift_m: float = 0.0
    mpc: MpcStub = Field(default_factory=MpcStub)
    localisation: LocStub = Field(default_factory=LocStub)
    extruder: dict = Field(default_factory=dict)  # read by the report's run labels only (issue 17)


def _simulate(ctx):
    """Recorded layers of a known error, in the simulator's own file formats."""
    from armstone.sim.bead import DepositedBead
    from armstone.sim.trace import SimTrace
    from armstone.task.print_task import PrintTask

    cfg = ctx.config
    task = PrintTask.load(ctx.input("task").path("task.npz"))
    for L in cfg.layers:
        rng = np.random.default_rng([cfg.seed, L])
        lay = task.layers[L]
        t = np.arange(0.0, lay.t_s[-1], 1.0 / RATE_HZ)
        s = np.interp(t, lay.t_s, lay.s_m)
        at = lambda ss: np.column_stack([np.interp(ss, lay.s_m, lay.xyz_m[:, k]) for k in range(3)])  # noqa: E731
        ref = at(s) + [cfg.path_shift_m, 0.0, 0.0]
        true = at(np.interp(np.clip(t - cfg.lag_s, 0, None), lay.t_s, lay.s_m)) + cfg.offset_m
        true += rng.normal(0.0, cfg.noise_m, true.shape)
        q = np.tile([0.0, 1.0, 0.0, 0.0], (len(t), 1))
        k = int(10 * RATE_HZ)
        smooth = np.column_stack([np.convolve(np.pad(ref[:, j], k, mode="edge"), np.ones(2 * k + 1) / (2 * k + 1),
                                              mode="valid") for j in range(2)])
        heading = np.unwrap(np.arctan2(*np.gradient(smooth, axis=0)[:, ::-1].T))
        base_ref = np.column_stack([smooth, heading])
        base_true = base_ref + rng.normal(0.0, 0.01, base_ref.shape)
        n = len(t)
        # the region: cfg.region_m below the reference, twice that above it (an asymmetric region)
        lo = np.full((n, 3), np.inf) if cfg.region_m is None else np.tile([cfg.region_m, cfg.region_m, 0.2], (n, 1))
        hi = 2.0 * lo
        update = (np.arange(n) % 3) == 0
        trace = SimTrace(
            layer=L, t_s=t, s_m=s, base_true=base_true, base_est=base_true + 0.001, base_ref=base_ref,
            region_r_minus=lo, region_r_plus=hi, base_vel_true=np.zeros((n, 3)), q=np.zeros((n, 6)),
            u_cmd=np.zeros((n, 9)),
            ee_ref=np.column_stack([ref, q]), ee_true=np.column_stack([true, q]), extruding=np.ones(n, bool),
            barrier=np.zeros((n, 0)), barrier_names=[], mpc_update=update,
            solve_time_s=np.where(update, rng.uniform(0.004, 0.012, n), np.nan), iterations=update.astype(int),
            meta={"mode": cfg.mpc.base_mode, "localisation": cfg.localisation.kind, "status": "complete",
                  "error_sources": ["jitter", "sag"], "region_frame": "world", "dt_s": 0.01,
                  "delay_compensation": "predict",
                  "delay_ticks": {"arm_measurement": 1, "base_measurement": 1, "compute": 3, "arm_actuation": 1,
                                  "base_actuation": 2}},
        )
        trace.save(ctx.out.path(f"layer{L}/trace.npz"), ctx.out.path(f"layer{L}/timings.npz"))
        DepositedBead.from_trace(trace).save(ctx.out.path(f"layer{L}/bead.npz"))
    return {"layers": float(len(cfg.layers))}


class RegionsStub(StageConfig):
    r_m: float = 0.03
    plus_factor: float = 1.0


def _regions(ctx):
    from armstone.plan.regions import FeasibleRegions
    from armstone.task.print_task import PrintTask

    task = PrintTask.load(ctx.input("task").path("task.npz"))
    for lay in task.layers:
        t = np.linspace(0.0, lay.t_s[-1], 50)
        r = np.tile([ctx.config.r_m, ctx.config.r_m, 0.2], (50, 1))
        hi = r * ctx.config.plus_factor  # r_plus; r_minus = r
        FeasibleRegions(lay.index, np.linspace(0, lay.length_m, 50), r, hi, r, np.ones(50, bool), t, r, r, hi,
                        "asymmetric" if ctx.config.plus_factor != 1.0 else "symmetric",
                        (0.03, 0.03), (0.3, 0.3)).save(ctx.out.path(f"layer{lay.index}/regions.npz"))
    return {}


class SmoothStub(StageConfig):
    shift_m: float = 1.0


def _smooth(ctx):
    """Planned base paths far from where the stand-in base drives: a known path deviation."""
    from armstone.plan.reference import BaseReference
    from armstone.task.print_task import PrintTask

    task = PrintTask.load(ctx.input("task").path("task.npz"))
    for lay in task.layers:
        t = np.linspace(0.0, lay.t_s[-1], 20)
        x = np.linspace(-50.0, 50.0, 20)
        nodes = np.column_stack([x, np.full(20, ctx.config.shift_m + 10.0), np.zeros(20), t])
        BaseReference(lay.index, t, nodes[:, :3], t, 1.0, nodes, nodes).save(ctx.out.path(f"layer{lay.index}/reference.npz"))
    return {}


SLICE = StageDef("slice", "1", SliceStub, _slice)
SMOOTH = StageDef("smooth", "1", SmoothStub, _smooth, inputs={"task": InputSpec("slice")})
SIMULATE = StageDef("simulate", "1", SimStub, _simulate, inputs={"task": InputSpec("slice")})
REGIONS = StageDef("regions", "1", RegionsStub, _regions, inputs={"task": InputSpec("slice")})


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    return tmp_path_factory.mktemp("store")


@pytest.fixture(scope="module")
def task(store):
    return run_stage(SLICE, {}, {}, store)


def _sim(store, task, **cfg):
    return run_stage(SIMULATE, cfg, {"task": task}, store)


def _eval(store, task, sim, **extra):
    return run_stage(EVALUATE, {}, {"task": task, "simulate": sim, **extra}, store)


def test_evaluate_measures_a_known_error_and_names_every_metric(store, task):
    sim = _sim(store, task)
    ev = _eval(store, task, sim)
    m = ev.metrics
    for L in (0, 1):
        assert m[f"layer{L}.icp_shift_x_mm"] == pytest.approx(-3.0, abs=0.1)  # the alignment undoes the offset
        assert m[f"layer{L}.icp_shift_z_mm"] == pytest.approx(2.0, abs=0.1)
        # after ICP only the noise across the path is left: sigma sqrt(pi/2)
        assert m[f"layer{L}.icp_mm"] == pytest.approx(0.3 * np.sqrt(np.pi / 2), rel=0.25)
        assert m[f"layer{L}.ee_mean_mm"] > 5.0  # the 0.2 s lag is 6 mm at 3 cm/s
        assert m[f"layer{L}.ee_along_mean_mm"] < -4.0
        assert m[f"layer{L}.s_covered_share"] == pytest.approx(1.0, abs=0.01)
    assert "layer1.misalign_mean_mm" in m and "layer0.misalign_mean_mm" not in m
    doc = ev.load_json("evaluation.json")
    assert doc["labels"] == {"mode": "hybrid", "localisation": "external", "error_sources": ["jitter", "sag"],
                             "region_frame": "world", "delay": "arm 50 ms, base 60 ms, predict"}
    assert doc["simulate"]["key"] == sim.key and doc["task"]["key"] == task.key
    for L in (0, 1):
        for f in ("icp.npz", "paired.npz", "spacing.npz", "series.npz"):
            assert ev.exists(f"layer{L}/{f}")
    T = np.asarray(doc["layers"]["0"]["ref2exec"])
    assert T.shape == (4, 4) and np.allclose(T[3], [0, 0, 0, 1])


def test_a_run_without_regions_is_measured_against_the_planned_ones(store, task):
    sim = _sim(store, task, region_m=None, mpc={"base_mode": "quadratic"})
    bare = _eval(store, task, sim)
    assert "layer0.region_outside_share" not in bare.metrics  # undefined, so not reported
    regions = run_stage(REGIONS, {"r_m": 0.005}, {"task": task}, store)
    ev = _eval(store, task, sim, regions=regions)
    share = ev.metrics["layer0.region_outside_share"]
    assert 0.0 < share <= 1.0  # 1 cm base noise against a 5 mm region
    assert ev.load_json("evaluation.json")["layers"]["0"]["status"]["regions_from"] == "regions input"
    # the planned regions' bounds are used side by side: more room above the reference, fewer outside
    wide = run_stage(REGIONS, {"r_m": 0.005, "plus_factor": 4.0}, {"task": task}, store)
    ev_wide = _eval(store, task, sim, regions=wide)
    assert ev_wide.metrics["layer0.region_outside_share"] < share
    series = ev_wide.load_npz("layer0/series.npz")
    np.testing.assert_allclose(series["region_r_plus"], 4.0 * series["region_r_minus"])


def test_the_simulation_s_asymmetric_bounds_are_what_the_base_is_measured_against(store, task):
    # base noise 1 cm (std) in x and y against 2 cm below and 4 cm above the reference: outside is
    # where either axis falls below -2 cm or above +4 cm
    ev = _eval(store, task, _sim(store, task, region_m=0.02))
    from scipy.stats import norm

    p_in = norm.cdf(4.0) - norm.cdf(-2.0)
    assert ev.metrics["layer0.region_outside_share"] == pytest.approx(1.0 - p_in ** 2, abs=0.01)


def test_the_spatial_base_deviation_is_taken_from_the_planned_path(store, task):
    sim = _sim(store, task)
    plain = _eval(store, task, sim)
    assert plain.metrics["layer0.base_path_dev_mean_m"] < 0.02  # against its own reference samples
    smooth = run_stage(SMOOTH, {}, {"task": task}, store)
    ev = _eval(store, task, sim, smooth=smooth)
    # the stand-in planned path is the line y = 11 m; the mini bowtie lies within |y| < 0.5 m
    assert 10.4 < ev.metrics["layer0.base_path_dev_mean_m"] < 11.6


def test_a_simulation_of_another_task_is_refused(store, task):
    sim = _sim(store, task, path_shift_m=0.05)
    with pytest.raises(InputError, match="from the task's path"):
        _eval(store, task, sim)


def test_evaluating_a_layer_that_was_not_simulated_is_refused(store, task):
    sim = _sim(store, task)
    with pytest.raises(InputError, match=r"layers \[2\]"):
        run_stage(EVALUATE, {"layers": [2]}, {"task": task, "simulate": sim}, store)


@pytest.fixture(scope="module")
def compare(store, task):
    """bowtie-compare's shape: layers 1-2 in quadratic and hybrid, layer 3 hybrid from another run."""
    q = _sim(store, task, mpc={"base_mode": "quadratic"}, lag_s=0.3, region_m=None)
    h12 = _sim(store, task, mpc={"base_mode": "hybrid"}, lag_s=0.15)
    h3 = _sim(store, task, mpc={"base_mode": "hybrid"}, lag_s=0.15, layers=[2])
    regions = run_stage(REGIONS, {}, {"task": task}, store)
    sims = [q, h12, h3]
    evals = [_eval(store, task, s, regions=regions) for s in sims]
    rep = run_stage(REPORT, {"dpi": 50}, {"evaluations": evals, "simulations": sims, "task": [task],
                                         "regions": [regions]}, store)
    return rep, evals, sims, regions


def test_the_report_joins_runs_by_label_and_shows_every_figure(compare):
    rep, evals, sims, _ = compare
    doc = rep.load_json("report.json")
    runs = {r["label"]: r for r in doc["runs"]}
    assert set(runs) == {"quadratic / external", "hybrid / external"}
    assert runs["hybrid / external"]["layers"] == [0, 1, 2]
    assert sorted(runs["hybrid / external"]["evaluations"]) == sorted([evals[1].key, evals[2].key])
    html = rep.read_text("report.html")
    srcs = re.findall(r'<img src="([^"]+)"', html)
    assert srcs and all(rep.exists(s) for s in srcs)
    assert set(srcs) == set(doc["figures"])
    for a in [*evals, *sims]:
        assert a.key in html
    assert "6.75" in html  # the paper's L1 hybrid mean beside ours
    assert "delay (sensing to acting)" in html and "arm 50 ms, base 60 ms, predict" in html
    hybrid_l1 = next(r for r in doc["table1"] if r["run"] == "hybrid / external" and r["layer"] == 1)
    assert hybrid_l1["mean_mm"] == pytest.approx(evals[1].metrics["layer0.ee_mean_mm"])
    assert hybrid_l1["paper_mean_mm"] == 6.75
    finding = {f["id"]: f for f in doc["findings"]}
    # the stand-in hybrid lags less than the quadratic one on every layer, but one seed gives no
    # spread over seeds: the difference is stated, the verdict waits for more seeds
    hyb = finding["hybrid_not_worse"]
    assert hyb["status"] == "inconclusive" and "one seed" in hyb["detail"]
    assert hyb["numbers"]["n_seeds"] == 1 and hyb["numbers"]["mean"] < 0
    assert finding["slam_bounded"]["status"] == "not tested"
    assert rep.metrics["runs"] == 2.0


def test_the_report_is_byte_identical_when_rerun(compare, task, tmp_path):
    rep, evals, sims, regions = compare
    inputs = {"evaluations": evals, "simulations": sims, "task": [task], "regions": [regions]}
    again = run_stage(REPORT, {"dpi": 50}, inputs, tmp_path)  # a fresh store: computed anew
    assert again.key == rep.key
    assert again.path("report.html") != rep.path("report.html")
    assert again.read_text("report.html") == rep.read_text("report.html")
    for name in json.loads(rep.read_text("report.json"))["figures"]:
        assert again.path(name).read_bytes() == rep.path(name).read_bytes(), name


def test_a_localisation_comparison_is_coloured_and_bounded_as_fig9(store, task):
    sims = [_sim(store, task, localisation={"kind": k}, layers=[0], noise_m=n)
            for k, n in (("external", 0.0003), ("odometry", 0.002), ("slam", 0.004))]
    evals = [_eval(store, task, s) for s in sims]
    rep = run_stage(REPORT, {"dpi": 50}, {"evaluations": evals}, store)
    html = rep.read_text("report.html")
    assert "0.1 m SLAM bound" in html
    assert [r["localisation"] for r in rep.load_json("report.json")["runs"]] == ["external", "odometry", "slam"]
    slam = {f["id"]: f for f in rep.load_json("report.json")["findings"]}["slam_bounded"]
    assert slam["status"] == "inconclusive" and slam["numbers"]["n_seeds"] == 1  # one seed: no interval
    assert slam["numbers"]["mean"] < slam["numbers"]["bound_mm"]


def test_the_report_tells_the_extruder_flow_variants_apart(store, task):
    """Two simulations alike but for the extruder's flow (extrusion-compare's shape) are two runs, each
    named by its flow, not one run joined by mode and localisation."""
    sims = [_sim(store, task, layers=[0], extruder=e) for e in ({}, {"flow": "fixed"})]
    evals = [_eval(store, task, s) for s in sims]
    rep = run_stage(REPORT, {"dpi": 50}, {"evaluations": evals, "simulations": sims}, store)
    runs = {r["label"]: r for r in rep.load_json("report.json")["runs"]}
    assert set(runs) == {"hybrid / external, flow coupled_plan", "hybrid / external, flow fixed"}
    assert runs["hybrid / external, flow fixed"]["simulations"] == [sims[1].key]


def test_layers_evaluated_at_once_give_the_serial_files(store, task, tmp_path):
    from armstone.pipeline.artifact import is_timing_file
    from armstone.pipeline.store import Store

    sim = _sim(store, task)
    inputs = {"task": task, "simulate": sim}
    serial = run_stage(EVALUATE, {}, inputs, tmp_path / "a", store=Store(tmp_path / "serial"))
    parallel = run_stage(EVALUATE, {"parallel_from_layers": 1}, inputs, tmp_path / "b",
                         store=Store(tmp_path / "parallel"), workers=2)
    data = [f for f in serial.files() if not is_timing_file(f)]
    assert parallel.files() == serial.files() and "layer1/paired.npz" in data
    for name in data:
        assert serial.path(name).read_bytes() == parallel.path(name).read_bytes(), name
    assert parallel.metrics == serial.metrics
