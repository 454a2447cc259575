"""armstone.robot: the assembled robot model, its kinematics, IK and self-collision.

Light to import: nothing loads before first use (numpy then); placo, pinocchio and trimesh load
inside the functions that use them.

- :class:`RobotModel` (``robot.json`` beside ``robot.urdf``), :func:`assemble_robot`;
- :class:`ArmKinematics` (batched ``arm2nozzle`` FK and Jacobian), :class:`WholeBodyKinematics`
  (``world2nozzle(base_xyyaw, q)`` and its 6x9 Jacobian);
- :class:`NozzleIK` (placo: nozzle position and axis, yaw free, joint limits, self-collision);
- :mod:`armstone.robot.rotations` (wxyz quaternions and transforms).
"""

from __future__ import annotations

from typing import Any

__all__ = ["ArmKinematics", "WholeBodyKinematics", "RobotModel", "assemble_robot", "NozzleIK", "IKResult"]


def __getattr__(name: str) -> Any:
    if name in ("ArmKinematics", "WholeBodyKinematics"):
        from armstone.robot import kinematics

        return getattr(kinematics, name)
    if name == "RobotModel":
        from armstone.robot.model import RobotModel

        return RobotModel
    if name == "assemble_robot":
        from armstone.robot.assemble import assemble_robot

        return assemble_robot
    if name in ("NozzleIK", "IKResult"):
        from armstone.robot import ik

        return getattr(ik, name)
    raise AttributeError(f"module 'armstone.robot' has no attribute {name!r}")
