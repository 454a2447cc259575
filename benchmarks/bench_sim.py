"""Closed-loop simulation figures: speed (real-time factor and each part's share), the controller's
own error with every error source off, the base-region share, and the jitter calibration.

Run by hand (not a test); the machine is shared, so figures are medians of what it gave::

    .venv/bin/python benchmarks/bench_sim.py timing --duration 120 --mode hybrid --errors default
    .venv/bin/python benchmarks/bench_sim.py accuracy --duration 300          # every mode, ideal plant
    .venv/bin/python benchmarks/bench_sim.py jitter                           # base still, straight lines
    .venv/bin/python benchmarks/bench_sim.py timing --full                    # a whole 28.9-min layer

The bowtie's first layer comes from ``armstone.task.parametric.bowtie_task``. Its base reference is
*not* planned here (TCPP needs the IRM): the base follows the band's anchor frame
(``armstone.plan.track.LayerTrack``) at a fixed offset, 0.9 m behind the nozzle and square to the
band on its outer side, with constant feasible regions (0.09 m, 0.09 m, 0.15 rad). That is enough
to load the controller and the plant exactly as a planned reference does.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
ROBOT_JSON = ROOT / "tests" / "data" / "armstone_robot" / "robot.json"


def bowtie_reference(duration_s: float | None, offset_m: float = 0.9):
    """Layer 0 of the bowtie (cut to ``duration_s``) as a LayerReference with an offset base path."""
    from armstone.plan.track import LayerTrack
    from armstone.sim.session import LayerReference
    from armstone.task.parametric import bowtie_task

    layer = bowtie_task(1).layers[0]
    n = len(layer.t_s) if duration_s is None else min(int(np.searchsorted(layer.t_s, duration_s)) + 1, len(layer.t_s))
    track = LayerTrack(layer.xyz_m, layer.s_m, 0.005, 0.25)
    t_b = np.arange(0.0, layer.t_s[n - 1] + 1e-9, 0.1)
    s_b = np.interp(t_b, layer.t_s, layer.s_m)
    c, _ = track.anchor(s_b)
    area = 0.5 * np.sum(c[:-1, 0] * c[1:, 1] - c[1:, 0] * c[:-1, 1])
    psi = np.pi / 2 if area > 0 else -np.pi / 2  # the base on the outer side of the loop
    chart = np.column_stack([s_b, np.full_like(s_b, offset_m), np.zeros_like(s_b), np.full_like(s_b, psi)])
    base = track.world_from_chart(chart)[:, :3]
    base[:, 2] = np.unwrap(base[:, 2])
    r = np.tile([0.09, 0.09, 0.15], (len(t_b), 1))
    return LayerReference(0, layer.t_s[:n], layer.s_m[:n], layer.xyz_m[:n], layer.quat_wxyz[:n],
                          layer.extruding[:n], t_b, base, t_b, r, r)


def _config(errors: str, mode: str, localisation: str = "external"):
    """The stage's config with the chosen error preset and MPC mode (configs/sim/*.yaml)."""
    import yaml

    from armstone.stages.simulate import SimulateConfig

    cfg = yaml.safe_load((ROOT / "configs/sim/default.yaml").read_text())
    if errors == "ideal":
        _merge(cfg, yaml.safe_load((ROOT / "configs/sim/ideal.yaml").read_text()))
    cfg.setdefault("localisation", {})["kind"] = localisation
    cfg["mpc"] = {"mode": mode}
    return SimulateConfig.model_validate(cfg)


def _merge(a: dict, b: dict) -> dict:
    """Merge ``b`` into ``a`` key by key (later wins), as the pipeline merges config files."""
    for k, v in b.items():
        a[k] = _merge(a[k], v) if isinstance(v, dict) and isinstance(a.get(k), dict) else v
    return a


class _Timed:
    """Wrap an object's method and add up its wall time."""

    def __init__(self, obj, name: str) -> None:
        self.total = 0.0
        self.calls = 0
        fn = getattr(obj, name)

        def timed(*a, **k):
            t0 = time.perf_counter()
            try:
                return fn(*a, **k)
            finally:
                self.total += time.perf_counter() - t0
                self.calls += 1

        setattr(obj, name, timed)


