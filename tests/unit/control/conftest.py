"""Fixtures of the control tests: the committed Armstone model, its kinematics and limits."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))  # control_loop, control_synthetic

ROOT = Path(__file__).resolve().parents[3]
ROBOT_JSON = ROOT / "tests" / "data" / "armstone_robot" / "robot.json"


@pytest.fixture(scope="session")
def robot():
    from armstone.robot.model import RobotModel

    return RobotModel.load(ROBOT_JSON)


@pytest.fixture(scope="session")
def kin(robot):
    from armstone.robot.kinematics import WholeBodyKinematics

    return WholeBodyKinematics.from_model(robot)


@pytest.fixture(scope="session")
def limits(robot):
    from armstone.control.settings import RobotLimits

    return RobotLimits.from_model(robot)


def settings_for(mode: str, **kw):
    """The paper's settings for a base-reference mode (Q_b = 20 quadratic, 2 hybrid)."""
    from armstone.control.settings import MPCSettings

    w = {"quadratic": 20.0, "barrier": 0.0, "hybrid": 2.0}[mode]
    return MPCSettings(base_mode=mode, w_base=(w, w, w), **kw)


def start_state(robot, reference) -> np.ndarray:
    """The base on its reference's first pose, the arm at home (the MPC settles it onto the path)."""
    return np.concatenate([reference.base_xyyaw[0], robot.q_home])
