"""The simulated Armstone: pybullet robot + base drive + arm velocity interface + error sources.

One :meth:`Plant.step` is one 100 Hz tick (the arm interface's rate, paper Sec. III-C): the base
drive (its own 50 Hz controller inside) turns the commanded body velocity into the velocity the
base moves with, the base pose is integrated and placed, the arm interface integrates the commanded
joint speeds into servo setpoints (clipped to the joint limits, as the xArm firmware does) plus the
low-speed jitter, pybullet steps, and the true state is read back with the sag added to the nozzle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from armstone.sim.arm_errors import JointJitter
from armstone.sim.plant_settings import ArmSag
from armstone.sim.base_drive import HolonomicBase, integrate_se2
from armstone.sim.pybullet_robot import PybulletRobot


@dataclass
class PlantState:
    """The truth after a step.

    Attributes
    ----------
    base_xyyaw : ndarray, shape (3,)
        True base pose in the world.
    base_vel : ndarray, shape (3,)
        Body velocity rendered during the step (base frame).
    odom_vel : ndarray, shape (3,)
        Body velocity the wheel encoders reported during the step.
    q : ndarray, shape (n,)
        Joint positions (encoders), rad.
    ee : ndarray, shape (7,)
        True nozzle pose ``(x, y, z, qw, qx, qy, qz)`` with the sag.
    limit_hit : bool
        A joint setpoint was clipped at a joint limit during the step.
    """

    base_xyyaw: np.ndarray
    base_vel: np.ndarray
    odom_vel: np.ndarray
    q: np.ndarray
    ee: np.ndarray
    limit_hit: bool


class Plant:
    """The closed loop's plant.

    Parameters
    ----------
    robot : PybulletRobot
    base : HolonomicBase
    jitter : JointJitter
    sag : ArmSag
    base2arm : ndarray, shape (4, 4)
        The arm's mount in the base frame (for the sag's stretch).
    q_lower, q_upper : ndarray, shape (n,)
        Joint limits, rad.
    qd_max : ndarray, shape (n,)
        Joint speed limits, rad/s: commands beyond them are clipped, as the firmware does.
    dt_s : float
        Tick length.
    """

    def __init__(
        self,
        robot: PybulletRobot,
        base: HolonomicBase,
        jitter: JointJitter,
        sag: ArmSag,
        base2arm: np.ndarray,
        q_lower: np.ndarray,
        q_upper: np.ndarray,
        qd_max: np.ndarray,
        dt_s: float,
    ) -> None:
        self.robot = robot
        self.base = base
        self.jitter = jitter
        self.sag = sag
        self.arm_xy = np.asarray(base2arm, dtype=np.float64)[:2, 3].copy()
        self._arm_xy = (float(self.arm_xy[0]), float(self.arm_xy[1]))
        self.q_lower = np.asarray(q_lower, dtype=np.float64)
        self.q_upper = np.asarray(q_upper, dtype=np.float64)
        self.qd_max = np.asarray(qd_max, dtype=np.float64)
        self.dt = dt_s
        self.t = 0.0
        self._t0 = 0.0
        self._k = 0
        self._pose = (0.0, 0.0, 0.0)
        self._sp = [0.0] * robot.n
        self._lo, self._hi, self._vmax = self.q_lower.tolist(), self.q_upper.tolist(), self.qd_max.tolist()

    def reset(self, t_s: float, base_xyyaw: np.ndarray, q: np.ndarray) -> PlantState:
        """Place the robot at rest at ``base_xyyaw`` with the arm at ``q``; return the state."""
        self.t = self._t0 = float(t_s)
        self._k = 0
        self.base.reset()
        self._pose = tuple(float(v) for v in base_xyyaw)
        self._sp = np.clip(np.asarray(q, dtype=np.float64), self.q_lower, self.q_upper).tolist()
        self.robot.set_base_pose(self._pose)
        start = np.clip(self.q_setpoint + self.jitter.step(np.zeros(self.robot.n)), self.q_lower, self.q_upper)
        self.robot.reset_joints(start)
        return self._read((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), False)

    def step(self, u_cmd: np.ndarray) -> PlantState:
        """Apply ``u_cmd = (v_x, v_y, omega, qd_1 .. qd_n)`` for one tick; return the new truth."""
        u = u_cmd.tolist()
        dt = self.dt
        v_true, v_odom = self.base.step(self.t, u, dt)
        self._pose = integrate_se2(*self._pose, *v_true, dt)
        self.robot.set_base_pose(self._pose)
        # The arm's velocity interface on plain floats: six joints, a hundred times a second.
        sp, lo, hi, vmax = self._sp, self._lo, self._hi, self._vmax
        qd = []
        limit_hit = False
        for i in range(len(sp)):
            v, m = u[3 + i], vmax[i]
            v = m if v > m else (-m if v < -m else v)
            x = sp[i] + v * dt
            if x > hi[i]:
                x, limit_hit = hi[i], True
            elif x < lo[i]:
                x, limit_hit = lo[i], True
            sp[i] = x
            qd.append(v)
        offset = self.jitter.step_list(qd)
        # The jitter moves the joint about its setpoint, never past its limit.
        self.robot.command_joints([min(max(sp[i] + offset[i], lo[i]), hi[i]) for i in range(len(sp))], qd)
        self.robot.step()
        # Tick k is at t0 + k dt exactly (a running sum drifts by ~1e-8 s over a 30-minute layer).
        self._k += 1
        self.t = self._k * self.dt + self._t0
        return self._read(v_true, v_odom, limit_hit)

    def displace_base(self, dx_m: float, dy_m: float) -> None:
        """Move the true base by ``(dx_m, dy_m)`` in the world, unseen by the wheels (a slip burst,
        :mod:`armstone.sim.faults`); the next :meth:`step` starts from there."""
        x, y, th = self._pose
        self._pose = (x + float(dx_m), y + float(dy_m), th)
        self.robot.set_base_pose(self._pose)

    def current_state(self) -> PlantState:
        """The truth now, without stepping (velocities zero): where a resumed loop starts."""
        return self._read((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), False)

    @property
    def q_setpoint(self) -> np.ndarray:
        """The arm interface's joint setpoints (the integrated commands, clipped at the limits), rad."""
        return np.array(self._sp)

    @property
    def base_xyyaw(self) -> np.ndarray:
        """True base pose, shape (3,)."""
        return np.array(self._pose)

    def _read(self, v_true: tuple, v_odom: tuple, limit_hit: bool) -> PlantState:
        q = self.robot.joint_positions()
        ee = self.robot.nozzle_pose_list()
        if self.sag.enabled:
            x, y, th = self._pose
            c, s = math.cos(th), math.sin(th)
            mx, my = self._arm_xy
            ee = self.sag.apply_floats(x + c * mx - s * my, y + s * mx + c * my, ee)
        return PlantState(np.array(self._pose), np.array(v_true), np.array(v_odom), q, np.array(ee), limit_hit)

    def close(self) -> None:
        self.robot.close()
