"""The pybullet boundary: the assembled robot URDF in a DIRECT-mode world.

Everything pybullet-specific lives here: the client, body and joint indices, the xyzw quaternion
order, and the base link's inertial frame. The rest of armstone.sim speaks numpy, ``(x, y, yaw)``
base poses and ``(w, x, y, z)`` quaternions.

The base is kinematic: the body is loaded with a fixed root and the root is placed each step with
``resetBasePositionAndOrientation`` from the pose the base drive model integrated (about 40 k steps
a second, api-notes; a dynamic base is four times slower and adds nothing the wheel model does not
already decide). pybullet places a body by its root link's *inertial* frame, so the URDF frame is
composed with the inverse of that offset here. The arm's joints are position servos with a velocity
feed-forward: the xArm's velocity mode integrates the commanded speed into a setpoint in firmware,
and a servo tracks the setpoint without the drift that pure velocity motors show under gravity.
"""

from __future__ import annotations

import contextlib
import math
import os
import sys
from collections.abc import Iterator
from functools import partial
from pathlib import Path

import numpy as np


@contextlib.contextmanager
def _quiet_stdout() -> Iterator[None]:
    """Silence file descriptor 1 (C-level prints) for the duration."""
    sys.stdout.flush()
    saved = os.dup(1)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        yield
    finally:
        import ctypes

        ctypes.CDLL(None).fflush(None)  # C stdio buffers what it printed; drop it before fd 1 comes back
        os.dup2(saved, 1)
        os.close(saved)
        os.close(devnull)


