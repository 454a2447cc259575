"""Assemble a :class:`~armstone.sim.plant.Plant` and a localisation source from plain parameters.

The ``simulate`` stage's config blocks are derived from the dataclasses here (or map one to one onto them); tests build them
directly. Every random stream of a layer comes from one :class:`numpy.random.SeedSequence` made
from ``(seed, layer)``, so a layer's draws do not depend on which layers ran before it (a resumed
run gives the same bytes as an uninterrupted one).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armstone.robot.model import RobotModel
from armstone.settings import check_settings, setting
from armstone.sim.arm_errors import ArmSag, JointJitter
from armstone.sim.base_drive import BreakawayFriction, HolonomicBase, MecanumGeometry, WheelSlip
from armstone.sim.plant import Plant
from armstone.sim.pybullet_robot import PybulletRobot


@dataclass(frozen=True)
class DriveLayout:
    """The base's holonomic controller and wheels."""

    rate_hz: float = setting(50.0, unit="Hz", gt=0, doc="holonomic controller rate, Hz (paper Sec. III-C)")
    wheel_radius_m: float = setting(0.076, unit="m", gt=0, doc="mecanum wheel radius, m (chosen here: 152 mm wheels)")
    half_length_m: float = setting(0.3, unit="m", gt=0, doc="wheel contact from the centre along base x, m (chosen here: inside the 0.8 m footprint)")
    half_width_m: float = setting(0.26, unit="m", gt=0, doc="wheel contact from the centre along base y, m (chosen here: inside the 0.62 m footprint)")

    def __post_init__(self) -> None:
        check_settings(self)


@dataclass(frozen=True)
class DriveLag:
    """The wheels' speed response (the drive's speed loop), unmodelled by the MPC."""

    enabled: bool = setting(True, doc="simulate it")
    response_time_s: float = setting(0.05, unit="s", ge=0, doc="first-order time constant of each wheel's speed, s (chosen here: a VESC speed loop on a 91:1 geared EC45, paper Sec. III-A)")

    def __post_init__(self) -> None:
        check_settings(self)


@dataclass(frozen=True)
class DriveParams:
    """The base's drive: controller rate, wheel layout and speed response."""

    rate_hz: float
    wheel_radius_m: float
    half_length_m: float
    half_width_m: float
    response_time_s: float


@dataclass(frozen=True)
class ServoParams:
    """The arm's velocity interface and pybullet's servo; its rate is the plant's tick."""

    rate_hz: float = setting(100.0, unit="Hz", gt=0, doc="joint velocity commands a second = policy rate, Hz (paper Sec. III-B, III-C)")
    max_torque_nm: float = setting(50.0, gt=0, doc="servo torque limit per joint, N m (chosen here: above what the xArm6 needs to hold itself, so it never saturates while printing)")
    solver_iterations: int = setting(10, ge=1, doc="pybullet solver iterations per step (chosen here: setpoint tracking within 0.6 mrad, measured; 50 gives 0.5 mrad at 1.6x the cost)")
    gravity_mps2: float = setting(9.81, ge=0, doc="gravity, m/s^2")

    def __post_init__(self) -> None:
        check_settings(self)


@dataclass(frozen=True)
class JitterParams:
    """Low-speed joint jitter of the xArm firmware (paper Sec. V: 0.6 mm mean, 1.9 mm max EE error, base still).

    :class:`~armstone.sim.arm_errors.JointJitter` without its generator and tick."""

    enabled: bool = setting(True, doc="simulate it")
    amplitude_rad: list[float] = setting([2.9e-4, 1.45e-3, 1.45e-3, 2.9e-4, 1.45e-3, 2.9e-4], doc="stationary std of each joint's offset, rad (calibrated here with `benchmarks/bench_sim.py jitter` to the paper's EE figures, in the loop with the default delays as the paper measured them on the robot: 0.61 mm mean, 1.95 mm max; pitch joints 2, 3, 5 dominate: the oscillation is mostly vertical)")
    frequency_hz: float = setting(3.0, unit="Hz", gt=0, doc="natural frequency of the oscillation, Hz (chosen here: visible as a slow wobble on video)")
    damping: float = setting(0.3, gt=0, doc="damping ratio (chosen here)")
    fade_speed_radps: float = setting(0.2, unit="rad/s", gt=0, doc="joint speed at which the jitter has faded out, rad/s (chosen here: printing joint speeds stay below it)")

    def __post_init__(self) -> None:
        check_settings(self)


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
