"""Speed and accuracy of the whole-body MPC (issue 6's MPC targets), without the plant.

    .venv/bin/python benchmarks/bench_mpc.py                 # everything (about two minutes)
    .venv/bin/python benchmarks/bench_mpc.py --only solvers  # one section: solvers, grid, loop, bowtie
    .venv/bin/python benchmarks/bench_mpc.py --only bowtie --bowtie-s 0   # a whole bowtie layer per mode

Sections:

- ``solvers``: one Gauss-Newton step of the real problem (Armstone model, a corner at 3 cm/s)
  solved by each solver on the same subproblem, and the pieces of an update (kinematics, cost
  model, dynamics, reference sampling).
- ``grid``: the horizon's discretisation (interval count, first interval) against the closed-loop
  end-effector error on a corner and a zigzag infill, and the update time.
- ``loop``: the issue's targets per base-reference mode on a line, a corner and zigzag infill:
  update time median and p99, end-effector error mean and max, joint-limit crossings, share of
  time outside the feasible region. The closed loop integrates the MPC's own exact model with the
  policy at 100 Hz and a solve at 30 Hz (``armstone.control.run_kinematic_loop``).
- ``bowtie``: the same on the paper's bowtie, layer 0 (``armstone.task.parametric.bowtie_task``),
  its first ``--bowtie-s`` seconds (0: the whole 28-minute layer). The base reference is not
  planned here (TCPP needs the IRM): the base follows the band's anchor frame
  (``armstone.plan.track.LayerTrack``) 0.9 m behind the nozzle, square to the band on its outer
  side, with constant regions (0.09 m, 0.09 m, 0.15 rad), as ``benchmarks/bench_sim.py`` does.

Times are wall-clock on whatever else the machine runs: quote medians and p99 with that caveat.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
ROBOT_JSON = ROOT / "tests" / "data" / "armstone_robot" / "robot.json"
sys.path.insert(0, str(ROOT / "tests" / "unit" / "control"))  # control_loop, control_synthetic (test helpers)
MODES = ("quadratic", "barrier", "hybrid")


def _setup():
    from armstone.control import RobotLimits
    from armstone.robot.kinematics import WholeBodyKinematics
    from armstone.robot.model import RobotModel

    robot = RobotModel.load(ROBOT_JSON)
    return robot, WholeBodyKinematics.from_model(robot), RobotLimits.from_model(robot)


def _settings(mode: str, **kw):
    from armstone.stages.mpc_config import MPCConfig

    return MPCConfig(mode=mode, **kw).to_settings()


def _segments():
    from control_synthetic import synthetic_reference

    return {
        "line": synthetic_reference("line", length_m=0.6),
        "corner": synthetic_reference("corner", length_m=0.6, yaw_rad=0.3),
        "zigzag45": synthetic_reference("zigzag", length_m=0.3),
        "zigzag90": synthetic_reference("zigzag", length_m=0.2, hatch_angle_rad=np.pi / 2),
    }


def _timeit(fn, n: int) -> np.ndarray:
    out = np.empty(n)
    for i in range(n):
        t0 = time.perf_counter()
        fn()
        out[i] = time.perf_counter() - t0
    return out


def _ms(a: np.ndarray) -> str:
    return f"median {np.median(a) * 1e3:7.3f} ms  p99 {np.percentile(a, 99) * 1e3:7.3f} ms"


class _CPUTimed:
    """Wrap ``mpc.update`` to record the thread's CPU time of each update beside the wall time
    (on a shared machine the wall-time tail is mostly time spent descheduled)."""

    def __init__(self, mpc) -> None:
        self.cpu_s: list[float] = []
        inner = mpc.update

        def update(*a, **k):
            c0 = time.thread_time()
            try:
                return inner(*a, **k)
            finally:
                self.cpu_s.append(time.thread_time() - c0)

        mpc.update = update


def _loop(robot, kin, limits, ref, settings, settle_s: float = 3.0):
    """Closed loop from a settle period; returns the result, its wall time and the CPU times."""
    from control_loop import run_kinematic_loop

    from armstone.control import WholeBodyMPC

    mpc = WholeBodyMPC(kin, limits, settings)
    cpu = _CPUTimed(mpc)
    x0 = np.concatenate([ref.base_xyyaw[0], robot.q_home])
    t0 = time.perf_counter()
    res = run_kinematic_loop(mpc, ref, x0, -settle_s, ref.t_end_s)
    wall = time.perf_counter() - t0
    return res, wall, np.asarray(cpu.cpu_s)


def bench_solvers(robot, kin, limits, n: int) -> None:
    import qpsolvers

    from armstone.control import WholeBodyMPC
    from armstone.control.dynamics import linearize, rollout
    from armstone.control.gauss_newton import GNSubproblem, solve_banded
    from armstone.control.reference_solvers import solve_qp, solve_riccati

    ref = _segments()["corner"]
    print("\n== one Gauss-Newton step of the real problem (corner, hybrid mode) ==")
    for N, dt_first in ((30, 1 / 30), (40, None)):
        settings = _settings("hybrid", n_intervals=N, dt_first_s=dt_first)
        mpc = WholeBodyMPC(kin, limits, settings)
        x0 = np.concatenate([ref.base_xyyaw[0], robot.q_home])
        mpc.reset(0.0, x0)
        pol = mpc.update(5.0, x0, ref)
        X, U, dts = pol.x_nom, pol.u_ff, mpc.dts
        sample = ref.sample(pol.t_nodes_s)
        quad, _ = mpc.cost.quadratize(X, U, sample, dts)
        A, B, B_inv = linearize(X[:-1], U, dts)
        sub = GNSubproblem(A, B, B_inv, quad.Q, quad.q, quad.R, quad.r)
        grid = f"{N} intervals, " + ("uniform" if dt_first is None else f"first {dt_first * 1e3:.1f} ms")
        print(f"-- {grid} --")
        print(f"  {'banded (dpbtrf + gains)':32s} {_ms(_timeit(lambda: solve_banded(sub), n))}")
        print(f"  {'riccati (Python loop)':32s} {_ms(_timeit(lambda: solve_riccati(sub), n))}")
        for backend in ("clarabel", "osqp", "proxqp"):
            if backend in qpsolvers.available_solvers:
                t = _timeit(lambda b=backend: solve_qp(sub, b), max(20, n // 10))
                print(f"  {'qp/' + backend + ' (with Riccati gains)':32s} {_ms(t)}")
        print("  pieces of an update:")
        for name, fn in (
            ("reference.sample", lambda: ref.sample(pol.t_nodes_s)),
            ("rollout", lambda: rollout(x0, U, dts)),
            ("kinematics world2nozzle", lambda: kin.world2nozzle(X[:, :3], X[:, 3:])),
            ("kinematics + Jacobian", lambda: kin.world2nozzle_jacobian(X[:, :3], X[:, 3:])),
            ("cost quadratize (incl. FK+J)", lambda: mpc.cost.quadratize(X, U, sample, dts)),
            ("cost evaluate (incl. FK)", lambda: mpc.cost.evaluate(X, U, sample, dts)),
            ("dynamics linearize", lambda: linearize(X[:-1], U, dts)),
            ("policy.evaluate (100 Hz)", lambda: pol.evaluate(5.01, X[0])),
        ):
            print(f"    {name:30s} {_ms(_timeit(fn, n))}")


def bench_grid(robot, kin, limits) -> None:
    segs = _segments()
    print("\n== discretisation of the 4 s horizon (hybrid mode): closed-loop error and update time ==")
    print(f"  {'grid':28s} {'corner mean/max mm':>20s} {'zigzag90 mean/max mm':>22s} {'update median/p99 ms':>22s}")
    for N, dt_first in ((20, None), (40, None), (80, None), (120, None), (20, 1 / 30), (30, 1 / 30), (40, 1 / 30),
                        (30, 0.02)):
        out, times = [], []
        for name in ("corner", "zigzag90"):
            res, _, _ = _loop(robot, kin, limits, segs[name], _settings("hybrid", n_intervals=N, dt_first_s=dt_first))
            m = res.metrics(0.0)
            out.append(f"{m['ee_error_mean_m'] * 1e3:6.3f} / {m['ee_error_max_m'] * 1e3:5.3f}")
            times.append(res.solve_time_s)
        t = np.concatenate(times)
        grid = f"N={N:3d} " + ("uniform" if dt_first is None else f"dt0={dt_first * 1e3:4.1f} ms geometric")
        print(f"  {grid:28s} {out[0]:>20s} {out[1]:>22s}   {np.median(t) * 1e3:6.3f} / {np.percentile(t, 99) * 1e3:6.3f}")


def bench_loop(robot, kin, limits) -> None:
    segs = _segments()
    print("\n== closed loop against the exact model (policy 100 Hz, MPC 30 Hz), default settings ==")
    print(f"  {'segment':9s} {'mode':9s} {'ee mean':>8s} {'ee max':>8s} {'tilt':>7s} {'limits':>6s} {'outside':>8s}"
          f" {'update median':>14s} {'p99':>7s} {'max':>7s} {'RTF':>5s}")
    all_times, all_cpu, warm_times, warm_cpu = [], [], [], []
    for name, ref in segs.items():
        for mode in MODES:
            res, wall, cpu = _loop(robot, kin, limits, ref, _settings(mode))
            m = res.metrics(0.0)
            all_times.append(res.solve_time_s)
            all_cpu.append(cpu)
            warm_times.append(res.solve_time_s[res.iterations == 1])
            warm_cpu.append(cpu[res.iterations == 1])
            print(
                f"  {name:9s} {mode:9s} {m['ee_error_mean_m'] * 1e3:6.3f}mm {m['ee_error_max_m'] * 1e3:6.3f}mm"
                f" {m['ee_tilt_mean_rad'] * 1e3:5.2f}mr {m['joint_limit_crossings']:6.0f}"
                f" {m['outside_region_share'] * 100:7.2f}% {m['solve_time_median_s'] * 1e3:11.3f} ms"
                f" {m['solve_time_p99_s'] * 1e3:5.2f}ms {m['solve_time_max_s'] * 1e3:5.1f}ms"
                f" {(ref.t_end_s + 3.0) / wall:5.1f}"
            )
    t, c = np.concatenate(all_times), np.concatenate(all_cpu)
    tw, cw = np.concatenate(warm_times), np.concatenate(warm_cpu)
    print(f"\n  all {t.size} updates, wall time:   {_ms(t)}  (targets: median < 1.5 ms, p99 < 10 ms)")
    print(f"  all {c.size} updates, thread CPU:  {_ms(c)}")
    print(f"  warm-started only ({tw.size}), wall: {_ms(tw)};  CPU: {_ms(cw)}")
    print("  (each run starts with one cold update of up to 30 iterations, counted in 'all')")


def bowtie_reference(duration_s: float | None, offset_m: float = 0.9):
    """Layer 0 of the bowtie (its first ``duration_s``) with a base reference on its outer side."""
    from armstone.control import MPCReference
    from armstone.plan.track import LayerTrack
    from armstone.task.parametric import bowtie_task

    layer = bowtie_task(1).layers[0]
    n = len(layer.t_s) if not duration_s else int(np.searchsorted(layer.t_s, duration_s)) + 1
    track = LayerTrack(layer.xyz_m, layer.s_m, 0.005, 0.25)
    t_b = np.arange(0.0, layer.t_s[n - 1] + 1e-9, 1.0 / 30.0)
    s_b = np.interp(t_b, layer.t_s, layer.s_m)
    c, _ = track.anchor(s_b)
    area = 0.5 * np.sum(c[:-1, 0] * c[1:, 1] - c[1:, 0] * c[:-1, 1])
    psi = np.pi / 2 if area > 0 else -np.pi / 2  # the base on the outer side of the loop
    chart = np.column_stack([s_b, np.full_like(s_b, offset_m), np.zeros_like(s_b), np.full_like(s_b, psi)])
    base = track.world_from_chart(chart)[:, :3]
    base[:, 2] = np.unwrap(base[:, 2])
    r = np.tile([0.09, 0.09, 0.15], (len(t_b), 1))
    return MPCReference.from_arrays(layer.t_s[:n], layer.xyz_m[:n], layer.quat_wxyz[:n], t_b, base, t_b, r)


def bench_bowtie(robot, kin, limits, duration_s: float) -> None:
    ref = bowtie_reference(duration_s)
    span = f"{ref.t_end_s:.0f} s" + (" (the whole layer)" if not duration_s else "")
    print(f"\n== bowtie layer 0, first {span}, closed loop against the exact model, default settings ==")
    for mode in MODES:
        res, wall, cpu = _loop(robot, kin, limits, ref, _settings(mode))
        m = res.metrics(0.0)
        t = res.solve_time_s
        print(
            f"  {mode:9s} ee mean {m['ee_error_mean_m'] * 1e3:.3f} mm (std {m['ee_error_std_m'] * 1e3:.3f}) max "
            f"{m['ee_error_max_m'] * 1e3:.3f} mm  tilt {m['ee_tilt_mean_rad'] * 1e3:.2f} mrad  limit crossings "
            f"{m['joint_limit_crossings']:.0f}  outside {m['outside_region_share'] * 100:.2f} %"
        )
        print(f"  {'':9s} {t.size} updates: wall {_ms(t)} mean {t.mean() * 1e3:.3f} ms; CPU {_ms(cpu)}"
              f" mean {cpu.mean() * 1e3:.3f} ms; loop RTF {(ref.t_end_s + 3.0) / wall:.1f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", choices=("solvers", "grid", "loop", "bowtie"), help="run one section")
    ap.add_argument("--bowtie-s", type=float, default=300.0, help="seconds of the bowtie layer (0: all of it)")
    ap.add_argument("--repeat", type=int, default=500, help="timing repetitions in the solvers section")
    args = ap.parse_args()
    robot, kin, limits = _setup()
    if args.only in (None, "solvers"):
        bench_solvers(robot, kin, limits, args.repeat)
    if args.only in (None, "grid"):
        bench_grid(robot, kin, limits)
    if args.only in (None, "loop"):
        bench_loop(robot, kin, limits)
    if args.only in (None, "bowtie"):
        bench_bowtie(robot, kin, limits, args.bowtie_s)


if __name__ == "__main__":
    main()