class PybulletRobot:
    """One robot in its own DIRECT-mode pybullet client.

    Parameters
    ----------
    urdf_path : str or Path
        The assembled URDF (root link = the mobile base).
    joint_names : list of str
        The arm's movable joints, in order.
    nozzle_link : str
        The tool link whose frame is the nozzle tip.
    time_step_s : float
        Physics step = servo period.
    solver_iterations : int
        pybullet's constraint-solver iterations per step.
    joint_max_force_nm : ndarray, shape (n,)
        Servo torque limits.
    gravity_mps2 : float
        Magnitude of gravity along world -z.
    """

    def __init__(
        self,
        urdf_path: str | Path,
        joint_names: list[str],
        nozzle_link: str,
        *,
        time_step_s: float,
        solver_iterations: int,
        joint_max_force_nm: np.ndarray,
        gravity_mps2: float,
    ) -> None:
        with _quiet_stdout():  # pybullet's C code prints its build time and argv on import and connect
            import pybullet
            from pybullet_utils.bullet_client import BulletClient

            self._pb = pybullet
            self.client = BulletClient(connection_mode=pybullet.DIRECT)
        c = self.client
        c.setGravity(0.0, 0.0, -gravity_mps2)
        c.setTimeStep(time_step_s)
        c.setPhysicsEngineParameter(numSolverIterations=int(solver_iterations))
        urdf_path = Path(urdf_path)
        self.body = c.loadURDF(str(urdf_path), useFixedBase=True)
        names: dict[str, int] = {}
        links: dict[str, int] = {c.getBodyInfo(self.body)[0].decode(): -1}
        for j in range(c.getNumJoints(self.body)):
            info = c.getJointInfo(self.body, j)
            names[info[1].decode()] = j
            links[info[12].decode()] = j
        missing = [n for n in joint_names if n not in names]
        if missing:
            raise ValueError(f"{urdf_path}: no joint named {missing}; joints are {sorted(names)}")
        if nozzle_link not in links:
            raise ValueError(f"{urdf_path}: no link named {nozzle_link!r}; links are {sorted(links)}")
        self.joint_ids = [names[n] for n in joint_names]
        self.nozzle_id = links[nozzle_link]
        self.n = len(self.joint_ids)
        self.max_force = [float(f) for f in np.broadcast_to(joint_max_force_nm, (self.n,))]
        # The plant's only bodies are this robot and, later, beads; self-collision is not simulated
        # (the planner and the controller keep the arm clear), so contact detection is off.
        for link in range(-1, c.getNumJoints(self.body)):
            c.setCollisionFilterGroupMask(self.body, link, 0, 0)
            c.changeDynamics(self.body, link, linearDamping=0.0, angularDamping=0.0)
        dyn = c.getDynamicsInfo(self.body, -1)
        # base2inertial: the root's inertial frame in its URDF frame.
        self._inertial_pos = np.asarray(dyn[3], dtype=np.float64)
        self._inertial_orn = tuple(dyn[4])
        self._ip = tuple(float(v) for v in dyn[3])
        self._gains = [1.0] * self.n
        # The per-tick calls, bound once to this client (BulletClient's attribute lookup builds a
        # new partial on every call, a quarter of the plant's time in a profile).
        cid = c._client
        pb = pybullet
        self._reset_base = partial(pb.resetBasePositionAndOrientation, self.body, physicsClientId=cid)
        self._motors = partial(pb.setJointMotorControlArray, self.body, self.joint_ids, pb.POSITION_CONTROL,
                               forces=self.max_force, positionGains=self._gains, velocityGains=self._gains,
                               physicsClientId=cid)
        self._step = partial(pb.stepSimulation, physicsClientId=cid)
        self._joint_states = partial(pb.getJointStates, self.body, self.joint_ids, physicsClientId=cid)
        self._link_state = partial(pb.getLinkState, self.body, self.nozzle_id, computeForwardKinematics=1,
                                   physicsClientId=cid)

    # ------------------------------------------------------------------ setting the state
    def set_base_pose(self, xyyaw: np.ndarray) -> None:
        """Place the base's URDF frame at ``(x, y, yaw)`` on the floor."""
        x, y, th = xyyaw[0], xyyaw[1], xyyaw[2]
        c, s = math.cos(th), math.sin(th)
        ip = self._ip
        pos = (x + c * ip[0] - s * ip[1], y + s * ip[0] + c * ip[1], ip[2])
        # world2inertial rotation = Rz(yaw) * base2inertial rotation (xyzw, Hamilton product).
        sz, cz = math.sin(0.5 * th), math.cos(0.5 * th)
        bx, by, bz, bw = self._inertial_orn
        orn = (cz * bx - sz * by, cz * by + sz * bx, cz * bz + sz * bw, cz * bw - sz * bz)
        self._reset_base(pos, orn)

    def reset_joints(self, q: np.ndarray) -> None:
        """Teleport the arm to ``q`` (rad), at rest; the servos hold it there."""
        for j, qj in zip(self.joint_ids, q):
            self.client.resetJointState(self.body, j, float(qj), 0.0)
        self.command_joints(q, np.zeros(self.n))

    def command_joints(self, q_setpoint: np.ndarray, qd_feedforward: np.ndarray) -> None:
        """Servo setpoints (rad) and speed feed-forward (rad/s) for the next step."""
        if not isinstance(q_setpoint, list):
            q_setpoint = [float(v) for v in q_setpoint]
        if not isinstance(qd_feedforward, list):
            qd_feedforward = [float(v) for v in qd_feedforward]
        self._motors(targetPositions=q_setpoint, targetVelocities=qd_feedforward)

    def step(self) -> None:
        """One physics step."""
        self._step()

    # ------------------------------------------------------------------ reading the state
    def joint_positions(self) -> np.ndarray:
        """Arm joint positions, rad. Shape (n,)."""
        return np.array([s[0] for s in self._joint_states()])

    def nozzle_pose(self) -> np.ndarray:
        """``world2nozzle`` as ``(x, y, z, qw, qx, qy, qz)``. Shape (7,)."""
        return np.array(self.nozzle_pose_list())

    def nozzle_pose_list(self) -> list[float]:
        """:meth:`nozzle_pose` as a list of 7 floats (the plant's per-tick path)."""
        st = self._link_state()
        p, q = st[4], st[5]
        return [p[0], p[1], p[2], q[3], q[0], q[1], q[2]]

    def link_pose(self, link_id: int) -> np.ndarray:
        """URDF frame of any link (``-1``: the root) as ``(x, y, z, qw, qx, qy, qz)``."""
        if link_id == -1:
            pos, orn = self.client.getBasePositionAndOrientation(self.body)
            inv_p, inv_o = self.client.invertTransform(tuple(self._inertial_pos), self._inertial_orn)
            pos, orn = self.client.multiplyTransforms(pos, orn, inv_p, inv_o)
        else:
            st = self.client.getLinkState(self.body, link_id, computeForwardKinematics=1)
            pos, orn = st[4], st[5]
        return np.array([pos[0], pos[1], pos[2], orn[3], orn[0], orn[1], orn[2]])

    def close(self) -> None:
        """Disconnect the client (idempotent)."""
        if getattr(self, "client", None) is not None:
            try:
                self.client.disconnect()
            finally:
                self.client = None

    def __enter__(self) -> PybulletRobot:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
