"""The assembled URDF loads in pinocchio, placo and pybullet; bad descriptions fail early."""

from __future__ import annotations

import copy
import json

import numpy as np
import pytest

from armstone.errors import InputError
from armstone.robot.assemble import assemble_robot
from armstone.robot.model import RobotModel

from robot_test_paths import COMMITTED, CONFIG


def test_committed_model_is_current(assembled, model):
    """tests/data/armstone_robot is what the current code makes; else run scripts/make_test_robot.py."""
    fresh = assembled.to_dict()
    committed = model.to_dict()
    fresh.pop("urdf"), committed.pop("urdf")
    assert json.dumps(fresh, sort_keys=True) == json.dumps(committed, sort_keys=True)
    assert assembled.urdf_path.read_text() == model.urdf_path.read_text()


def test_save_load_roundtrip(assembled, tmp_path):
    path = assembled.save(assembled.urdf_path.parent / "copy.json")
    again = RobotModel.load(path)
    assert json.loads(path.read_text())["urdf"] == "robot.urdf"  # relative: the folder moves as one
    for k, v in assembled.to_dict().items():
        w = again.to_dict()[k]
        assert (np.allclose(v, w) if isinstance(v, list) and v and not isinstance(v[0], str | list) else v == w)


def test_loads_in_pinocchio_with_meshes(model):
    pm = model.pinocchio_model()
    assert pm.nq == 6 and [pm.names[i] for i in range(1, 7)] == model.joint_names
    geom = model.pinocchio_geometry(pm)
    links = {pm.frames[g.parentFrame].name for g in geom.geometryObjects}
    assert {model.base_link, model.nozzle_link, "link3"} <= links
    assert np.allclose(pm.lowerPositionLimit, model.q_lower)


def test_loads_in_placo_with_a_floating_mobile_base(model):
    import placo

    robot = placo.RobotWrapper(str(model.urdf_path))
    assert robot.model.nq == 13  # free flyer (7) + 6 arm joints
    assert robot.get_T_world_frame(model.nozzle_link).shape == (4, 4)


def test_loads_in_pybullet_as_a_floating_body(model):
    import pybullet as p

    cid = p.connect(p.DIRECT)
    try:
        body = p.loadURDF(str(model.urdf_path), useFixedBase=False, physicsClientId=cid)
        assert p.getDynamicsInfo(body, -1, physicsClientId=cid)[0] == pytest.approx(model.base_mass_kg)
        names = [p.getJointInfo(body, i, physicsClientId=cid)[1].decode() for i in range(p.getNumJoints(body, physicsClientId=cid))]
        assert [n for n in names if n in model.joint_names] == model.joint_names
        assert p.getCollisionShapeData(body, names.index("joint3"), physicsClientId=cid)
    finally:
        p.disconnect(cid)


def test_home_points_the_nozzle_down_above_the_floor(model):
    from armstone.robot.kinematics import WholeBodyKinematics

    T = WholeBodyKinematics.from_model(model).world2nozzle(np.zeros(3), model.q_home)
    assert np.allclose(T[:3, 2], [0, 0, -1], atol=1e-4)  # the URDF rounds pi/2 to 1.5708
    assert T[2, 3] > 0.05 and T[0, 3] > model.base_size_m[0] / 2


def test_collision_pairs_exclude_adjacent_and_include_the_base(model):
    pairs = {frozenset(p) for p in model.collision_pairs}
    assert frozenset((model.base_link, model.arm_base_link)) not in pairs
    assert frozenset(("link5", "link6")) not in pairs
    assert frozenset((model.base_link, "link3")) in pairs
    assert frozenset((model.base_link, model.nozzle_link)) in pairs
    on_disk = json.loads((model.urdf_path.parent / "collisions.json").read_text())
    assert {frozenset(p) for p in on_disk} == pairs


def _bad(spec, **edits):
    s = copy.deepcopy(spec)
    for path, value in edits.items():
        node = s
        keys = path.split("__")
        for k in keys[:-1]:
            node = node[k]
        node[keys[-1]] = value
    return s


