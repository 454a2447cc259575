"""The policy an MPC update returns: feed-forward inputs and time-varying feedback gains.

Over interval ``k`` of the solved horizon (``t_k <= t < t_{k+1}``)::

    u(t, x) = clip(u_k + K_k (x - x_nom(t)))

``x_nom(t)`` is the nominal state propagated exactly from node ``k`` with ``u_k`` held (the model's
own zero-order hold), and the yaw difference is wrapped. This is the linear policy SLQ gives
(OCS2's feedback controller); evaluated at 100 Hz on the state estimate between 30 Hz updates.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from dataclasses import dataclass, field

import numpy as np

from armstone.control.errors import ControlDiverged

_TWO_PI = 2.0 * math.pi


@dataclass(frozen=True)
class SolveStats:
    """What one MPC update did.

    Attributes
    ----------
    t_s : float
        Time of the update (the reference's clock), s.
    solve_time_s : float
        Wall-clock time of the whole update (reference sampling, linearisation, solve, line
        search, checks), s.
    iterations : int
        Gauss-Newton iterations taken.
    step_length : float
        Line-search step of the last iteration (1 = full step, 0 = rejected).
    cost : float
        Cost over the horizon of the returned plan when the line search evaluated it; otherwise
        (a real-time iteration's full step, unchecked) of the plan the last step was taken from.
    predicted_decrease : float
        Decrease of the cost the last step's quadratic model predicted (0 at convergence).
    cost_terms : dict of str to float
        The terms of ``cost`` (``armstone.control.costs.TERMS``).
    barriers : dict of str to float
        Barrier values at the current state and on the first interval (``joint_position``,
        ``joint_velocity``, ``base_region`` when used), with the smallest margins
        (``joint_position_margin_rad``, ``joint_velocity_margin_radps``, ``base_region_margin``,
        in the units of the constraint; negative = outside).
    ee_error_m : float
        End-effector position error of the state the update started from, m.
    ee_error_max_m : float
        Largest end-effector position error over the plan ``cost`` belongs to, m.
    """

    t_s: float
    solve_time_s: float
    iterations: int
    step_length: float
    cost: float
    predicted_decrease: float = 0.0
    cost_terms: dict[str, float] = field(default_factory=dict)
    barriers: dict[str, float] = field(default_factory=dict)
    ee_error_m: float = float("nan")
    ee_error_max_m: float = float("nan")


class Policy:
    """A solved horizon as a function ``u = policy.evaluate(t, x)``.

    Parameters
    ----------
    t_nodes_s : ndarray, shape (N + 1,)
        Node times, increasing, s.
    x_nom : ndarray, shape (N + 1, nx)
        Nominal states at the nodes.
    u_ff : ndarray, shape (N, nx)
        Nominal inputs held over each interval.
    K : ndarray, shape (N, nx, nx)
        Feedback gains of each interval.
    u_lower, u_upper : ndarray, shape (nx,)
        Input bounds the output is clipped to.
    stats : SolveStats
    compiled : bool
        :meth:`evaluate` through the compiled kernel (armstone.control.kernels.policy_evaluate):
        the same arithmetic in one call, for the 100 Hz loop.
    """

    def __init__(
        self,
        t_nodes_s: np.ndarray,
        x_nom: np.ndarray,
        u_ff: np.ndarray,
        K: np.ndarray,
        u_lower: np.ndarray,
        u_upper: np.ndarray,
        stats: SolveStats,
        compiled: bool = False,
    ) -> None:
        self.t_nodes_s = np.asarray(t_nodes_s, dtype=np.float64)
        self.x_nom = np.asarray(x_nom, dtype=np.float64)
        self.u_ff = np.asarray(u_ff, dtype=np.float64)
        self.K = np.asarray(K, dtype=np.float64)
        self.u_lower = np.asarray(u_lower, dtype=np.float64)
        self.u_upper = np.asarray(u_upper, dtype=np.float64)
        self.stats = stats
        self._t = self.t_nodes_s.tolist()
        self._n = self.u_ff.shape[0]
        self._kernel = None  # armstone.control.kernels.policy_evaluate with ``compiled``
        self._rows: tuple[list, list] | None = None  # x_nom and u_ff as lists, made on first use
        if compiled:
            from armstone.control.kernels import policy_evaluate

            self._kernel = policy_evaluate

    @property
    def t_start_s(self) -> float:
        return self._t[0]

    @property
    def t_end_s(self) -> float:
        return self._t[-1]

    def _interval(self, t: float) -> tuple[int, float]:
        k = min(max(bisect_right(self._t, t) - 1, 0), self._n - 1)
        tau = min(max(t - self._t[k], 0.0), self._t[k + 1] - self._t[k])
        return k, tau

    def nominal_state(self, t_s: float) -> np.ndarray:
        """``x_nom(t)``, shape (nx,) (held at the horizon's ends)."""
        return np.array(self.nominal_state_list(t_s))

    def nominal_state_list(self, t_s: float) -> list[float]:
        """:meth:`nominal_state` as a list of floats, the same arithmetic (the 100 Hz loop's path)."""
        return self.nominal_states_list((float(t_s),))[0]

    def nominal_states_list(self, times_s) -> list[list[float]]:
        """:meth:`nominal_state_list` at each of ``times_s`` (floats), in one call."""
        if self._rows is None:
            self._rows = (self.x_nom.tolist(), self.u_ff.tolist())
        X, U = self._rows
        t_nodes, last = self._t, self._n - 1
        sin, cos = math.sin, math.cos
        states = []
        for t in times_s:
            # _interval, inline
            k = min(max(bisect_right(t_nodes, t) - 1, 0), last)
            tau = min(max(t - t_nodes[k], 0.0), t_nodes[k + 1] - t_nodes[k])
            xk, uk = X[k], U[k]
            out = [x + u * tau for x, u in zip(xk, uk)]
            a = 0.5 * uk[2] * tau
            s = 1.0 - a * a / 6.0 if abs(a) < 1e-4 else sin(a) / a
            phi = xk[2] + a
            c, si = cos(phi), sin(phi)
            out[0] = xk[0] + tau * s * (c * uk[0] - si * uk[1])
            out[1] = xk[1] + tau * s * (si * uk[0] + c * uk[1])
            states.append(out)
        return states

    def feedforward(self, t_s: float) -> np.ndarray:
        """``u_k`` of the interval holding ``t_s``, shape (nx,) (not clipped)."""
        return self.u_ff[self._interval(float(t_s))[0]].copy()

    def evaluate(self, t_s: float, x: np.ndarray) -> np.ndarray:
        """The input to apply at time ``t_s`` in state ``x``.

        Parameters
        ----------
        t_s : float
            Time on the reference's clock, s.
        x : array-like, shape (nx,)
            State estimate ``(x, y, yaw, q_1 .. q_n)``.

        Returns
        -------
        u : ndarray, shape (nx,)
            ``(v_x, v_y, omega, qd_1 .. qd_n)`` clipped to the robot's limits.

        Raises
        ------
        ControlDiverged
            If ``x`` is not finite.
        """
        t = float(t_s)
        x = np.asarray(x, dtype=np.float64)
        if x.shape != (self.x_nom.shape[1],) or not np.isfinite(x).all():
            raise ControlDiverged(
                t, "state", f"policy evaluated on a state that is not finite or not of shape ({self.x_nom.shape[1]},): {x}"
            )
        if self._kernel is not None:
            return self._kernel(self.t_nodes_s, self.x_nom, self.u_ff, self.K, self.u_lower, self.u_upper, t, x)
        k, _ = self._interval(t)
        dx = x - self.nominal_state(t)
        dx[2] = (dx[2] + math.pi) % _TWO_PI - math.pi
        u = self.u_ff[k] + self.K[k] @ dx
        return np.minimum(np.maximum(u, self.u_lower), self.u_upper)
