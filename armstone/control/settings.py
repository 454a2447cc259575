"""Plain settings of the whole-body MPC and the robot limits it respects.

:class:`MPCSettings` is what the controller reads; the pipeline's pydantic model of the ``mpc:``
block (``armstone.stages.mpc_config``) documents every field, its unit and where its default comes
from, and builds one with ``to_settings()``. The defaults here are the same paper values.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

BaseMode = Literal["quadratic", "barrier", "hybrid"]
SolverName = Literal["banded", "riccati", "qp"]
KernelsName = Literal["numba", "numpy"]
RegionFrame = Literal["world", "reference"]
RegionForm = Literal["two_sided", "abs"]
DelayCompensation = Literal["none", "predict"]


@dataclass(frozen=True)
class MPCSettings:
    """Every tunable of the controller (SI units; see ``armstone.stages.mpc_config`` for docs).

    Attributes
    ----------
    horizon_s : float
        Prediction horizon T, s (paper Sec. III-B: 4 s).
    n_intervals : int
        Shooting intervals over the horizon.
    dt_first_s : float or None
        Length of the first interval, s; the others grow geometrically so that all of them fill
        the horizon (fine where the policy is applied, coarse where only foresight matters).
        ``None``: uniform, ``horizon_s / n_intervals``.
    w_ee_position, w_ee_roll_pitch, w_ee_yaw : float
        Diagonal of Q_ee on the position error (m) and the quaternion error's components about
        the nozzle's x, y and z (its axis) axes (paper Sec. V: 250, 100, 0).
    r_base, r_arm : float
        Diagonal of R on each base input (v_x, v_y, omega) and each arm joint velocity
        (paper Sec. V: 10 and 0.1).
    barrier_mu, barrier_delta : float
        Relaxed log barrier of Eq. 4 (paper Sec. III-B: 5e-3, 1e-4).
    base_mode : {"quadratic", "barrier", "hybrid"}
        How the base reference enters the cost (paper Sec. IV-B).
    w_base : tuple of 3 float
        Diagonal of Q_b on the base error (x m, y m, yaw rad); used in ``quadratic`` and
        ``hybrid`` modes (paper Sec. VI-A: 20 and 2).
    region_sigma : float
        sigma of Eq. 8, 1/m (and 1/rad for yaw) (paper Sec. IV-B: 25).
    region_form : {"two_sided", "abs"}
        The region ``-r_minus <= e <= r_plus`` as two smooth margins ``sigma (r_plus - e)`` and
        ``sigma (r_minus + e)`` per axis, or Eq. 8's single ``sigma (r - |e|)``, defined for
        symmetric regions only (an asymmetric reference raises ``ValueError``; see
        :mod:`armstone.control.costs`).
    solver : {"banded", "riccati", "qp"}
        Which solver takes the Gauss-Newton step (they solve the same subproblem).
    qp_backend : str
        qpsolvers backend for ``solver="qp"``.
    kernels : {"numba", "numpy"}
        Kinematics, rollout, linearisation and the banded solver's assembly and gains in compiled
        kernels (:mod:`armstone.control.kernels`), or in numpy (the reference).
    update_iterations : int
        Gauss-Newton iterations per update (1 = real-time iteration).
    reset_iterations : int
        Iterations on :meth:`WholeBodyMPC.reset`, from a standing start.
    line_search : bool
        Backtrack on the true cost when a full step does not decrease it.
    line_search_min_step : float
        Smallest step length tried before the full-step fallback is taken.
    armijo_c : float
        Sufficient-decrease constant of the Armijo test.
    step_tolerance : float
        Stop iterating when the largest input change is below this, in input units.
    max_ee_error_m : float
        Raise :class:`~armstone.control.errors.ControlDiverged` when the optimised plan does not
        bring the end-effector position error below this anywhere within ``tracking_window_s``.
    tracking_window_s : float
        Part of the horizon, from its start, over which ``max_ee_error_m`` is checked, s.
    max_cost : float
        Raise when the optimised cost exceeds this (a diverging solve).
    delay_compensation : {"none", "predict"}
        How the runtime treats the loop's delays: ``predict`` solves from the state predicted
        where the next command acts and evaluates the policy time-shifted by the actuation delay
        (:mod:`armstone.control.delay`); ``none`` acts on what it reads as if nothing were late.
    """

    horizon_s: float = 4.0
    n_intervals: int = 30
    dt_first_s: float | None = 1.0 / 30.0
    w_ee_position: float = 250.0
    w_ee_roll_pitch: float = 100.0
    w_ee_yaw: float = 0.0
    r_base: float = 10.0
    r_arm: float = 0.1
    barrier_mu: float = 5e-3
    barrier_delta: float = 1e-4
    base_mode: BaseMode = "hybrid"
    w_base: tuple[float, float, float] = (2.0, 2.0, 2.0)
    region_sigma: float = 25.0
    region_form: RegionForm = "two_sided"
    solver: SolverName = "banded"
    qp_backend: str = "clarabel"
    kernels: KernelsName = "numba"
    update_iterations: int = 1
    reset_iterations: int = 30
    line_search: bool = False
    line_search_min_step: float = 0.125
    armijo_c: float = 1e-4
    step_tolerance: float = 1e-6
    max_ee_error_m: float = 0.1
    tracking_window_s: float = 1.0
    max_cost: float = 1e8
    delay_compensation: DelayCompensation = "predict"

    def __post_init__(self) -> None:
        if self.horizon_s <= 0 or self.n_intervals < 1:
            raise ValueError("horizon_s must be > 0 and n_intervals >= 1")
        if self.dt_first_s is not None and not 0 < self.dt_first_s <= self.horizon_s / self.n_intervals:
            raise ValueError("dt_first_s must be in (0, horizon_s / n_intervals] (the intervals grow from it)")
        if self.barrier_mu <= 0 or self.barrier_delta <= 0:
            raise ValueError("barrier_mu and barrier_delta must be > 0")
        if self.r_base <= 0 or self.r_arm <= 0:
            raise ValueError("the input weights r_base and r_arm must be > 0 (R must be positive definite)")
        if self.base_mode not in ("quadratic", "barrier", "hybrid"):
            raise ValueError(f"unknown base_mode {self.base_mode!r}")
        if self.region_form not in ("two_sided", "abs"):
            raise ValueError(f"unknown region_form {self.region_form!r}")
        if self.solver not in ("banded", "riccati", "qp"):
            raise ValueError(f"unknown solver {self.solver!r}")
        if self.kernels not in ("numba", "numpy"):
            raise ValueError(f"unknown kernels {self.kernels!r}")
        if self.delay_compensation not in ("none", "predict"):
            raise ValueError(f"unknown delay_compensation {self.delay_compensation!r}")
        if len(self.w_base) != 3:
            raise ValueError("w_base has three entries (x, y, yaw)")

    def interval_lengths(self) -> np.ndarray:
        """Lengths of the shooting intervals, s, shape (n_intervals,), summing to ``horizon_s``."""
        N, T = self.n_intervals, self.horizon_s
        if self.dt_first_s is None or abs(self.dt_first_s * N - T) < 1e-12 * T:
            return np.full(N, T / N)
        # dt_k = dt_first * rho^k with sum = T: bisect on rho > 1 (the sum grows with rho)
        lo, hi = 1.0, 2.0
        while self.dt_first_s * np.sum(hi ** np.arange(N)) < T:
            hi *= 2.0
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            if self.dt_first_s * np.sum(mid ** np.arange(N)) < T:
                lo = mid
            else:
                hi = mid
        dts = self.dt_first_s * (0.5 * (lo + hi)) ** np.arange(N)
        return dts * (T / dts.sum())

    @property
    def uses_base_quadratic(self) -> bool:
        return self.base_mode in ("quadratic", "hybrid")

    @property
    def uses_base_regions(self) -> bool:
        return self.base_mode in ("barrier", "hybrid")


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
