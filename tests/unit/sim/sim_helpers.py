"""Shared pieces of the sim tests: the committed robot, a straight print line, a plant factory and a
differential-IK controller (the stand-in for the MPC in plant tests; it lives here, not in armstone).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from armstone.robot import RobotModel, WholeBodyKinematics
from armstone.robot.rotations import matrix_from_quat_wxyz
from armstone.sim.arm_errors import JointJitter
from armstone.sim.base_drive import HolonomicBase, MecanumGeometry
from armstone.sim.plant_settings import ArmSag, BreakawayFriction, WheelSlip
from armstone.sim.plant import Plant
from armstone.sim.pybullet_robot import PybulletRobot
from armstone.sim.timeline import LayerTimeline, sample_timeline, tick_times

ROOT = Path(__file__).resolve().parents[3]
ROBOT_JSON = ROOT / "tests" / "data" / "armstone_robot" / "robot.json"
DOWN = np.array([0.0, 1.0, 0.0, 0.0])  # nozzle z along world -z: 180 deg about x


def load_robot() -> RobotModel:
    return RobotModel.load(ROBOT_JSON)


def make_plant(model: RobotModel, rng: np.random.Generator, *, friction: bool = False, sag: bool = False,
               jitter: bool = False, slip: bool = False, response_time_s: float = 0.0,
               jitter_amplitude_rad: float = 8e-4, dt_s: float = 0.01) -> Plant:
    robot = PybulletRobot(model.urdf_path, model.joint_names, model.nozzle_link, time_step_s=dt_s,
                          solver_iterations=10, joint_max_force_nm=np.full(6, 200.0), gravity_mps2=9.81)
    base = HolonomicBase(
        MecanumGeometry(0.076, 0.3, 0.27),
        BreakawayFriction(friction, 0.015, 0.005),
        WheelSlip(slip, 0.02, 0.05),
        rate_hz=50.0, response_time_s=response_time_s, v_max_mps=model.base_v_max_mps,
        omega_max_radps=model.base_omega_max_radps, rng=rng,
    )
    amp = np.array([0.2, 1.0, 1.0, 0.2, 1.0, 0.2]) * jitter_amplitude_rad
    jit = JointJitter(jitter, amp, 3.0, 0.3, 0.2, dt_s, rng)
    return Plant(robot, base, jit, ArmSag(sag, 0.004, 0.35, 0.75, max_tilt_rad=0.0), model.base2arm, model.q_lower, model.q_upper,
                 model.qd_max, dt_s)


def straight_line(duration_s: float = 8.0, speed_mps: float = 0.03, dt_s: float = 0.01, base_speed_mps: float | None = None):
    """A line printed along world +y at x = 0.85 m, z = 0.02 m, the base following at x = 0.

    Returns the timeline and the raw arrays (layer_t, xyz, quat, s, extruding, base_t, base_xyyaw).
    """
    n = int(duration_s / 0.1) + 1
    lt = np.linspace(0.0, duration_s, n)
    s = speed_mps * lt
    xyz = np.column_stack([np.full(n, 0.85), -0.1 + s, np.full(n, 0.02)])
    quat = np.tile(DOWN, (n, 1))
    extr = np.ones(n, dtype=bool)
    vb = speed_mps if base_speed_mps is None else base_speed_mps
    base = np.column_stack([np.zeros(n), -0.1 + vb * lt, np.zeros(n)])
    t = tick_times(duration_s, dt_s)
    r = np.column_stack([np.full(n, 0.06), np.full(n, 0.06), np.full(n, 0.1)])
    tl = sample_timeline(t, lt, xyz, quat, s, extr, lt, base, lt, r, r)
    return tl, (lt, xyz, quat, s, extr, lt, base)


class DiffIKController:
    """Resolved-rate control: the base tracks its reference, the arm the nozzle reference.

    Base: world velocity = reference velocity + ``k_base`` x error, turned into body velocities.
    Arm: damped least squares on the whole-body Jacobian for the nozzle's velocity demand
    (reference velocity + ``k_ee`` x position error, ``k_rot`` x axis error) minus what the base
    motion already gives.
    """

    barrier_names: tuple[str, ...] = ()

    def __init__(self, kin: WholeBodyKinematics, timeline: LayerTimeline, k_ee: float = 8.0, k_rot: float = 4.0,
                 k_base: float = 1.0, damping: float = 1e-4) -> None:
        self.kin, self.tl = kin, timeline
        self.k_ee, self.k_rot, self.k_base, self.damping = k_ee, k_rot, k_base, damping
        self.dt = float(timeline.t_s[1] - timeline.t_s[0])
        self.p_dot = np.gradient(timeline.ee_ref[:, :3], self.dt, axis=0)
        self.b_dot = np.gradient(timeline.base_ref, self.dt, axis=0)
        self.updates = 0

    def reset(self, t: float, x: np.ndarray) -> None:
        self.updates = 0

    def update(self, t: float, x: np.ndarray) -> DiffIKController:
        self.updates += 1
        return self

    def last_iterations(self) -> int:
        return 1

    def last_barrier(self) -> np.ndarray:
        return np.zeros(0)

    def evaluate(self, t: float, x: np.ndarray) -> np.ndarray:
        i = min(int(round(t / self.dt)), len(self.tl.t_s) - 1)
        b, q = x[:3], x[3:]
        vb_w = self.b_dot[i] + self.k_base * (self.tl.base_ref[i] - b)
        c, s = np.cos(b[2]), np.sin(b[2])
        u_base = np.array([c * vb_w[0] + s * vb_w[1], -s * vb_w[0] + c * vb_w[1], vb_w[2]])
        T, J = self.kin.world2nozzle_jacobian(b, q)
        ref = self.tl.ee_ref[i]
        v = self.p_dot[i] + self.k_ee * (ref[:3] - T[:3, 3])
        z_des = matrix_from_quat_wxyz(ref[3:])[:, 2]
        w = self.k_rot * np.cross(T[:3, 2], z_des)
        demand = np.concatenate([v, w]) - J[:, :3] @ vb_w
        Ja = J[:, 3:]
        qd = np.linalg.solve(Ja.T @ Ja + self.damping * np.eye(6), Ja.T @ demand)
        return np.concatenate([u_base, qd])
