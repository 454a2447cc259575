"""MPC update time, compiled kernels against numpy, and the print-clearance term on against off,
in the same run (issue 16's target: median CPU time <= 0.4 ms an update, 1.4 ms before; issue 17's:
the clearance term adds at most 30 %).

    .venv/bin/python benchmarks/bench_update.py [--updates 300]

Warm updates at 30 Hz along a corner at 3 cm/s, each from the plan's own next state and each
timed alone. Prints the median and p90 of each update's CPU time (``time.thread_time``)
and wall time, for ``kernels: numba`` with the clearance term (a printed layer 16 mm under the
nozzle path: a bead 6 mm high, the 1 cm lift; the term is evaluated at every node, active at none),
``numba`` without it, ``numba`` with the print 7 mm under the path (the term active at every node),
``numpy`` with it, and the ratios. Wall times are on a machine shared with
other sessions: read the CPU figures.
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "unit" / "control"))  # control_synthetic (a test helper, as bench_mpc.py)


def _run(kernels: str, n_updates: int, clearance: bool = True, top_below_m: float = 0.01):
    from armstone.control import RobotLimits
    from armstone.control.mpc import WholeBodyMPC
    from armstone.robot.kinematics import WholeBodyKinematics
    from armstone.robot.model import RobotModel
    from armstone.stages.mpc_config import MPCConfig
    from control_synthetic import synthetic_reference

    robot = RobotModel.load(ROOT / "tests" / "data" / "armstone_robot" / "robot.json")
    from armstone.control.print_clearance import PrintHeightMap

    settings = replace(MPCConfig(mode="hybrid").to_settings(), kernels=kernels, print_clearance=clearance)
    z_m = 0.026  # the nozzle 1 cm over a 6 mm bead on a 1 cm layer: a top at 16 mm
    ref = synthetic_reference("corner", length_m=0.6, yaw_rad=0.3, z_m=z_m)
    heights = PrintHeightMap(np.array([-1.0, -1.0]), 0.005, np.full((600, 600), z_m - top_below_m))  # 3 m x 3 m
    t0 = time.perf_counter()
    mpc = WholeBodyMPC(WholeBodyKinematics.from_model(robot), RobotLimits.from_model(robot), settings,
                       print_heights=heights)
    build_s = time.perf_counter() - t0
    x = np.concatenate([ref.base_xyyaw[0], robot.q_home])
    mpc.update(0.0, x, ref)  # the cold start (30 iterations) is not an update of the loop
    cpu, wall = [], []
    dt = 1.0 / 30.0
    for k in range(1, n_updates + 1):
        c0, w0 = time.thread_time(), time.perf_counter()
        policy = mpc.update(k * dt, x, ref)
        cpu.append(time.thread_time() - c0)
        wall.append(time.perf_counter() - w0)
        x = policy.nominal_state((k + 1) * dt)
    return np.array(cpu) * 1e3, np.array(wall) * 1e3, build_s, mpc.jit_time_s


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--updates", type=int, default=300)
    args = ap.parse_args()
    # interleaved, so a change of the machine's load falls on both sides of each ratio
    runs = {"numba": [], "numba, clearance off": [], "numba, term active": [], "numpy": []}
    for _ in range(3):
        runs["numba"].append(_run("numba", args.updates))
        runs["numba, clearance off"].append(_run("numba", args.updates, clearance=False))
        # the print's top 7 mm under the path: 1 mm past the 6 mm clearance, inside the 3 mm activation
        runs["numba, term active"].append(_run("numba", args.updates, top_below_m=0.007))
    runs["numpy"].append(_run("numpy", args.updates))
    res = {k: tuple(np.concatenate([r[i] for r in v]) if i < 2 else v[0][i] for i in range(4)) for k, v in runs.items()}
    print(f"{'kernels':22s} {'cpu median ms':>14s} {'cpu p90 ms':>11s} {'wall median ms':>15s} {'construct s':>12s}")
    for k, (cpu, wall, build, jit) in res.items():
        print(f"{k:22s} {np.median(cpu):14.3f} {np.percentile(cpu, 90):11.3f} {np.median(wall):15.3f} {build:12.2f}"
              + (f"  (kernels compiled or loaded in {jit:.2f} s)" if k == "numba" else ""))
    ratio = np.median(res["numba"][0]) / np.median(res["numpy"][0])
    print(f"same-run ratio numba / numpy, median CPU: {ratio:.2f}  ({args.updates} warm updates each;"
          " wall figures are on a shared, loaded machine)")
    on_off = np.median(res["numba"][0]) / np.median(res["numba, clearance off"][0])
    print(f"same-run ratio clearance on / off (numba), median CPU: {on_off:.3f} (issue 17: at most 1.30)")
    active = np.median(res["numba, term active"][0]) / np.median(res["numba, clearance off"][0])
    print(f"same-run ratio clearance active at every node / off (numba), median CPU: {active:.3f}")


if __name__ == "__main__":
    main()