def run_once(cfg, ref, *, shares: bool = True, write_files: Path | None = None):
    """One closed-loop layer as the stage runs it; returns (trace, metrics dict)."""
    from armstone.pipeline.settings_model import settings_from
    from armstone.robot.model import RobotModel
    from armstone.sim.build import build_plant, layer_streams
    from armstone.sim.plant_settings import ArmSag, BreakawayFriction, DriveParams, JitterParams, ServoParams, WheelSlip
    from armstone.sim.layer_log import LogRates
    from armstone.sim.localisation import build_localisation
    from armstone.sim.mpc_adapter import mpc_controller_for_layer
    from armstone.sim.session import simulate_print_layer, write_layer_files
    from armstone.stages.simulate import delay_settings, localisation_settings

    model = RobotModel.load(ROBOT_JSON)
    e = cfg.errors
    rd, rj, rl = layer_streams(cfg.seed, 0)
    lag = e.drive_lag.response_time_s if e.drive_lag.enabled else 0.0
    plant = build_plant(model, DriveParams(cfg.drive.rate_hz, cfg.drive.wheel_radius_m, cfg.drive.half_length_m,
                                           cfg.drive.half_width_m, lag),
                        settings_from(ServoParams, cfg.servo), settings_from(BreakawayFriction, e.friction),
                        settings_from(WheelSlip, e.slip), settings_from(ArmSag, e.sag),
                        settings_from(JitterParams, e.jitter), rd, rj)
    loc = build_localisation(localisation_settings(cfg.localisation), rl)
    settings = cfg.mpc.to_settings()
    latency = delay_settings(cfg.delay).latency(cfg.localisation.kind, plant.dt)
    measured = cfg.delay.compute == "measured"
    ctl = mpc_controller_for_layer(model, settings, ref, settings.region_frame, latency=latency,
                                   base_rate_hz=cfg.drive.rate_hz, compute_from_solve_time=measured)
    timers = {}
    if shares:
        timers["plant_step"] = _Timed(plant, "step")
        timers["localisation"] = _Timed(loc, "update")
        timers["mpc_update"] = _Timed(ctl, "update")
        policy_timer = {"t": 0.0}
        inner = ctl.update

        def update_and_time_policy(t, x):
            pol = inner(t, x)
            ev = pol.evaluate

            def timed_eval(tt, xx):
                t0 = time.perf_counter()
                try:
                    return ev(tt, xx)
                finally:
                    policy_timer["t"] += time.perf_counter() - t0

            pol.evaluate = timed_eval
            return pol

        ctl.update = update_and_time_policy
    t0 = time.perf_counter()
    try:
        trace = simulate_print_layer(ref, model, plant, loc, ctl, mpc_rate_hz=cfg.mpc_rate_hz,
                                     max_ee_error_m=cfg.max_ee_error_m, q_start=cfg.q_start,
                                     meta={"mode": settings.mode}, latency=latency,
                                     compute_from_solve_time=measured)
    finally:
        plant.close()
    # The loop's own wall time (run_layer measures it); the rest is set-up: placo's IK for the start
    # configuration, building the MPC. It is paid once a layer.
    wall = float(trace.meta["wall_time_s"])
    cpu = float(trace.meta["cpu_time_s"])  # the loop thread's CPU time: what a loaded machine changes little
    out = {"simulated_s": trace.duration_s, "wall_s": wall, "setup_s": time.perf_counter() - t0 - wall,
           "realtime_factor": trace.duration_s / wall, "cpu_s": cpu, "realtime_factor_cpu": trace.duration_s / cpu}
    if shares:
        n = len(trace)
        for k, tm in timers.items():
            out[f"{k}_s"] = tm.total
        out["policy_evaluate_s"] = policy_timer["t"]
        out["loop_rest_s"] = wall - sum(out[f"{k}_s"] for k in timers) - out["policy_evaluate_s"]
        out["per_tick_plant_us"] = 1e6 * out["plant_step_s"] / n
        out["per_tick_policy_us"] = 1e6 * out["policy_evaluate_s"] / n
        out["per_tick_loop_rest_us"] = 1e6 * out["loop_rest_s"] / n
    if write_files is not None:
        rates = LogRates(cfg.log.transform_rate_hz, cfg.log.plot_rate_hz, cfg.log.scene_rate_hz,
                         cfg.log.scene_point_spacing_m, cfg.log.compression, cfg.log.state_rate_hz)
        out.update(write_layer_files(trace, ref, trace_path=write_files / "trace.npz", bead_path=write_files / "bead.npz",
                                     log_path=write_files / "log.mcap", commands_path=write_files / "commands.csv",
                                     rates=rates, earlier=[], base_size_m=model.base_size_m, bead_width_m=0.006))
        out["mcap_mb"] = (write_files / "log.mcap").stat().st_size / 1e6
    st = trace.solve_time_s[trace.mpc_update]
    # The loop's own share, measured without any wrapper: wall time less the MPC's solves.
    out["non_mpc_per_tick_us"] = 1e6 * (wall - float(np.sum(st))) / len(trace)
    out["mpc_solves_s"] = float(np.sum(st))
    e_mm = trace.ee_error_m() * 1e3
    margin = np.minimum(trace.q - model.q_lower, model.q_upper - trace.q).min()
    loc = np.linalg.norm(trace.localisation_error()[:, :2], axis=1) * 1e3
    out.update(localisation_error_mean_mm=float(loc.mean()), localisation_error_max_mm=float(loc.max()))
    out.update(solve_median_ms=float(np.median(st) * 1e3), solve_p99_ms=float(np.percentile(st, 99) * 1e3),
               ee_mean_mm=float(e_mm.mean()), ee_std_mm=float(e_mm.std()), ee_max_mm=float(e_mm.max()),
               outside_region_share=float(trace.outside_region().mean()), q_limit_margin_min_rad=float(margin),
               joint_limit_hits=float(trace.meta.get("joint_limit_hits", 0)))
    return trace, out


