"""Fixtures of the reach tests: the committed Armstone model and a small map built from it."""

from __future__ import annotations

import pytest
from reach_test_paths import ROBOT_JSON, SMALL


@pytest.fixture(scope="session")
def model():
    from armstone.robot.model import RobotModel

    return RobotModel.load(ROBOT_JSON)



@pytest.fixture(scope="session")
def small_map(model):
    from armstone.reach.build import build_reachability_map
    from armstone.reach.map_settings import MapSettings

    return build_reachability_map(model, MapSettings(**SMALL))