@pytest.mark.parametrize(
    "edits, match",
    [
        ({"arm__urdf": "/nonexistent/arm.urdf"}, "does not exist"),
        ({"arm__flange_link": "link7"}, "link7"),
        ({"arm__base_link": "linkX"}, "linkX"),
        ({"mount__xyz_m": [0.2, 0.0, 0.05]}, "inside the base box"),
        ({"arm__q_home": [0, 0, 0, 0, 4.0, 0]}, "q_home"),
        ({"arm__q_lower": [0, 0, 0]}, "6 values"),
        ({"base__link": "link3"}, "already used"),
        ({"base__size_m": [0.8, -1, 0.3]}, "positive"),
    ],
)
def test_bad_descriptions_raise_input_error_before_writing(robot_spec, tmp_path, edits, match):
    with pytest.raises(InputError, match=match):
        assemble_robot(_bad(robot_spec, **edits), tmp_path, config_dir=CONFIG.parent)
    assert not (tmp_path / "robot.urdf").exists()


def test_malformed_urdf_names_file_and_line(robot_spec, tmp_path):
    bad = tmp_path / "bad.urdf"
    bad.write_text('<robot name="x">\n<link name="a">\n</robot>\n')
    with pytest.raises(InputError) as exc:
        assemble_robot(_bad(robot_spec, arm__urdf=str(bad)), tmp_path / "out")
    assert exc.value.file == str(bad) and exc.value.line == 3


def test_load_rejects_other_files(tmp_path):
    (tmp_path / "r.json").write_text('{"format": "something"}')
    with pytest.raises(InputError, match="format"):
        RobotModel.load(tmp_path / "r.json")
    with pytest.raises(InputError, match="does not exist"):
        RobotModel.load(tmp_path / "none.json")
    assert COMMITTED.exists()


AUTHORS = CONFIG.parent / "armstone.yaml"


def _authors_spec() -> dict:
    import yaml

    from armstone.stages.robot import RobotConfig

    return RobotConfig(**yaml.safe_load(AUTHORS.read_text())).model_dump()


def test_the_default_robot_follows_the_authors_description(tmp_path):
    """configs/robot/armstone.yaml: the numbers read in JuliusSustarevas/ArmStone as_description."""
    m = assemble_robot(_authors_spec(), tmp_path)
    assert np.allclose(m.base2arm[:3, 3], [0.17499, 0.0, 0.1285])
    assert np.linalg.norm(m.flange2nozzle[:3, 3]) == pytest.approx(0.17)
    assert np.allclose(m.q_upper[[0, 3, 5]], 0.99 * np.pi, atol=1e-9)
    assert np.allclose(m.q_lower[[0, 3, 5]], -0.99 * np.pi, atol=1e-9)
    assert m.q_upper[2] == pytest.approx(0.19198) and m.q_lower[4] == pytest.approx(-1.69297)
    # the collision body ends at x = 0.08 m; the planner's footprint keeps the paper's 0.8 m
    assert np.allclose(m.base_body_size_m(), [0.48, 0.62, 0.3])
    assert np.allclose(m.base2box_centre()[:3, 3], [-0.16, 0.0, 0.15])
    assert np.allclose(m.base_size_m, [0.8, 0.62, 0.3])
    again = RobotModel.load(m.save(tmp_path / "copy.json"))
    assert np.allclose(again.base_body_x_m, [-0.40, 0.08])
    urdf = m.urdf_path.read_text()
    assert 'size="0.48 0.62 0.3"' in urdf and 'xyz="-0.16 0 0.15"' in urdf


def test_the_body_box_is_checked_against_the_mount_and_the_outline(tmp_path):
    spec = _authors_spec()
    spec["base"]["body_x_m"] = [-0.40, 0.20]  # the body would swallow the arm's foot
    with pytest.raises(InputError, match="inside the base box") as e:
        assemble_robot(spec, tmp_path / "a")
    assert e.value.key == "mount.xyz_m"
    spec["base"]["body_x_m"] = [-0.50, 0.08]
    with pytest.raises(InputError, match="within base.size_m") as e:
        assemble_robot(spec, tmp_path / "b")
    assert e.value.key == "base.body_x_m"
    assert not (tmp_path / "b" / "robot.urdf").exists()
