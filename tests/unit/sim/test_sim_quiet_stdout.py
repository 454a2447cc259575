"""pybullet's C-level prints (its build time) stay off stdout, which belongs to armstone's output."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]


def test_loading_the_robot_in_pybullet_prints_nothing_on_stdout(tmp_path):
    code = (
        "import numpy as np\n"
        "from armstone.robot.model import RobotModel\n"
        "from armstone.sim.pybullet_robot import PybulletRobot\n"
        f"m = RobotModel.load({str(ROOT / 'tests/data/armstone_robot/robot.json')!r})\n"
        "r = PybulletRobot(m.urdf_path, m.joint_names, 'nozzle', time_step_s=0.01, solver_iterations=10,\n"
        "                  joint_max_force_nm=np.full(6, 50.0), gravity_mps2=9.81)\n"
        "print('done')\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout == "done\n"
