"""Localisation: what the controller is told the base pose is (paper Sec. III-C, VI-B).

Three sources, each a small class with ``reset(true_xyyaw)`` and
``update(t_s, true_xyyaw, odom_vel, dt_s) -> estimate (3,)`` called once per tick:

- :class:`ExternalTracking`: an external tracking system (OptiTrack): the truth plus white noise.
- :class:`WheelOdometry`: the wheel encoders' body velocity integrated from the start pose; it
  drifts because the wheels slip (the slip lives in the base drive model).
- :class:`SlamLocalisation`: odometry corrected by SLAM's ``map2odom`` transform. Each correction,
  at the scan-matching rate, is the true correction plus the LiDAR's ~3 cm noise and a per-layer map
  error, so consecutive corrections jump by centimetres; the estimate uses their moving average over
  a window (the paper's 5 s filter).

Estimates start at the true pose of the layer start (the robot is localised before a layer).
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

from armstone.sim.base_drive import integrate_body_velocity
from armstone.sim.localisation_settings import LocalisationSettings


def _compose(a2b: np.ndarray, b2c: np.ndarray) -> np.ndarray:
    """SE(2) composition ``a2c = a2b * b2c`` of ``(x, y, yaw)`` poses."""
    c, s = math.cos(a2b[2]), math.sin(a2b[2])
    return np.array([a2b[0] + c * b2c[0] - s * b2c[1], a2b[1] + s * b2c[0] + c * b2c[1], a2b[2] + b2c[2]])


def _invert(a2b: np.ndarray) -> np.ndarray:
    """SE(2) inverse ``b2a`` of an ``(x, y, yaw)`` pose."""
    c, s = math.cos(a2b[2]), math.sin(a2b[2])
    return np.array([-(c * a2b[0] + s * a2b[1]), -(-s * a2b[0] + c * a2b[1]), -a2b[2]])


class ExternalTracking:
    """Truth plus white Gaussian noise of standard deviation ``(sigma_xy, sigma_xy, sigma_yaw)``.

    Parameters
    ----------
    noise_std_m : float
    noise_std_rad : float
    rng : numpy.random.Generator
    """

    def __init__(self, noise_std_m: float, noise_std_rad: float, rng: np.random.Generator) -> None:
        self.std = np.array([noise_std_m, noise_std_m, noise_std_rad])
        self._noisy = bool(self.std.any())  # asked every tick
        self.rng = rng
        self._noise = np.zeros((0, 3))
        self._k = 0

    def reset(self, true_xyyaw: np.ndarray) -> np.ndarray:
        return np.asarray(true_xyyaw, dtype=np.float64).copy()

    def update(self, t_s: float, true_xyyaw: np.ndarray, odom_vel: np.ndarray, dt_s: float) -> np.ndarray:
        if not self._noisy:
            return np.asarray(true_xyyaw, dtype=np.float64).copy()
        if self._k >= len(self._noise):
            # Drawn a block at a time: the same stream as one draw per tick, at a fraction of the cost.
            self._noise = self.std * self.rng.standard_normal((100, 3))
            self._k = 0
        self._k += 1
        return true_xyyaw + self._noise[self._k - 1]


class WheelOdometry:
    """Dead reckoning from the wheel encoders' body velocity."""

    def __init__(self) -> None:
        self.odom = np.zeros(3)

    def reset(self, true_xyyaw: np.ndarray) -> np.ndarray:
        self.odom = np.asarray(true_xyyaw, dtype=np.float64).copy()
        return self.odom.copy()

    def update(self, t_s: float, true_xyyaw: np.ndarray, odom_vel: np.ndarray, dt_s: float) -> np.ndarray:
        self.odom = integrate_body_velocity(self.odom, odom_vel, dt_s)
        return self.odom.copy()


class SlamLocalisation:
    """Odometry corrected by noisy, jumping ``map2odom`` updates smoothed by a moving average.

    Parameters
    ----------
    rate_hz : float
        Scan-matching updates a second (each yields one ``map2odom`` correction).
    noise_std_m, noise_std_rad : float
        White noise of each correction (the LiDAR's error, about 3 cm).
    map_error_std_m, map_error_std_rad : float
        Standard deviation of a map error constant over a layer: the reason layers localised
        separately do not overlap exactly (paper Fig. 10c).
    window_s : float
        Length of the moving average over corrections (paper: 5 s); 0 uses each correction raw.
    rng : numpy.random.Generator
    """

    def __init__(
        self,
        rate_hz: float,
        noise_std_m: float,
        noise_std_rad: float,
        map_error_std_m: float,
        map_error_std_rad: float,
        window_s: float,
        rng: np.random.Generator,
    ) -> None:
        self.period = 1.0 / rate_hz
        self.std = np.array([noise_std_m, noise_std_m, noise_std_rad])
        self.window = max(1, int(round(window_s * rate_hz)))
        self.rng = rng
        self.bias = np.array([map_error_std_m, map_error_std_m, map_error_std_rad]) * rng.standard_normal(3)
        self.odometry = WheelOdometry()
        self.corrections: deque[np.ndarray] = deque(maxlen=self.window)
        self.map2odom = np.zeros(3)
        self._n = 0

    def reset(self, true_xyyaw: np.ndarray) -> np.ndarray:
        self.odometry.reset(true_xyyaw)
        self.corrections.clear()
        self.map2odom = np.zeros(3)
        self._n = 0
        return np.asarray(true_xyyaw, dtype=np.float64).copy()

    def update(self, t_s: float, true_xyyaw: np.ndarray, odom_vel: np.ndarray, dt_s: float) -> np.ndarray:
        odom2base = self.odometry.update(t_s, true_xyyaw, odom_vel, dt_s)
        if t_s + 1e-9 >= self._n * self.period:
            self._n += 1
            # What scan matching measures: the map pose of the base, with its error...
            measured = np.asarray(true_xyyaw, dtype=np.float64) + self.bias + self.std * self.rng.standard_normal(3)
            # ... expressed as the correction that takes odometry onto it.
            corr = _compose(measured, _invert(odom2base))
            if self.corrections:
                # Keep yaw continuous inside the window before averaging.
                ref = self.corrections[-1][2]
                corr[2] = ref + (corr[2] - ref + math.pi) % (2.0 * math.pi) - math.pi
            self.corrections.append(corr)
            self.map2odom = np.mean(np.array(self.corrections), axis=0)
        return _compose(self.map2odom, odom2base)


def build_localisation(settings: LocalisationSettings, rng: np.random.Generator):
    """The source ``settings.kind`` names (``external``, ``odometry``, ``slam``), with its settings."""
    if settings.kind == "external":
        e = settings.external
        return ExternalTracking(e.noise_std_m, e.noise_std_rad, rng)
    if settings.kind == "odometry":
        return WheelOdometry()
    if settings.kind == "slam":
        sl = settings.slam
        return SlamLocalisation(sl.rate_hz, sl.noise_std_m, sl.noise_std_rad, sl.map_error_std_m,
                                sl.map_error_std_rad, sl.window_s, rng)
    raise ValueError(f"unknown localisation {settings.kind!r}; use external, odometry or slam")
