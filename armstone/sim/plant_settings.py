"""The simulated drive's and arm servo's tunables (:class:`DriveLayout`, :class:`DriveLag`,
:class:`ServoParams`, :class:`JitterParams`) and the drive's plain parameters (:class:`DriveParams`),
apart from the plant's builder so the simulate stage's config loads without pybullet's side."""

from __future__ import annotations

from dataclasses import dataclass

from armstone.settings import check_settings, setting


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