def _print(title: str, m: dict) -> None:
    print(f"== {title}")
    for k, v in m.items():
        print(f"  {k:28s} {v:12.4f}" if isinstance(v, float) else f"  {k:28s} {v}")
    sys.stdout.flush()


def cmd_timing(args) -> None:
    import tempfile

    ref = bowtie_reference(None if args.full else args.duration)
    runs = []
    for i in range(args.repeat):
        with tempfile.TemporaryDirectory() as d:
            _, m = run_once(_config(args.errors, args.mode, args.localisation), ref, shares=not args.no_shares,
                            write_files=Path(d))
        runs.append(m)
        _print(f"timing run {i + 1}/{args.repeat}: {args.mode}, errors {args.errors}, localisation {args.localisation}", m)
    if args.repeat > 1:
        med = {k: float(np.median([r[k] for r in runs])) for k in runs[0] if isinstance(runs[0][k], float)}
        _print("median over runs", med)
    m = runs[-1] if args.repeat == 1 else med
    layer_s = 1731.0
    per_sim_s = m["wall_s"] / m["simulated_s"]
    files_per_sim_s = sum(m.get(k, 0.0) for k in ("write_trace_s", "write_bead_s", "write_mcap_s", "write_csv_s")) / m["simulated_s"]
    print(f"extrapolated to the full 1731 s bowtie layer: loop {per_sim_s * layer_s:.1f} s, files "
          f"{files_per_sim_s * layer_s:.1f} s, total {(per_sim_s + files_per_sim_s) * layer_s:.1f} s (target < 84 s); "
          f"of it the MPC's solves {m['mpc_solves_s'] / m['simulated_s'] * layer_s:.1f} s, the rest (plant, "
          f"localisation, policy, recording) {(m['wall_s'] - m['mpc_solves_s']) / m['simulated_s'] * layer_s:.1f} s")


def cmd_accuracy(args) -> None:
    ref = bowtie_reference(args.duration)
    for mode in args.modes:
        _, m = run_once(_config("ideal", mode), ref, shares=False)
        _print(f"ideal plant, {mode}, first {args.duration:.0f} s of bowtie layer 0", m)


