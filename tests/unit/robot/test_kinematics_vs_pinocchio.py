"""Batched numpy kinematics against pinocchio (1e-9) and finite differences."""

from __future__ import annotations

import numpy as np
import pytest

from armstone.robot.kinematics import ArmKinematics, WholeBodyKinematics
from armstone.robot.rotations import invert_transform, matrix_from_yaw, quat_wxyz_from_yaw


def random_q(model, rng, n):
    return rng.uniform(model.q_lower, model.q_upper, size=(n, model.n_joints))


@pytest.fixture(scope="module")
def pin_fixed(model):
    import pinocchio as pin

    pm = model.pinocchio_model()
    return pin, pm, pm.createData()


def test_arm_fk_and_jacobian_match_pinocchio(model, pin_fixed):
    pin, pm, data = pin_fixed
    kin = ArmKinematics.from_model(model)
    rng = np.random.default_rng(0)
    q = random_q(model, rng, 200)
    T, J = kin.fk_jacobian(q)
    assert np.allclose(kin.fk(q), T, atol=1e-14)
    fid = pm.getFrameId(model.nozzle_link)
    arm2base = invert_transform(model.base2arm)
    for i in range(len(q)):
        pin.computeJointJacobians(pm, data, q[i])
        pin.updateFramePlacements(pm, data)
        base2nozzle = data.oMf[fid].homogeneous
        assert np.abs(arm2base @ base2nozzle - T[i]).max() < 1e-9
        J_pin = pin.getFrameJacobian(pm, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        R = arm2base[:3, :3]
        J_pin_arm = np.vstack([R @ J_pin[:3], R @ J_pin[3:]])
        assert np.abs(J_pin_arm - J[i]).max() < 1e-9


def test_link_frames_match_pinocchio(model, pin_fixed):
    pin, pm, data = pin_fixed
    kin = ArmKinematics.from_model(model)
    q = random_q(model, np.random.default_rng(1), 50)
    links = kin.fk_links(q)
    assert links.shape == (50, kin.n + 1, 4, 4)
    arm2base = invert_transform(model.base2arm)
    for i in range(len(q)):
        pin.framesForwardKinematics(pm, data, q[i])
        for k, name in enumerate(kin.link_names + [model.nozzle_link]):
            T = arm2base @ data.oMf[pm.getFrameId(name)].homogeneous
            assert np.abs(T - links[i, k]).max() < 1e-9


def test_batch_shapes_broadcast(model):
    kin = ArmKinematics.from_model(model)
    q = random_q(model, np.random.default_rng(2), 12).reshape(3, 4, 6)
    T, J = kin.fk_jacobian(q)
    assert T.shape == (3, 4, 4, 4) and J.shape == (3, 4, 6, 6)
    assert np.allclose(T[1, 2], kin.fk(q[1, 2]))
    with pytest.raises(ValueError, match=r"\(\.\.\., 6\)"):
        kin.fk(np.zeros(5))


def test_whole_body_matches_pinocchio_free_flyer(model):
    import pinocchio as pin

    pm = model.pinocchio_model(floating_base=True)
    data = pm.createData()
    wb = WholeBodyKinematics.from_model(model)
    rng = np.random.default_rng(3)
    n = 100
    b = np.column_stack([rng.uniform(-5, 5, n), rng.uniform(-5, 5, n), rng.uniform(-np.pi, np.pi, n)])
    q = random_q(model, rng, n)
    T = wb.world2nozzle(b, q)
    fid = pm.getFrameId(model.nozzle_link)
    for i in range(n):
        qw = quat_wxyz_from_yaw(b[i, 2])
        q_pin = np.concatenate([[b[i, 0], b[i, 1], 0.0], qw[1:], qw[:1], q[i]])  # pinocchio: xyzw
        pin.framesForwardKinematics(pm, data, q_pin)
        assert np.abs(data.oMf[fid].homogeneous - T[i]).max() < 1e-9


def test_whole_body_jacobian_matches_finite_differences(model):
    wb = WholeBodyKinematics.from_model(model)
    rng = np.random.default_rng(4)
    n, h = 50, 1e-6
    x = np.column_stack([rng.uniform(-3, 3, (n, 2)), rng.uniform(-np.pi, np.pi, n), random_q(model, rng, n)])
    T, J = wb.world2nozzle_jacobian(x[:, :3], x[:, 3:])
    assert J.shape == (n, 6, 9)
    for k in range(9):
        dx = np.zeros(9)
        dx[k] = h
        Tp = wb.world2nozzle((x + dx)[:, :3], (x + dx)[:, 3:])
        Tm = wb.world2nozzle((x - dx)[:, :3], (x - dx)[:, 3:])
        v = (Tp[:, :3, 3] - Tm[:, :3, 3]) / (2 * h)
        dR = (Tp[:, :3, :3] - Tm[:, :3, :3]) / (2 * h)
        W = dR @ np.swapaxes(T[:, :3, :3], -1, -2)  # skew(w)
        w = np.stack([W[:, 2, 1], W[:, 0, 2], W[:, 1, 0]], axis=-1)
        assert np.abs(v - J[:, :3, k]).max() < 1e-7
        assert np.abs(w - J[:, 3:, k]).max() < 1e-7


def test_world2arm_is_base_pose_times_mount(model):
    wb = WholeBodyKinematics.from_model(model)
    b = np.array([1.0, -2.0, 0.7])
    W2B = np.eye(4)
    W2B[:3, :3] = matrix_from_yaw(b[2])
    W2B[:2, 3] = b[:2]
    assert np.allclose(wb.world2arm(b), W2B @ model.base2arm)


def test_generic_axes_chain_against_pinocchio(tmp_path):
    """A chain with tilted axes, rpy origins and fixed joints in between, built as a URDF."""
    import pinocchio as pin

    from armstone.robot.urdf import parse_urdf

    rng = np.random.default_rng(5)
    parts = ['<robot name="t"><link name="l0"/>']
    prev = "l0"
    for i in range(1, 6):
        kind = "fixed" if i == 3 else "revolute"
        axis = rng.normal(size=3)
        xyz, rpy = rng.uniform(-0.3, 0.3, 3), rng.uniform(-np.pi, np.pi, 3)
        parts.append(
            f'<link name="l{i}"/><joint name="j{i}" type="{kind}"><parent link="{prev}"/><child link="l{i}"/>'
            f'<origin xyz="{" ".join(map(str, xyz))}" rpy="{" ".join(map(str, rpy))}"/>'
            f'<axis xyz="{" ".join(map(str, axis))}"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>'
        )
        prev = f"l{i}"
    parts.append("</robot>")
    path = tmp_path / "chain.urdf"
    path.write_text("".join(parts))
    tool = np.eye(4)
    tool[:3, 3] = [0.01, 0.02, 0.1]
    kin = ArmKinematics.from_urdf_chain(parse_urdf(path), "l0", "l5", tool)
    assert kin.n == 4
    pm = pin.buildModelFromUrdf(str(path))
    data = pm.createData()
    q = rng.uniform(-3, 3, (40, 4))
    T, J = kin.fk_jacobian(q)
    fid = pm.getFrameId("l5")
    for i in range(len(q)):
        pin.computeJointJacobians(pm, data, q[i])
        pin.updateFramePlacements(pm, data)
        M = data.oMf[fid].homogeneous @ tool
        assert np.abs(M - T[i]).max() < 1e-9
        # pinocchio's frame Jacobian at the frame origin, shifted to the tool point
        Jf = pin.getFrameJacobian(pm, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        r = M[:3, 3] - data.oMf[fid].translation
        lin = Jf[:3] + np.cross(Jf[3:].T, r).T
        assert np.abs(lin - J[i, :3]).max() < 1e-9
        assert np.abs(Jf[3:] - J[i, 3:]).max() < 1e-9
