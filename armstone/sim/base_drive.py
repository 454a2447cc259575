"""The mobile base as the plant renders it: a 50 Hz holonomic controller on four mecanum wheels.

The controller takes a commanded body velocity ``(v_x, v_y, omega)`` (base frame) at its own rate
(zero-order hold in between), clips it to the base's limits, and turns it into wheel speeds with
the mecanum inverse kinematics. Each wheel then has

- a first-order speed response (the motor drive's speed loop), time constant ``response_time_s``;
- breakaway friction: a wheel at rest stays at rest until its commanded surface speed exceeds
  ``breakaway_speed_mps``; a moving wheel whose command falls below ``stop_speed_mps`` sticks again.
  This is why slow, steady motion from standstill is hard (paper Sec. II-C);
- wheel slip: the floor moves the base by the wheels' motion times ``1 + scale error`` plus a
  speed-proportional random part, so wheel odometry drifts from the truth.

The rendered body velocity is what moves the base; the odometry velocity (from wheel speeds, slip
unseen) is what a wheel-odometry localisation integrates.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from armstone.sim.plant_settings import BreakawayFriction, WheelSlip


@dataclass(frozen=True)
class MecanumGeometry:
    """Wheel layout. ``half_length_m``/``half_width_m``: wheel contact points from the centre."""

    wheel_radius_m: float
    half_length_m: float
    half_width_m: float


class HolonomicBase:
    """Turns commanded body velocities into the velocity the base actually moves with.

    Parameters
    ----------
    geometry : MecanumGeometry
    friction : BreakawayFriction
    slip : WheelSlip
    rate_hz : float
        Rate of the holonomic controller (paper Sec. III-C: 50 Hz).
    response_time_s : float
        Time constant of each wheel's speed response; 0 renders the command at once.
    v_max_mps : ndarray, shape (2,)
        Body speed limits along base x and y.
    omega_max_radps : float
        Yaw-rate limit.
    rng : numpy.random.Generator
        Source of the slip draws.
    """

    def __init__(
        self,
        geometry: MecanumGeometry,
        friction: BreakawayFriction,
        slip: WheelSlip,
        rate_hz: float,
        response_time_s: float,
        v_max_mps: np.ndarray,
        omega_max_radps: float,
        rng: np.random.Generator,
    ) -> None:
        self.geometry = geometry
        self.friction = friction
        self.slip = slip
        self.period_s = 1.0 / rate_hz
        self.rate_hz = float(rate_hz)
        self.response_time_s = response_time_s
        self.v_max = (float(v_max_mps[0]), float(v_max_mps[1]))
        self.omega_max = float(omega_max_radps)
        self.rng = rng
        r = geometry.wheel_radius_m
        k = geometry.half_length_m + geometry.half_width_m
        # Wheel order: front-left, front-right, rear-left, rear-right; rows map (vx, vy, w) to
        # wheel surface speeds (rad/s times radius), the usual X-roller mecanum layout.
        self._ik = np.array([[1.0, -1.0, -k], [1.0, 1.0, k], [1.0, 1.0, -k], [1.0, -1.0, k]])
        self._fk = np.linalg.pinv(self._ik)
        self._fk_rows = [[float(v) for v in row] for row in self._fk]
        self._r = r
        if slip.enabled:
            self._scale = 1.0 + slip.scale_std * rng.standard_normal(3)
        else:
            self._scale = np.ones(3)
        self._scale_f = tuple(float(v) for v in self._scale)
        self._noise = float(slip.noise_std) if slip.enabled else 0.0
        self._xi: list[list[float]] = []
        self._k = 0
        self.reset()

    def reset(self) -> None:
        """Base at rest, wheels stuck, no command."""
        self._target = [0.0] * 4
        self._speed = [0.0] * 4
        self._stuck = [True] * 4
        self._slot: int | None = None
        self.command_body = np.zeros(3)

    @property
    def stuck(self) -> np.ndarray:
        """Which wheels are held by static friction. Shape (4,), bool."""
        return np.array(self._stuck)

    def step(self, t_s: float, u_body: np.ndarray, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
        """Advance the base drive by ``dt_s`` starting at time ``t_s``.

        Parameters
        ----------
        t_s : float
            Time at the start of the step, s. The controller samples ``u_body`` on the first step
            at or after each multiple of its period (the rule of ``armstone.sim.timeline.rate_ticks``).
        u_body : ndarray, shape (3,)
            Latest commanded ``(v_x, v_y, omega)``, base frame.
        dt_s : float
            Step length, s.

        Returns
        -------
        v_true : tuple of 3 float
            Body velocity the base moves with during the step (slip included).
        v_odom : tuple of 3 float
            Body velocity the wheel encoders report (slip unseen).
        """
        slot = math.floor(t_s * self.rate_hz + 1e-9)
        if slot != self._slot:
            self._slot = slot
            vx = min(max(float(u_body[0]), -self.v_max[0]), self.v_max[0])
            vy = min(max(float(u_body[1]), -self.v_max[1]), self.v_max[1])
            w = min(max(float(u_body[2]), -self.omega_max), self.omega_max)
            self.command_body = np.array([vx, vy, w])
            self._target = [float(v) for v in self._ik @ self.command_body]
        # Plain floats: four wheels a tick, 100 times a simulated second.
        fr = self.friction
        speed = self._speed
        a = 1.0 - math.exp(-dt_s / self.response_time_s) if self.response_time_s > 0.0 else 1.0
        for i in range(4):
            target = self._target[i]
            if fr.enabled:
                mag = abs(target)
                if self._stuck[i]:
                    if mag >= fr.breakaway_speed_mps:
                        self._stuck[i] = False
                elif mag < fr.stop_speed_mps:
                    self._stuck[i] = True
                if self._stuck[i]:
                    # A stuck wheel is held: it does not creep through its response.
                    speed[i] = 0.0
                    continue
            speed[i] += a * (target - speed[i])
        v_odom = tuple(r[0] * speed[0] + r[1] * speed[1] + r[2] * speed[2] + r[3] * speed[3] for r in self._fk_rows)
        sx, sy, sw = self._scale_f
        vx, vy, w = v_odom[0] * sx, v_odom[1] * sy, v_odom[2] * sw
        if self._noise > 0.0 and (speed[0] or speed[1] or speed[2] or speed[3]):
            # Slip noise on each axis in proportion to the motion on it (none at rest); drawn in
            # blocks of a second of ticks.
            if self._k >= len(self._xi):
                self._xi = self.rng.standard_normal((100, 3)).tolist()
                self._k = 0
            nx, ny, nw = self._xi[self._k]
            self._k += 1
            vx += self._noise * abs(v_odom[0]) * nx
            vy += self._noise * abs(v_odom[1]) * ny
            w += self._noise * abs(v_odom[2]) * nw
        return (vx, vy, w), v_odom


def integrate_se2(x: float, y: float, th: float, vx: float, vy: float, w: float, dt_s: float) -> tuple[float, float, float]:
    """:func:`integrate_body_velocity` on plain floats (the per-tick path)."""
    dth = w * dt_s
    if abs(dth) < 1e-9:
        a, b = 1.0 - dth * dth / 6.0, 0.5 * dth
    else:
        a, b = math.sin(dth) / dth, (1.0 - math.cos(dth)) / dth
    dx_b = (a * vx - b * vy) * dt_s
    dy_b = (b * vx + a * vy) * dt_s
    c, s = math.cos(th), math.sin(th)
    return x + c * dx_b - s * dy_b, y + s * dx_b + c * dy_b, th + dth


def integrate_body_velocity(xyyaw: np.ndarray, v_body: np.ndarray, dt_s: float) -> np.ndarray:
    """Pose after moving with constant body velocity for ``dt_s`` (exact on SE(2)).

    Parameters
    ----------
    xyyaw : ndarray, shape (3,)
        Pose ``(x, y, yaw)`` in the world.
    v_body : ndarray, shape (3,)
        ``(v_x, v_y, omega)`` in the body frame.
    dt_s : float

    Returns
    -------
    ndarray, shape (3,)
    """
    # Displacement in the body frame at the start of the step, then rotated into the world.
    return np.array(integrate_se2(float(xyyaw[0]), float(xyyaw[1]), float(xyyaw[2]), float(v_body[0]),
                                  float(v_body[1]), float(v_body[2]), dt_s))
