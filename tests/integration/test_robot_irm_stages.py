"""Stages robot and irm end to end through the real store, on a coarse map."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml
from stage_runner import run_stage

from armstone.errors import InputError
from armstone.reach.map import ReachabilityMap
from armstone.robot.model import RobotModel
from armstone.stages.irm import STAGE as IRM
from armstone.stages.robot import STAGE as ROBOT

ROOT = Path(__file__).resolve().parents[2]
ROBOT_CFG = yaml.safe_load((ROOT / "configs" / "robot" / "armstone-legacy.yaml").read_text())
SMALL_MAP = {
    "resolution_m": 0.08, "forward_samples": 20000, "seeds_per_target": 3, "chunks": 3,
    "n_directions_all": 12, "n_directions_print": 9, "n_yaw": 4,
    "slice_heights_m": [0.02], "agreement": {"n_points": 40, "restarts": 6},
}


@pytest.fixture(scope="module")
def robot_artifact(tmp_path_factory):
    return run_stage(ROBOT, ROBOT_CFG, {}, tmp_path_factory.mktemp("robot"))


def test_robot_stage_writes_a_self_contained_model(robot_artifact, tmp_path):
    files = robot_artifact.files()
    assert {"robot.urdf", "robot.json", "collisions.json", "summary.json"} <= set(files)
    assert any(f.startswith("meshes/") and f.endswith(".stl") for f in files)
    model = RobotModel.load(robot_artifact.path("robot.json"))
    assert model.urdf_path.parent == robot_artifact.dir.resolve()
    assert "pybullet_data" not in model.urdf_path.read_text()  # meshes point into the artifact
    assert robot_artifact.metrics["n_joints"] == 6
    assert robot_artifact.metrics["home_nozzle_tilt_rad"] < 1e-3


def test_robot_stage_rejects_a_mount_inside_the_base(tmp_path):
    cfg = yaml.safe_load(yaml.safe_dump(ROBOT_CFG))
    cfg["mount"]["xyz_m"] = [0.1, 0.0, 0.05]
    with pytest.raises(InputError, match="inside the base box"):
        run_stage(ROBOT, cfg, {}, tmp_path)


def test_irm_stage_builds_a_map_with_metrics_and_figures(robot_artifact, tmp_path):
    art = run_stage(IRM, SMALL_MAP, {"robot": robot_artifact}, tmp_path, workers=2)
    assert {"rm.npz", "agreement.npz", "ri_print_slices.png", "ri_all_slices.png", "ri_arm_plane.png"} <= set(art.files())
    rm = ReachabilityMap.load(art.path("rm.npz"))
    m = art.metrics
    assert m["voxels"] == np.prod(rm.shape)
    assert 0 < m["print.fraction_ri_positive"] < 1 and 0 < m["all.fraction_ri_positive"] < 1
    assert 0 <= m["agreement"] <= 1 and m["agreement.n_points"] == 40
    assert m["build_time_s"] > 0
    # a point 35 cm ahead of the arm on the floor is printable from the origin pose
    model = RobotModel.load(robot_artifact.path("robot.json"))
    p = np.array([[model.base2arm[0, 3] + 0.35, 0.0, 0.03]])
    assert rm.ri_at(p, np.zeros((1, 3)))[0] > 0.4
    # the same config gives the same bytes, through a second store and another worker count
    again = run_stage(IRM, SMALL_MAP, {"robot": robot_artifact}, tmp_path / "second", workers=1)
    for name in ("rm.npz", "agreement.npz"):
        assert again.path(name).read_bytes() == art.path(name).read_bytes()


def test_irm_stage_refuses_a_resolution_beyond_memory(robot_artifact, tmp_path):
    with pytest.raises(InputError, match="resolution_m"):
        run_stage(IRM, {"resolution_m": 0.0005}, {"robot": robot_artifact}, tmp_path)