def cmd_jitter(args) -> None:
    """Straight lines along the nozzle frame's x, y, z at print speed with the base held still."""
    from armstone.sim.session import LayerReference
    from armstone.task.layer import NOZZLE_DOWN_WXYZ

    start = np.array([0.9, 0.0, 0.05])
    legs = [np.array(d) for d in ((0.1, 0, 0), (0, 0.1, 0), (0, 0, 0.08))]
    pts = [start]
    for d in legs:
        pts.append(pts[-1] + d)
        pts.append(pts[-1] - d)
    pts = np.array(pts)
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    s_nodes = np.concatenate([[0.0], np.cumsum(seg)])
    s = np.arange(0.0, s_nodes[-1], 0.0025)
    xyz = np.column_stack([np.interp(s, s_nodes, pts[:, k]) for k in range(3)])
    t = s / 0.03
    base_t = np.array([0.0, t[-1]])
    ref = LayerReference(0, t, s, xyz, np.tile(NOZZLE_DOWN_WXYZ, (len(t), 1)), np.ones(len(t), bool),
                         base_t, np.zeros((2, 3)), base_t, np.tile([0.01, 0.01, 0.01], (2, 1)),
                         np.tile([0.01, 0.01, 0.01], (2, 1)))
    # Judge the straight stretches: leave out a second either side of each turnaround, where the
    # controller's own lag (not the jitter) dominates.
    t_turn = s_nodes[1:-1] / 0.03
    results, traces = {}, {}
    for jitter in (False, True):
        cfg = _config("ideal", "quadratic")
        if args.delay == "default":  # the paper measured the jitter on the robot, with its delays
            from armstone.stages.simulate import DelayConfig

            cfg.delay = DelayConfig()
        cfg.errors.jitter.enabled = jitter
        cfg.errors.jitter.amplitude_rad = list(np.asarray(cfg.errors.jitter.amplitude_rad) * args.scale)
        trace, m = run_once(cfg, ref, shares=False)
        keep = (np.abs(trace.t_s[:, None] - t_turn[None, :]) > 1.0).all(axis=1) & (trace.t_s > 1.0)
        e = trace.ee_error_m()[keep] * 1e3
        m.update(straight_mean_mm=float(e.mean()), straight_max_mm=float(e.max()),
                 straight_vertical_share=float(np.mean(np.abs(trace.ee_true[keep, 2] - trace.ee_ref[keep, 2]) * 1e3) / e.mean()))
        results[jitter], traces[jitter] = m, (trace, keep)
        move = np.linalg.norm(trace.base_true - trace.base_true[0], axis=1).max()
        _print(f"jitter {'on' if jitter else 'off'} (amplitude x{args.scale}); base moved at most {move * 1e3:.2f} mm", m)
    (t_on, keep), (t_off, _) = traces[True], traces[False]
    d = np.linalg.norm(t_on.ee_true[keep, :3] - t_off.ee_true[keep, :3], axis=1) * 1e3
    print(f"paper Sec. V (base still, straight lines): mean 0.6 mm, max 1.9 mm. Measured on the straight stretches: "
          f"with jitter mean {results[True]['straight_mean_mm']:.2f} mm, max {results[True]['straight_max_mm']:.2f} mm; "
          f"controller alone {results[False]['straight_mean_mm']:.2f} / {results[False]['straight_max_mm']:.2f} mm; "
          f"jitter's own displacement mean {d.mean():.2f} mm, max {d.max():.2f} mm")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="cmd", required=True)
    t = sub.add_parser("timing")
    t.add_argument("--duration", type=float, default=120.0, help="simulated seconds of the bowtie layer")
    t.add_argument("--full", action="store_true", help="the whole 1731 s layer")
    t.add_argument("--mode", default="hybrid", choices=["quadratic", "barrier", "hybrid"])
    t.add_argument("--errors", default="default", choices=["default", "ideal"])
    t.add_argument("--repeat", type=int, default=1)
    t.add_argument("--localisation", default="external", choices=["external", "odometry", "slam"])
    t.add_argument("--no-shares", action="store_true", help="no per-part timers (their own overhead is a few us a tick)")
    a = sub.add_parser("accuracy")
    a.add_argument("--duration", type=float, default=300.0)
    a.add_argument("--modes", nargs="+", default=["quadratic", "barrier", "hybrid"])
    j = sub.add_parser("jitter")
    j.add_argument("--scale", type=float, default=1.0, help="multiply the configured jitter amplitudes")
    j.add_argument("--delay", choices=["default", "none"], default="default",
                   help="the loop's delays: the default config's (as on the robot the paper measured) or none")
    args = p.parse_args()
    {"timing": cmd_timing, "accuracy": cmd_accuracy, "jitter": cmd_jitter}[args.cmd](args)


if __name__ == "__main__":
    main()
