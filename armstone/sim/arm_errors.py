"""Error sources of the arm seen on the Armstone hardware (paper Sec. V).

- :class:`ArmSag`: the end effector is lower the further the arm stretches from the base (frame and
  front-axle load): about 4 mm at full stretch. The load that lowers it also pitches the base, so
  the nozzle tilts with it (a few mrad at full stretch, about the horizontal axis across the
  stretch), which shows in roll and pitch as well as in z. The joint encoders do not see it, so the
  controller cannot correct it; it moves the true nozzle, hence the deposited bead.
- :class:`JointJitter`: the xArm firmware renders low joint speeds unevenly, visible as vertical
  oscillation (0.6 mm mean, 1.9 mm max end-effector error in straight-line tests with the base
  still). Modelled as a band-limited random offset added to each joint's servo setpoint, scaled
  down as the commanded joint speed rises. The encoders see it (it is real joint motion).
"""

from __future__ import annotations

import math

import numpy as np


class JointJitter:
    """Per-joint oscillatory noise: a stochastic damped oscillator per joint.

    Each joint's offset ``e`` follows ``e'' + 2 zeta w e' + w^2 e = D xi(t)`` (white ``xi``),
    discretised with semi-implicit Euler at the servo rate, ``D`` chosen so that its stationary
    standard deviation is ``amplitude_rad``. The offset actually applied is ``g * e`` with
    ``g = clip(1 - |qd_cmd| / fade_speed_radps, 0, 1)``: the effect is a low-speed one.

    Parameters
    ----------
    enabled : bool
    amplitude_rad : ndarray, shape (n,)
        Stationary standard deviation of each joint's offset, rad.
    frequency_hz : float
        Natural frequency of the oscillation.
    damping : float
        Damping ratio zeta.
    fade_speed_radps : float
        Joint speed at which the jitter has faded out.
    dt_s : float
        Servo period.
    rng : numpy.random.Generator
    """

    def __init__(
        self,
        enabled: bool,
        amplitude_rad: np.ndarray,
        frequency_hz: float,
        damping: float,
        fade_speed_radps: float,
        dt_s: float,
        rng: np.random.Generator,
    ) -> None:
        self.enabled = enabled
        self.amplitude = np.asarray(amplitude_rad, dtype=np.float64)
        self.n = len(self.amplitude)
        w = 2.0 * math.pi * frequency_hz
        self.w, self.zeta, self.dt = w, damping, dt_s
        self.inv_fade = 1.0 / fade_speed_radps
        self.rng = rng
        # Stationary variance of the oscillator driven by white noise of intensity S (two-sided,
        # per unit time) is S / (4 zeta w^3); pick the per-step drive so that variance is sigma^2.
        self._drive = self.amplitude * math.sqrt(4.0 * damping * w**3 / dt_s)
        # One semi-implicit Euler step on s = (e, e'):  s_{k+1} = A s_k + b (drive xi_k), with
        # e' first: e'_{k+1} = (1 - 2 zeta w dt) e'_k - w^2 dt e_k + dt drive xi_k, then
        # e_{k+1} = e_k + dt e'_{k+1}. A block of K ticks is then linear in (s_0, xi_0..K-1):
        # precomputed once, so a tick costs a lookup instead of a dozen small numpy operations.
        c = 1.0 - 2.0 * damping * w * dt_s
        A = np.array([[1.0 - w * w * dt_s * dt_s, dt_s * c], [-w * w * dt_s, c]])
        b = np.array([dt_s * dt_s, dt_s])
        K = self._block = max(1, int(round(1.0 / dt_s)))
        powers = [np.eye(2)]
        for _ in range(K):
            powers.append(A @ powers[-1])
        self._free = np.array([powers[k][0] for k in range(1, K + 1)])  # e_k from s_0, (K, 2)
        self._conv = np.zeros((K, K))  # e_k from xi_j, j < k
        for k in range(1, K + 1):
            for j in range(k):
                self._conv[k - 1, j] = (powers[k - 1 - j] @ b)[0]
        self._end_free = powers[K]  # s_K from s_0
        self._end_conv = np.array([powers[K - 1 - j] @ b for j in range(K)]).T  # s_K from xi, (2, K)
        self._state = np.zeros((2, self.n))
        if enabled:
            # Start from the stationary distribution so the first seconds look like the rest.
            self._state = np.stack([self.amplitude * rng.standard_normal(self.n),
                                    self.amplitude * w * rng.standard_normal(self.n)])
        self._e: list[list[float]] = []
        self._k = self._block  # the first step draws the first block
        self.e = self._state[0].tolist()

    def _next_block(self) -> None:
        xi = self.rng.standard_normal((self._block, self.n)) * self._drive
        self._e = (self._free @ self._state + self._conv @ xi).tolist()
        self._state = self._end_free @ self._state + self._end_conv @ xi
        self._k = 0

    def step_list(self, qd_cmd: list[float]) -> list[float]:
        """:meth:`step` on plain lists (the plant's per-tick path)."""
        if not self.enabled:
            return [0.0] * self.n
        if self._k >= self._block:
            self._next_block()
        e = self._e[self._k]
        self._k += 1
        self.e = e
        inv = self.inv_fade
        out = []
        for i in range(self.n):
            g = 1.0 - abs(qd_cmd[i]) * inv
            out.append(g * e[i] if g > 0.0 else 0.0)
        return out

    def step(self, qd_cmd: np.ndarray) -> np.ndarray:
        """Advance one servo period; return the offset to add to the setpoints, rad, shape (n,)."""
        return np.array(self.step_list(np.asarray(qd_cmd, dtype=np.float64).tolist()))
