"""The limits the whole-body MPC respects (:class:`RobotLimits`), read from the robot model."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np


@dataclass(frozen=True)
class RobotLimits:
    """Limits the controller respects: joint ranges and speeds by barrier, inputs by clipping.

    Attributes
    ----------
    q_lower, q_upper : ndarray, shape (n,)
        Joint position limits, rad.
    qd_max : ndarray, shape (n,)
        Joint speed limits, rad/s.
    base_v_max_mps : ndarray, shape (2,)
        Base speed limits along base x and base y, m/s.
    base_omega_max_radps : float
        Base yaw-rate limit, rad/s.
    """

    q_lower: np.ndarray
    q_upper: np.ndarray
    qd_max: np.ndarray
    base_v_max_mps: np.ndarray = field(default_factory=lambda: np.array([np.inf, np.inf]))
    base_omega_max_radps: float = np.inf

    def __post_init__(self) -> None:
        for name in ("q_lower", "q_upper", "qd_max", "base_v_max_mps"):
            object.__setattr__(self, name, np.asarray(getattr(self, name), dtype=np.float64).copy())
        n = self.q_lower.shape
        if self.q_upper.shape != n or self.qd_max.shape != n or len(n) != 1:
            raise ValueError(
                f"q_lower, q_upper and qd_max must have the same shape (n,), got "
                f"{self.q_lower.shape}, {self.q_upper.shape}, {self.qd_max.shape}"
            )
        if np.any(self.q_upper <= self.q_lower) or np.any(self.qd_max <= 0):
            raise ValueError("joint limits need q_upper > q_lower and qd_max > 0")
        if self.base_v_max_mps.shape != (2,):
            raise ValueError(f"base_v_max_mps must have shape (2,), got {self.base_v_max_mps.shape}")

    @classmethod
    def from_model(cls, model: Any) -> RobotLimits:
        """Read the limits of an :class:`armstone.robot.RobotModel`."""
        return cls(
            q_lower=model.q_lower,
            q_upper=model.q_upper,
            qd_max=model.qd_max,
            base_v_max_mps=model.base_v_max_mps,
            base_omega_max_radps=float(model.base_omega_max_radps),
        )

    @property
    def n_joints(self) -> int:
        return int(self.q_lower.shape[0])

    def input_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper bounds of ``u = (v_x, v_y, omega, qd_1 .. qd_n)``, each shape (3 + n,)."""
        hi = np.concatenate([self.base_v_max_mps, [self.base_omega_max_radps], self.qd_max])
        return -hi, hi
