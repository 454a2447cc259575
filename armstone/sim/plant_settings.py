"""The simulated plant's tunables: the drive (:class:`DriveLayout`, :class:`DriveLag`, the plain
:class:`DriveParams`), the wheels (:class:`BreakawayFriction`, :class:`WheelSlip`), the arm's servo,
jitter and sag (:class:`ServoParams`, :class:`JitterParams`, :class:`ArmSag`).

Apart from the plant (:mod:`~armstone.sim.base_drive`, :mod:`~armstone.sim.arm_errors`,
:mod:`~armstone.sim.build`) so the simulate stage's config loads without it, and without numpy: a
warm no-op never imports numpy (``armstone.pipeline.artifact``)."""

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

from armstone.settings import check_settings, setting

if TYPE_CHECKING:
    import numpy as np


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


@dataclass(frozen=True)
class BreakawayFriction:
    """Breakaway friction of the wheels (paper Sec. II-C: slow steady motion from standstill is hard).

    See the module doc; disabled means wheels never stick."""

    enabled: bool = setting(True, doc="simulate it")
    breakaway_speed_mps: float = setting(0.015, unit="m/s", ge=0, doc="commanded wheel surface speed a wheel at rest needs to start, m/s (chosen here: half the 3 cm/s print speed; the paper gives no figure)")
    stop_speed_mps: float = setting(0.005, unit="m/s", ge=0, doc="a moving wheel commanded below this sticks, m/s (chosen here: a third of the breakaway speed, the usual static/kinetic hysteresis)")

    def __post_init__(self) -> None:
        check_settings(self)


@dataclass(frozen=True)
class WheelSlip:
    """Wheel slip: why wheel odometry drifts (paper Sec. VI-B).

    Slip between wheel and floor: per-layer scale error (std) and speed-proportional noise."""

    enabled: bool = setting(True, doc="simulate it")
    scale_std: float = setting(0.02, ge=0, doc="std of a per-layer scale error of the motion on each axis (chosen here: 2 %, typical of mecanum odometry on a hard floor)")
    noise_std: float = setting(0.05, ge=0, doc="std of random slip per tick as a fraction of the motion (chosen here)")

    def __post_init__(self) -> None:
        check_settings(self)


