"""What writing a layer's Foxglove log costs, and what the ROS 2 bag export costs.

    python benchmarks/bench_mcap.py            # a 180 s layer (18 000 ticks at 100 Hz)
    python benchmarks/bench_mcap.py 600        # a 600 s layer

A seeded synthetic trace (tests/unit/sim/test_sim_trace.random_trace) with the committed robot:
the layer log as the simulate stage writes it (default log rates: /tf and /errors at 100 Hz,
/state at 20 Hz, the arm's frames, meshes embedded), with and without the robot, and the ROS 2
bag of the same layer. Prints medians of REPEATS runs: wall and CPU (user + sys) seconds, the
file's size, and the CPU cost per simulated second.
"""

from __future__ import annotations

import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "unit" / "sim"))
REPEATS = 3


def _timed(fn) -> tuple[float, float]:
    c0, t0 = os.times(), time.perf_counter()
    fn()
    c1 = os.times()
    return time.perf_counter() - t0, (c1.user - c0.user) + (c1.system - c0.system)


def main(duration_s: float = 180.0) -> None:
    from test_sim_trace import random_trace

    from armstone.io.ros2_bag import BagLayer, write_ros2_bag
    from armstone.robot.model import RobotModel
    from armstone.sim.layer_log import LogRates, write_layer_log
    from armstone.sim.log_robot import robot_for_log

    n = int(duration_s * 100)
    tr = random_trace(np.random.default_rng(0), n=n, nb=3)
    model = RobotModel.load(ROOT / "tests" / "data" / "armstone_robot" / "robot.json")
    robot = robot_for_log(model.urdf_path, model.joint_names, [model.package_dir])
    rates = LogRates(100.0, 100.0, 1.0, 0.005, "zstd", 20.0)
    with tempfile.TemporaryDirectory() as tmp:
        cases = {
            "layer log with the arm": (Path(tmp) / "a.mcap", lambda p: write_layer_log(
                p, tr, rates, print_path_xyz=tr.ee_ref[:, :3], base_path_xyyaw=tr.base_ref, robot=robot,
                start_ns=1767225600 * 10**9)),
            "layer log without the arm": (Path(tmp) / "b.mcap", lambda p: write_layer_log(
                p, tr, rates, print_path_xyz=tr.ee_ref[:, :3], base_path_xyyaw=tr.base_ref)),
            "ROS 2 bag": (Path(tmp) / "bag", lambda p: write_ros2_bag(
                p, [BagLayer(tr.t_s, tr.q, tr.u_cmd, tr.base_true, tr.base_ref, tr.ee_true, tr.ee_ref)], [0],
                model.joint_names)),
        }
        print(f"{duration_s:g} s layer, {n} ticks, medians of {REPEATS}")
        for name, (path, write) in cases.items():
            walls, cpus = [], []
            for _ in range(REPEATS):
                if path.is_dir():
                    import shutil

                    shutil.rmtree(path)
                w, c = _timed(lambda: write(path))
                walls.append(w)
                cpus.append(c)
            size = sum(f.stat().st_size for f in path.rglob("*")) if path.is_dir() else path.stat().st_size
            cpu = statistics.median(cpus)
            print(f"  {name:28s} wall {statistics.median(walls):6.2f} s  cpu {cpu:6.2f} s  "
                  f"{1e3 * cpu / duration_s:5.1f} ms cpu per simulated s  {size / 1e6:6.2f} MB")


if __name__ == "__main__":
    main(float(sys.argv[1]) if len(sys.argv) > 1 else 180.0)
