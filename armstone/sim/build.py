"""Assemble a :class:`~armstone.sim.plant.Plant` and a localisation source from plain parameters.

The ``simulate`` stage's config blocks are derived from the dataclasses here (or map one to one onto them); tests build them
directly. Every random stream of a layer comes from one :class:`numpy.random.SeedSequence` made
from ``(seed, layer)``, so a layer's draws do not depend on which layers ran before it (a resumed
run gives the same bytes as an uninterrupted one).
"""

from __future__ import annotations

import numpy as np

from armstone.robot.model import RobotModel
from armstone.sim.arm_errors import JointJitter
from armstone.sim.base_drive import HolonomicBase, MecanumGeometry
from armstone.sim.plant import Plant
from armstone.sim.plant_settings import ArmSag, BreakawayFriction, DriveParams, JitterParams, ServoParams, WheelSlip
from armstone.sim.pybullet_robot import PybulletRobot


def layer_streams(seed: int, layer: int, n: int = 3) -> list[np.random.Generator]:
    """``n`` independent generators for layer ``layer`` of a run seeded with ``seed``."""
    children = np.random.SeedSequence(entropy=int(seed), spawn_key=(int(layer),)).spawn(n)
    return [np.random.default_rng(c) for c in children]


def build_plant(
    model: RobotModel,
    drive: DriveParams,
    servo: ServoParams,
    friction: BreakawayFriction,
    slip: WheelSlip,
    sag: ArmSag,
    jitter: JitterParams,
    rng_drive: np.random.Generator,
    rng_jitter: np.random.Generator,
) -> Plant:
    """The simulated robot, its base at the origin and its arm at home until reset.

    Raises
    ------
    ValueError
        If the model's URDF lacks a joint or the nozzle link the model names.
    """
    dt = 1.0 / servo.rate_hz
    if len(jitter.amplitude_rad) != model.n_joints:
        raise ValueError(f"jitter.amplitude_rad needs {model.n_joints} entries, got {len(jitter.amplitude_rad)}")
    robot = PybulletRobot(
        model.urdf_path, model.joint_names, model.nozzle_link, time_step_s=dt,
        solver_iterations=servo.solver_iterations, joint_max_force_nm=np.full(model.n_joints, servo.max_torque_nm),
        gravity_mps2=servo.gravity_mps2,
    )
    base = HolonomicBase(
        MecanumGeometry(drive.wheel_radius_m, drive.half_length_m, drive.half_width_m),
        friction, slip, rate_hz=drive.rate_hz, response_time_s=drive.response_time_s,
        v_max_mps=model.base_v_max_mps, omega_max_radps=model.base_omega_max_radps, rng=rng_drive,
    )
    jit = JointJitter(jitter.enabled, np.asarray(jitter.amplitude_rad), jitter.frequency_hz, jitter.damping,
                      jitter.fade_speed_radps, dt, rng_jitter)
    return Plant(robot, base, jit, sag, model.base2arm, model.q_lower, model.q_upper, model.qd_max, dt)