@dataclass(frozen=True)
class ArmSag:
    """The end effector is lower, and tilted, at full arm stretch (paper Sec. V: about 4 mm lower).

    Drop and tilt of the nozzle growing with the arm's horizontal stretch: with ``f = clip((rho - near_m) / (far_m - near_m), 0, 1)``, ``rho`` the horizontal distance from
    the arm's base axis to the nozzle (the load moment is linear in it), the nozzle is
    ``max_drop_m * f`` lower and its frame is turned by ``max_tilt_rad * f`` about the horizontal
    axis ``z x u`` (``u`` the unit stretch direction), the turn that lowers what lies ahead along
    ``u``: the base pitching toward the stretch.
    """

    enabled: bool = setting(True, doc="simulate it")
    max_drop_m: float = setting(0.004, unit="m", ge=0, doc="drop at full stretch, m (paper Sec. V)")
    near_m: float = setting(0.25, unit="m", ge=0, doc="horizontal nozzle distance from the arm's base axis with no drop, m (chosen here: the closest floor point with RI >= 0.4 ahead of the base's front face for configs/robot/armstone.yaml, whose arm axis is 0.225 m behind that face; 0.2 before issue 13's mount)")
    far_m: float = setting(0.75, unit="m", gt=0, doc="horizontal distance of full stretch, m (chosen here: the farthest floor point the mount reaches, 0.72 m with RI >= 0.4 in the 5 cm map)")
    max_tilt_rad: float = setting(0.005, unit="rad", ge=0, doc="tilt of the nozzle at full stretch about the horizontal axis across the stretch, rad: the base pitching toward the arm's load (chosen here: the 4 mm drop over the 0.6 m from the front wheel axle, x = 0.3215 m in the authors' as_description/robots/as.generated.urdf, to the nozzle at full stretch is 6.7 mrad of pitch if it all came from the base; part of it is the arm's own flex, so 5 mrad)")

    def __post_init__(self) -> None:
        check_settings(self)

    def _fraction(self, world2arm_xy: "np.ndarray", nozzle_xy: "np.ndarray") -> tuple[float, float, float]:
        dx, dy = float(nozzle_xy[0] - world2arm_xy[0]), float(nozzle_xy[1] - world2arm_xy[1])
        rho = math.hypot(dx, dy)
        frac = min(max((rho - self.near_m) / (self.far_m - self.near_m), 0.0), 1.0)
        return frac, dx, dy

    def drop_m(self, world2arm_xy: "np.ndarray", nozzle_xy: "np.ndarray") -> float:
        """Drop (a negative z offset), m, for the arm base at ``world2arm_xy`` (2,) and the nozzle
        at ``nozzle_xy`` (2,), both in the world."""
        if not self.enabled or self.max_drop_m == 0.0:
            return 0.0
        return -self.max_drop_m * self._fraction(world2arm_xy, nozzle_xy)[0]

    def tilt(self, world2arm_xy: "np.ndarray", nozzle_xy: "np.ndarray") -> "tuple[np.ndarray, float]":
        """Axis (3,) and angle, rad, of the nozzle's tilt (a world-frame rotation); angle 0 when off."""
        import numpy as np  # here, not at the top: the ``errors.sag`` config loads without numpy

        if not self.enabled or self.max_tilt_rad == 0.0:
            return np.array([1.0, 0.0, 0.0]), 0.0
        frac, dx, dy = self._fraction(world2arm_xy, nozzle_xy)
        rho = math.hypot(dx, dy)
        if rho < 1e-9:
            return np.array([1.0, 0.0, 0.0]), 0.0
        return np.array([-dy / rho, dx / rho, 0.0]), self.max_tilt_rad * frac

    def apply(self, world2arm_xy: "np.ndarray", nozzle_pose: "np.ndarray") -> "np.ndarray":
        """The sagged nozzle pose ``(x, y, z, qw, qx, qy, qz)`` (7,) of a true one: dropped and tilted."""
        import numpy as np

        if not self.enabled:
            return np.array(nozzle_pose, dtype=np.float64)
        return np.array(self.apply_floats(float(world2arm_xy[0]), float(world2arm_xy[1]),
                                          [float(v) for v in nozzle_pose]))

    def apply_floats(self, arm_x: float, arm_y: float, pose: list[float]) -> list[float]:
        """:meth:`apply` on plain floats (the plant's per-tick path), the same arithmetic in the same
        order: ``pose`` (7 floats) sagged, a new list; the arm base at ``(arm_x, arm_y)``."""
        out = list(pose)
        if not self.enabled:
            return out
        dx, dy = out[0] - arm_x, out[1] - arm_y
        rho = math.hypot(dx, dy)
        frac = min(max((rho - self.near_m) / (self.far_m - self.near_m), 0.0), 1.0)
        out[2] += -self.max_drop_m * frac if self.max_drop_m != 0.0 else 0.0
        if self.max_tilt_rad == 0.0 or rho < 1e-9:
            return out
        angle = self.max_tilt_rad * frac
        if angle != 0.0:
            # turn = (cos h, sin h * axis), axis = (-dy / rho, dx / rho, 0); then turn * q (Hamilton).
            h = 0.5 * angle
            sh = math.sin(h)
            aw, ax, ay, az = math.cos(h), sh * (-dy / rho), sh * (dx / rho), sh * 0.0
            bw, bx, by, bz = out[3], out[4], out[5], out[6]
            out[3] = aw * bw - ax * bx - ay * by - az * bz
            out[4] = aw * bx + ax * bw + ay * bz - az * by
            out[5] = aw * by - ax * bz + ay * bw + az * bx
            out[6] = aw * bz + ax * by - ay * bx + az * bw
        return out
