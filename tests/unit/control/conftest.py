"""Fixtures of the control tests: the committed Armstone model, its kinematics and limits."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))  # control_loop, control_synthetic, control_helpers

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
    from armstone.control.limits import RobotLimits

    return RobotLimits.from_model(robot)
