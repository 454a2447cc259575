"""Batched forward kinematics and geometric Jacobians in numpy.

:class:`ArmKinematics` is the arm alone, ``arm2nozzle(q)`` in the arm base frame, vectorised over any
number of leading axes; it is built from the URDF's joint chain (revolute joints about any axis,
fixed joints folded into their neighbours). :class:`WholeBodyKinematics` puts it on the planar
base: ``world2nozzle(base_xyyaw, q) = world2base(x, y, yaw) @ base2arm @ arm2nozzle(q)`` and its
Jacobian with respect to ``(x, y, yaw, q_1 .. q_n)``.

Jacobians are geometric, rows ``[linear velocity; angular velocity]`` of the nozzle frame's origin,
both expressed in the frame named (arm for the arm, world for the whole body):
``[v; w] = J @ qdot``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from armstone.errors import InputError
from armstone.robot.rotations import matrix_from_axis_angle, matrix_from_yaw

if TYPE_CHECKING:
    from armstone.robot.model import RobotModel


def _check_q(q: np.ndarray, n: int) -> np.ndarray:
    q = np.asarray(q, dtype=np.float64)
    if q.ndim == 0 or q.shape[-1] != n:
        raise ValueError(f"q must have shape (..., {n}), got {q.shape}")
    return q


class ArmKinematics:
    """Forward kinematics of a serial chain of revolute joints, ``arm2nozzle(q)``.

    Parameters
    ----------
    joint_origins : ndarray, shape (n, 4, 4)
        ``joint_origins[i]``: pose of joint ``i``'s frame at ``q_i = 0`` in the frame of the link
        before it (the arm base for ``i = 0``), fixed joints in between folded in.
    joint_axes : ndarray, shape (n, 3)
        Unit rotation axis of each joint in its own frame.
    tip : ndarray, shape (4, 4)
        Nozzle frame in the last joint's frame (``flange2nozzle`` with fixed joints folded in).
    link_names : list of str, optional
        Child link of each joint (for :meth:`fk_links`).
    """

    def __init__(
        self,
        joint_origins: np.ndarray,
        joint_axes: np.ndarray,
        tip: np.ndarray,
        link_names: list[str] | None = None,
    ) -> None:
        self.joint_origins = np.asarray(joint_origins, dtype=np.float64)
        axes = np.asarray(joint_axes, dtype=np.float64)
        self.joint_axes = axes / np.linalg.norm(axes, axis=-1, keepdims=True)
        self.tip = np.asarray(tip, dtype=np.float64)
        self.n = len(self.joint_origins)
        if self.joint_origins.shape != (self.n, 4, 4) or self.joint_axes.shape != (self.n, 3):
            raise ValueError(
                f"joint_origins (n, 4, 4) and joint_axes (n, 3) disagree: "
                f"{self.joint_origins.shape}, {self.joint_axes.shape}"
            )
        self.link_names = list(link_names) if link_names is not None else [f"link{i + 1}" for i in range(self.n)]
        self._prepare()

    @classmethod
    def from_model(cls, model: RobotModel) -> ArmKinematics:
        """Read the chain ``arm_base_link -> flange_link`` from the model's URDF."""
        from armstone.robot.urdf import parse_urdf

        tree = parse_urdf(model.urdf_path)
        return cls.from_urdf_chain(tree, model.arm_base_link, model.flange_link, model.flange2nozzle)

    @classmethod
    def from_urdf_chain(cls, tree, base_link: str, flange_link: str, flange2nozzle: np.ndarray) -> ArmKinematics:
        """Build from a parsed URDF (:class:`armstone.robot.urdf.UrdfTree`) and a tool transform."""
        origins, axes, names = [], [], []
        pending = np.eye(4)
        for j in tree.chain(base_link, flange_link):
            if j.type == "fixed":
                pending = pending @ j.parent2child
            elif j.type in ("revolute", "continuous"):
                origins.append(pending @ j.parent2child)
                axes.append(j.axis)
                names.append(j.child)
                pending = np.eye(4)
            else:
                raise InputError(
                    f"joint {j.name!r} is of type {j.type!r}; the arm chain supports revolute, "
                    "continuous and fixed joints",
                    file=tree.path,
                )
        if not origins:
            raise InputError(f"no movable joint between {base_link!r} and {flange_link!r}", file=tree.path)
        return cls(np.array(origins), np.array(axes), pending @ np.asarray(flange2nozzle, float), names)

    # ------------------------------------------------------------------ core recursion
    def _prepare(self) -> None:
        """Re-express every joint frame so that its axis is z (constant rotations C_i).

        ``Rot(axis_i, q) = C_i Rz(q) C_i^T``; folding ``C_i`` into the neighbouring origins makes the
        recursion a product of constant matrices and plane rotations, which numpy evaluates as a
        few large matrix products instead of many 3x3 ones.
        """
        C = np.array([_rotation_z_to(a) for a in self.joint_axes])
        prev = np.eye(3)
        self._o = np.empty((self.n, 3))
        self._Ro = np.empty((self.n, 3, 3))
        for i in range(self.n):
            O = self.joint_origins[i]
            self._o[i] = prev.T @ O[:3, 3]
            self._Ro[i] = prev.T @ O[:3, :3] @ C[i]
            prev = C[i]
        self._tip_p = prev.T @ self.tip[:3, 3]
        self._tip_R = prev.T @ self.tip[:3, :3]
        self._C = C
        self._C_is_eye = [bool(np.allclose(c, np.eye(3), atol=0.0)) for c in C]

    def _frames(self, q: np.ndarray, keep: bool) -> tuple[list, list, np.ndarray, np.ndarray, np.ndarray]:
        """Run the chain on flat ``q`` (N, n).

        Returns ``R_pre`` and ``p`` lists (joint frames with z along the axis, before and at each
        joint's rotation; only when ``keep``), the rotated frames ``R_post`` list, and the tip.
        """
        N = q.shape[0]
        c, s = np.cos(q), np.sin(q)
        R = None
        p = np.zeros((N, 3))
        pre, pos, post = [], [], []
        for i in range(self.n):
            if R is None:
                p = np.broadcast_to(self._o[i], (N, 3)).copy()
                Rp = np.broadcast_to(self._Ro[i], (N, 3, 3)).copy()
            else:
                p = p + (R.reshape(N * 3, 3) @ self._o[i]).reshape(N, 3)
                Rp = (R.reshape(N * 3, 3) @ self._Ro[i]).reshape(N, 3, 3)
            ci, si = c[:, i, None], s[:, i, None]
            R = np.empty_like(Rp)
            R[:, :, 0] = ci * Rp[:, :, 0] + si * Rp[:, :, 1]
            R[:, :, 1] = ci * Rp[:, :, 1] - si * Rp[:, :, 0]
            R[:, :, 2] = Rp[:, :, 2]
            if keep:
                pre.append(Rp)
                pos.append(p)
            post.append((R, p))
        p_tip = p + (R.reshape(N * 3, 3) @ self._tip_p).reshape(N, 3)
        R_tip = (R.reshape(N * 3, 3) @ self._tip_R).reshape(N, 3, 3)
        return pre, pos, post, R_tip, p_tip

    _BLOCK = 8192  # configurations per pass: large batches fall out of cache and run 3-5x slower

    def _blocks(self, q: np.ndarray):
        flat = q.reshape(-1, self.n)
        for k in range(0, max(flat.shape[0], 1), self._BLOCK):
            yield flat[k:k + self._BLOCK]

    @staticmethod
    def _pack(R: np.ndarray, p: np.ndarray, batch: tuple[int, ...]) -> np.ndarray:
        T = np.zeros((R.shape[0], 4, 4))
        T[:, :3, :3] = R
        T[:, :3, 3] = p
        T[:, 3, 3] = 1.0
        return T.reshape(batch + (4, 4))

    # ------------------------------------------------------------------ public API
    def fk(self, q: np.ndarray) -> np.ndarray:
        """``arm2nozzle`` for joint positions ``q``.

        Parameters
        ----------
        q : array-like, shape (..., n)
            Joint positions, rad.

        Returns
        -------
        arm2nozzle : ndarray, shape (..., 4, 4)
        """
        q = _check_q(q, self.n)
        batch = q.shape[:-1]
        out = []
        for qb in self._blocks(q):
            _, _, _, R_tip, p_tip = self._frames(qb, keep=False)
            out.append(self._pack(R_tip, p_tip, (len(qb),)))
        return np.concatenate(out).reshape(batch + (4, 4))

    def fk_jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``arm2nozzle`` and its geometric Jacobian in the arm frame.

        Parameters
        ----------
        q : array-like, shape (..., n)

        Returns
        -------
        arm2nozzle : ndarray, shape (..., 4, 4)
        J : ndarray, shape (..., 6, n)
            ``[v; w] = J @ qdot``, rows linear then angular, in the arm frame.
        """
        q = _check_q(q, self.n)
        batch = q.shape[:-1]
        Ts, Js = [], []
        for qb in self._blocks(q):
            pre, pos, _, R_tip, p_tip = self._frames(qb, keep=True)
            J = np.empty((R_tip.shape[0], 6, self.n))
            for i in range(self.n):
                z = pre[i][:, :, 2]
                J[:, 3:, i] = z
                r = p_tip - pos[i]
                J[:, 0, i] = z[:, 1] * r[:, 2] - z[:, 2] * r[:, 1]
                J[:, 1, i] = z[:, 2] * r[:, 0] - z[:, 0] * r[:, 2]
                J[:, 2, i] = z[:, 0] * r[:, 1] - z[:, 1] * r[:, 0]
            Ts.append(self._pack(R_tip, p_tip, (len(qb),)))
            Js.append(J)
        return np.concatenate(Ts).reshape(batch + (4, 4)), np.concatenate(Js).reshape(batch + (6, self.n))

    def fk_links(self, q: np.ndarray) -> np.ndarray:
        """``arm2link`` of every moving link (the child of each joint) and the nozzle.

        Parameters
        ----------
        q : array-like, shape (..., n)

        Returns
        -------
        arm2link : ndarray, shape (..., n + 1, 4, 4)
            Frames of ``link_names[0] .. link_names[n-1]`` then the nozzle.
        """
        q = _check_q(q, self.n)
        batch = q.shape[:-1]
        flat = q.reshape(-1, self.n)
        if flat.shape[0] > self._BLOCK:
            return np.concatenate([self.fk_links(qb) for qb in self._blocks(flat)]).reshape(batch + (self.n + 1, 4, 4))
        _, _, post, R_tip, p_tip = self._frames(flat, keep=False)
        N = R_tip.shape[0]
        out = np.zeros((N, self.n + 1, 4, 4))
        out[:, :, 3, 3] = 1.0
        for i, (R, p) in enumerate(post):
            out[:, i, :3, :3] = R if self._C_is_eye[i] else (R.reshape(N * 3, 3) @ self._C[i].T).reshape(N, 3, 3)
            out[:, i, :3, 3] = p
        out[:, self.n, :3, :3] = R_tip
        out[:, self.n, :3, 3] = p_tip
        return out.reshape(batch + (self.n + 1, 4, 4))


def _rotation_z_to(axis: np.ndarray) -> np.ndarray:
    """A rotation taking the z axis onto unit vector ``axis``. (3,) -> (3, 3)."""
    z = np.array([0.0, 0.0, 1.0])
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    if np.allclose(a, z, atol=1e-15):
        return np.eye(3)
    if np.allclose(a, -z, atol=1e-15):
        return np.diag([1.0, -1.0, -1.0])
    v = np.cross(z, a)
    return matrix_from_axis_angle(v, np.arctan2(np.linalg.norm(v), z @ a))


class WholeBodyKinematics:
    """The arm on a planar holonomic base: ``world2nozzle(base_xyyaw, q)`` and its Jacobian.

    Parameters
    ----------
    arm : ArmKinematics
    base2arm : ndarray, shape (4, 4)
        The mount (``RobotModel.base2arm``).
    """

    def __init__(self, arm: ArmKinematics, base2arm: np.ndarray) -> None:
        self.arm = arm
        self.base2arm = np.asarray(base2arm, dtype=np.float64)

    @classmethod
    def from_model(cls, model: RobotModel) -> WholeBodyKinematics:
        return cls(ArmKinematics.from_model(model), model.base2arm)

    def world2arm(self, base_xyyaw: np.ndarray) -> np.ndarray:
        """Pose of the arm base in the world. (..., 3) -> (..., 4, 4)."""
        b = np.asarray(base_xyyaw, dtype=np.float64)
        if b.shape[-1:] != (3,):
            raise ValueError(f"base_xyyaw must have shape (..., 3), got {b.shape}")
        Rz = matrix_from_yaw(b[..., 2])
        T = np.zeros(b.shape[:-1] + (4, 4))
        T[..., :3, :3] = Rz @ self.base2arm[:3, :3]
        T[..., :3, 3] = Rz @ self.base2arm[:3, 3]
        T[..., 0, 3] += b[..., 0]
        T[..., 1, 3] += b[..., 1]
        T[..., 3, 3] = 1.0
        return T

    def world2nozzle(self, base_xyyaw: np.ndarray, q: np.ndarray) -> np.ndarray:
        """Nozzle pose in the world.

        Parameters
        ----------
        base_xyyaw : array-like, shape (..., 3)
            Base pose ``(x, y, yaw)`` in the world, m and rad.
        q : array-like, shape (..., n)
            Arm joint positions, rad (batch axes broadcast with ``base_xyyaw``'s).

        Returns
        -------
        world2nozzle : ndarray, shape (..., 4, 4)
        """
        return self.world2arm(base_xyyaw) @ self.arm.fk(q)

    def world2nozzle_jacobian(self, base_xyyaw: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Nozzle pose and its geometric Jacobian w.r.t. ``(x, y, yaw, q_1 .. q_n)``.

        Returns
        -------
        world2nozzle : ndarray, shape (..., 4, 4)
        J : ndarray, shape (..., 6, 3 + n)
            Rows ``[v; w]`` of the nozzle in the world frame; columns ``x, y, yaw, q_1 .. q_n``
            (``x``, ``y`` in the world frame, ``yaw`` about world z through the base origin).
        """
        W2A = self.world2arm(base_xyyaw)
        A2N, J_arm = self.arm.fk_jacobian(q)
        W2N = W2A @ A2N
        R = W2A[..., :3, :3]
        batch = W2N.shape[:-2]
        J = np.zeros(batch + (6, 3 + self.arm.n))
        J[..., 0, 0] = 1.0
        J[..., 1, 1] = 1.0
        b = np.asarray(base_xyyaw, dtype=np.float64)
        # d p / d yaw = e_z x (p - p_base), p_base = (x, y, 0)
        J[..., 0, 2] = -(W2N[..., 1, 3] - b[..., 1])
        J[..., 1, 2] = W2N[..., 0, 3] - b[..., 0]
        J[..., 5, 2] = 1.0
        J[..., :3, 3:] = R @ J_arm[..., :3, :]
        J[..., 3:, 3:] = R @ J_arm[..., 3:, :]
        return W2N, J
