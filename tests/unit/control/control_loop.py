"""The MPC in closed loop against its own model: no plant, no error source, no estimator.

The state is integrated exactly (:func:`armstone.control.dynamics.integrate`) with the policy's
input held over each policy tick, the MPC re-solving on its own rate, as the simulator does with
the real plant. What remains is the controller's own error: the trade-off its weights make and
the error its discretisation leaves. The tests and ``benchmarks/bench_mpc.py`` measure it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armstone.control.costs import wrap_angle
from armstone.control.dynamics import integrate
from armstone.control.reference import MPCReference


@dataclass
class KinematicLoopResult:
    """A closed-loop run at the policy rate.

    Attributes
    ----------
    t_s : ndarray, shape (K,)
        Tick times (the state after the tick's input is at ``t_s + dt``; the arrays hold the
        state at ``t_s``).
    x : ndarray, shape (K, nx)
    u : ndarray, shape (K, nx)
        Input applied over each tick.
    ee_error_m : ndarray, shape (K,)
        Position error of the nozzle against the reference.
    ee_tilt_rad : ndarray, shape (K,)
        Angle between the nozzle axis and the reference's.
    outside_region : ndarray of bool, shape (K,)
        The base is outside its feasible region ``-r_minus <= e <= r_plus`` on some axis (False
        when there are no regions).
    joint_limit_crossed : ndarray of bool, shape (K,)
        Some joint is outside its limits.
    solve_time_s : ndarray, shape (M,)
        Wall-clock time of each MPC update.
    iterations : ndarray, shape (M,)
    """

    t_s: np.ndarray
    x: np.ndarray
    u: np.ndarray
    ee_error_m: np.ndarray
    ee_tilt_rad: np.ndarray
    outside_region: np.ndarray
    joint_limit_crossed: np.ndarray
    solve_time_s: np.ndarray
    iterations: np.ndarray

    def metrics(self, t_from_s: float = -np.inf) -> dict[str, float]:
        """Summary over ticks at or after ``t_from_s`` (solve times over the whole run)."""
        sel = self.t_s >= t_from_s
        e = self.ee_error_m[sel]
        return {
            "ee_error_mean_m": float(e.mean()),
            "ee_error_std_m": float(e.std()),
            "ee_error_max_m": float(e.max()),
            "ee_tilt_mean_rad": float(self.ee_tilt_rad[sel].mean()),
            "outside_region_share": float(self.outside_region[sel].mean()),
            "joint_limit_crossings": float(self.joint_limit_crossed[sel].sum()),
            "solve_time_median_s": float(np.median(self.solve_time_s)),
            "solve_time_p99_s": float(np.percentile(self.solve_time_s, 99)),
            "solve_time_max_s": float(self.solve_time_s.max()),
        }


def run_kinematic_loop(
    mpc,
    reference: MPCReference,
    x0: np.ndarray,
    t_start_s: float,
    t_end_s: float,
    policy_rate_hz: float = 100.0,
    mpc_rate_hz: float = 30.0,
) -> KinematicLoopResult:
    """Run ``mpc`` (a :class:`~armstone.control.mpc.WholeBodyMPC`) from ``x0`` over a time span.

    Parameters
    ----------
    mpc : WholeBodyMPC
        Reset here at ``t_start_s``.
    reference : MPCReference
    x0 : ndarray, shape (nx,)
    t_start_s, t_end_s : float
        Span of the run, s (the reference's clock; before its first sample the reference holds
        its first pose, so starting early lets the robot settle onto the path).
    policy_rate_hz, mpc_rate_hz : float
        How often the policy is evaluated and the MPC re-solves (paper Sec. III-B: 100, 30).

    Returns
    -------
    KinematicLoopResult

    Raises
    ------
    ControlDiverged
        From the MPC, unchanged.
    """
    dt = 1.0 / policy_rate_hz
    n = int(np.floor((t_end_s - t_start_s) * policy_rate_hz + 1e-9))
    t_grid = t_start_s + dt * np.arange(n)
    x = np.asarray(x0, dtype=np.float64).copy()
    X = np.empty((n, x.shape[0]))
    U = np.empty((n, x.shape[0]))
    solve, iters = [], []
    mpc.reset(t_start_s, x)
    period = 1.0 / mpc_rate_hz
    next_solve = t_start_s
    policy = None
    for k in range(n):
        t = float(t_grid[k])
        if policy is None or t >= next_solve - 1e-9:
            policy = mpc.update(t, x, reference)
            solve.append(policy.stats.solve_time_s)
            iters.append(policy.stats.iterations)
            while next_solve <= t + 1e-9:
                next_solve += period
        u = policy.evaluate(t, x)
        X[k], U[k] = x, u
        x = integrate(x, u, dt)
    # errors, vectorised over the run
    T = mpc.kin.world2nozzle(X[:, :3], X[:, 3:])
    ref = reference.sample(t_grid)
    ee_err = np.linalg.norm(T[:, :3, 3] - ref.ee_xyz_m, axis=1)
    cos_tilt = np.einsum("ki,ki->k", T[:, :3, 2], ref.ee_R[:, :, 2])
    tilt = np.arccos(np.clip(cos_tilt, -1.0, 1.0))
    outside = np.zeros(n, dtype=bool)
    if ref.base_xyyaw is not None and ref.regions_r_minus is not None:
        e = np.empty((n, 3))
        dp = X[:, :2] - ref.base_xyyaw[:, :2]
        if reference.region_frame == "reference":
            c, s = np.cos(ref.base_xyyaw[:, 2]), np.sin(ref.base_xyyaw[:, 2])
            e[:, 0], e[:, 1] = c * dp[:, 0] + s * dp[:, 1], -s * dp[:, 0] + c * dp[:, 1]
        else:
            e[:, :2] = dp
        e[:, 2] = wrap_angle(X[:, 2] - ref.base_xyyaw[:, 2])
        outside = np.any((e > ref.regions_r_plus) | (-e > ref.regions_r_minus), axis=1)
    lim = mpc.limits
    crossed = np.any((X[:, 3:] < lim.q_lower) | (X[:, 3:] > lim.q_upper), axis=1)
    return KinematicLoopResult(
        t_s=t_grid,
        x=X,
        u=U,
        ee_error_m=ee_err,
        ee_tilt_rad=tilt,
        outside_region=outside,
        joint_limit_crossed=crossed,
        solve_time_s=np.asarray(solve),
        iterations=np.asarray(iters),
    )
