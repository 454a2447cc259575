"""MPC update time, compiled kernels against numpy, in the same run (issue 16's target: median CPU
time <= 0.4 ms an update; 1.4 ms before).

    .venv/bin/python benchmarks/bench_update.py [--updates 300]

Warm updates at 30 Hz along a corner at 3 cm/s, each from the plan's own next state and each
timed alone. Prints the median and p90 of each update's CPU time (``time.thread_time``)
and wall time, for ``kernels: numba`` and ``numpy``, and their ratio. Wall times are on a machine
shared with other sessions: read the CPU figures.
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


def _run(kernels: str, n_updates: int):
    from armstone.control import RobotLimits
    from armstone.control.mpc import WholeBodyMPC
    from armstone.robot.kinematics import WholeBodyKinematics
    from armstone.robot.model import RobotModel
    from armstone.stages.mpc_config import MPCConfig
    from control_synthetic import synthetic_reference

    robot = RobotModel.load(ROOT / "tests" / "data" / "armstone_robot" / "robot.json")
    settings = replace(MPCConfig(mode="hybrid").to_settings(), kernels=kernels)
    ref = synthetic_reference("corner", length_m=0.6, yaw_rad=0.3)
    t0 = time.perf_counter()
    mpc = WholeBodyMPC(WholeBodyKinematics.from_model(robot), RobotLimits.from_model(robot), settings)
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
    res = {k: _run(k, args.updates) for k in ("numba", "numpy")}
    print(f"{'kernels':8s} {'cpu median ms':>14s} {'cpu p90 ms':>11s} {'wall median ms':>15s} {'construct s':>12s}")
    for k, (cpu, wall, build, jit) in res.items():
        print(f"{k:8s} {np.median(cpu):14.3f} {np.percentile(cpu, 90):11.3f} {np.median(wall):15.3f} {build:12.2f}"
              + (f"  (kernels compiled or loaded in {jit:.2f} s)" if k == "numba" else ""))
    ratio = np.median(res["numba"][0]) / np.median(res["numpy"][0])
    print(f"same-run ratio numba / numpy, median CPU: {ratio:.2f}  ({args.updates} warm updates each;"
          " wall figures are on a shared, loaded machine)")


if __name__ == "__main__":
    main()
