"""IK branch classes: invariant under joint 1, the wrist flip changes the wrist sign only."""

from __future__ import annotations

import numpy as np
import pytest

from armstone.robot.kinematics import ArmKinematics
from armstone.robot.branch_names import BRANCH_NAMES, branch_id
from armstone.robot.branches import branch_classes, wrist_signs


def test_names_and_ids_round_trip():
    assert len(BRANCH_NAMES) == 4 and len(set(BRANCH_NAMES)) == 4
    assert BRANCH_NAMES[0] == "front-up"
    for k, name in enumerate(BRANCH_NAMES):
        assert branch_id(name) == k
    with pytest.raises(ValueError, match="front-up"):
        branch_id("upside")


@pytest.mark.parametrize("seed", range(3))
def test_class_is_unchanged_by_turning_joint_1(model, seed):
    rng = np.random.default_rng(seed)
    kin = ArmKinematics.from_model(model)
    q = rng.uniform(model.q_lower, model.q_upper, size=(500, model.n_joints))
    c0 = branch_classes(kin, q)
    turned = q.copy()
    turned[:, 0] = rng.uniform(-np.pi, np.pi, size=len(q))
    assert np.array_equal(branch_classes(kin, turned), c0)
    assert len(np.unique(c0)) == 4  # random configurations meet every class


def test_the_wrist_flip_keeps_the_orientation_and_the_class(model):
    rng = np.random.default_rng(4)
    kin = ArmKinematics.from_model(model)
    q = rng.uniform(model.q_lower, model.q_upper, size=(400, model.n_joints))
    q = q[np.abs(q[:, 4]) > 0.1]
    flipped = q.copy()
    flipped[:, 3] += np.pi
    flipped[:, 4] = -q[:, 4]
    flipped[:, 5] += np.pi
    # the same nozzle orientation (the xArm's wrist is offset, so the tip moves by a few cm)
    assert np.allclose(kin.fk(q)[:, :3, :3], kin.fk(flipped)[:, :3, :3], atol=1e-4)  # rpy 1.5708 is not pi/2
    # shoulder and elbow agree; the wrist sign (a diagnostic, not part of the class) differs
    assert np.array_equal(branch_classes(kin, q), branch_classes(kin, flipped))
    assert np.array_equal(wrist_signs(q), -wrist_signs(flipped))


def test_home_is_front_elbow_up(model):
    name = BRANCH_NAMES[int(branch_classes(ArmKinematics.from_model(model), model.q_home))]
    assert name.startswith("front-up")


def test_ik_restricted_to_a_class_returns_that_class_or_fails(model):
    from armstone.robot.ik import NozzleIK

    kin = ArmKinematics.from_model(model)
    ik = NozzleIK(model, seed=0, candidate_seeds=96, restarts=12)
    target = model.base2arm[:3, 3] + np.array([0.45, 0.05, -0.05])
    found = {}
    for cls in range(len(BRANCH_NAMES)):
        res = ik.solve(target, (0.0, 0.0, -1.0), branch=cls)
        if res.success:
            assert int(branch_classes(kin, res.q)) == cls
            found[cls] = res.q
    assert 0 in found and len(found) >= 2  # the home class and at least one other reach it


def test_start_configuration_stays_in_the_class_asked_for(model):
    from armstone.errors import InputError
    from armstone.sim.start_pose import start_configuration

    kin = ArmKinematics.from_model(model)
    down = np.array([0.0, 1.0, 0.0, 0.0])  # (w, x, y, z): nozzle z along world -z
    target = model.base2arm[:3, 3] + np.array([0.45, 0.05, -0.05])
    q = start_configuration(model, np.zeros(3), target, down, branch="front-up")
    assert BRANCH_NAMES[int(branch_classes(kin, q))] == "front-up"
    far = model.base2arm[:3, 3] + np.array([0.0, 0.0, 0.9])  # straight up, out of reach
    with pytest.raises(InputError, match="branch class 'back-down'"):
        start_configuration(model, np.zeros(3), far, down, branch="back-down", candidate_seeds=16, restarts=2)
