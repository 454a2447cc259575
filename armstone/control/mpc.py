"""The whole-body MPC: one warm-started Gauss-Newton update per call, returning a :class:`Policy`.

Each update (real-time iteration, Diehl et al.; the SLQ step of OCS2 without its inner loop):

1. shift the previous solution to the new time grid ``t, t + dt, .., t + T`` (warm start);
2. roll the model out from the state estimate with those inputs (single shooting: the nominal
   trajectory always satisfies the model);
3. linearise the dynamics and take the Gauss-Newton model of the cost at all nodes at once
   (batched kinematics);
4. solve the subproblem (banded Cholesky by default; see :mod:`armstone.control.gauss_newton`)
   for the step and the feedback gains;
5. take the full step (real-time iteration), or, on a cold start and when ``line_search`` is set,
   backtrack on the true cost until it decreases enough (Armijo);
6. check that nothing diverged, and hand back the policy with its statistics.
"""

from __future__ import annotations

import math
import time

import numpy as np

from armstone.control.costs import CostEval, WholeBodyCost
from armstone.control.dynamics import linearize, rollout
from armstone.control.errors import ControlDiverged
from armstone.control.gauss_newton import (
    GNStep,
    GNSubproblem,
    SolveFailed,
    lapack_module,
    solve_banded,
    solve_banded_compiled,
)
from armstone.control.policy import Policy, SolveStats
from armstone.control.reference import MPCReference
from armstone.control.limits import RobotLimits
from armstone.control.settings import MPCSettings


class WholeBodyMPC:
    """Whole-body MPC of a planar holonomic base carrying an arm (paper Sec. III-B, IV-B).

    Parameters
    ----------
    kinematics : object
        Batched whole-body kinematics with ``world2nozzle`` and ``world2nozzle_jacobian``
        (:class:`armstone.robot.kinematics.WholeBodyKinematics`).
    limits : RobotLimits
        Joint ranges and speeds (barriers) and the input bounds the policy clips to.
    settings : MPCSettings
    print_heights : armstone.control.print_clearance.PrintHeightMap, optional
        The printed structure the nozzle keeps clear of (``settings.print_clearance``); none: no such term.
    """

    def __init__(self, kinematics, limits: RobotLimits, settings: MPCSettings, print_heights=None) -> None:
        self.limits = limits
        self.settings = settings
        self._rollout, self._linearize = rollout, linearize
        self._warm_kernel = None
        #: Seconds the compiled kernels took to compile or load from numba's cache (0 with numpy).
        self.jit_time_s = 0.0
        if settings.kernels == "numba":
            import armstone.control.kernels as kernels
            from armstone.robot.kinematics import WholeBodyKinematics

            # Compile (or load) the kernels now, not inside the first (timed) update.
            self.jit_time_s = kernels.warm_up()
            if isinstance(kinematics, WholeBodyKinematics):  # other kinematics (a test's) are used as given
                kinematics = kernels.CompiledKinematics(kinematics)
            self._rollout, self._linearize = kernels.rollout, kernels.linearize
            self._warm_kernel = kernels.warm_start
        self.kin = kinematics
        self.cost = WholeBodyCost(kinematics, limits, settings, print_heights)
        self.nx = 3 + limits.n_joints
        self.dts = settings.interval_lengths()
        self._offsets = np.concatenate([[0.0], np.cumsum(self.dts)])
        # the nodes within the tracking window (the first ones: the offsets grow)
        self._window_nodes = int(np.count_nonzero(self._offsets <= settings.tracking_window_s + 1e-12))
        self.u_lower, self.u_upper = limits.input_bounds()
        self._prev: Policy | None = None
        self._cold = True
        if settings.solver == "banded":
            lapack_module()  # import scipy's LAPACK now, not inside the first (timed) update

    # ------------------------------------------------------------------ public API
    def reset(self, t_s: float | None = None, x: np.ndarray | None = None) -> None:
        """Forget the warm start: the next :meth:`update` starts from rest (zero inputs) and
        iterates ``settings.reset_iterations`` times, with line search. Call it at the start of
        every layer. ``t_s`` and ``x`` are accepted for the simulator's controller protocol and
        not needed: the next update brings its own time and state."""
        self._prev = None
        self._cold = True

    def update(self, t_s: float, x_est: np.ndarray, reference: MPCReference) -> Policy:
        """One MPC update from the state estimate ``x_est`` at time ``t_s``.

        Parameters
        ----------
        t_s : float
            Current time on the reference's clock, s.
        x_est : array-like, shape (nx,)
            State estimate ``(x, y, yaw, q_1 .. q_n)``, m and rad.
        reference : MPCReference

        Returns
        -------
        Policy
            Valid over ``[t_s, t_s + horizon_s]``; ``policy.stats`` describes the update.

        Raises
        ------
        ControlDiverged
            If ``x_est`` is not finite, the solve produces non-finite or exploding values, or the
            optimised plan cannot keep the end effector within ``max_ee_error_m`` of the reference.
        """
        t0 = time.perf_counter()
        s = self.settings
        t = float(t_s)
        x0 = np.asarray(x_est, dtype=np.float64)
        if x0.shape != (self.nx,):
            raise ValueError(f"x_est must have shape ({self.nx},), got {x0.shape}")
        if not np.isfinite(x0).all():
            raise ControlDiverged(t, "state", f"the state estimate is not finite: {x0}")
        t_nodes = t + self._offsets
        ref = reference.sample(t_nodes, compiled=s.kernels == "numba")
        U = self._warm_start(t_nodes)
        X = self._rollout(x0, U, self.dts)
        n_iter = s.reset_iterations if self._cold else s.update_iterations
        step: GNStep | None = None
        alpha = 0.0
        ev: CostEval | None = None
        it = 0
        for it in range(1, n_iter + 1):
            quad, ev = self.cost.quadratize(X, U, ref, self.dts)
            A, B, B_inv = self._linearize(np.ascontiguousarray(X[:-1]), U, self.dts)
            sub = GNSubproblem(A, B, B_inv, quad.Q, quad.q, quad.R, quad.r)
            step = self._solve(t, sub)
            X, U, ev, alpha = self._line_search(t, x0, X, U, ev, step, ref, s.line_search or self._cold)
            if alpha * float(np.abs(step.du).max()) < s.step_tolerance:
                break
        assert step is not None and ev is not None
        self._check(t, X, U, step, ev)
        stats = SolveStats(
            t_s=t,
            solve_time_s=time.perf_counter() - t0,
            iterations=it,
            step_length=alpha,
            cost=ev.total,
            predicted_decrease=-step.model_change,
            cost_terms=dict(ev.terms),
            barriers=dict(ev.node0),
            ee_error_m=float(ev.ee_error_m[0]),
            ee_error_max_m=float(np.max(ev.ee_error_m)),
        )
        policy = Policy(t_nodes, X, U, step.K, self.u_lower, self.u_upper, stats, compiled=s.kernels == "numba")
        self._prev = policy
        self._cold = False
        return policy

    # ------------------------------------------------------------------ steps
    def _warm_start(self, t_nodes: np.ndarray) -> np.ndarray:
        """Inputs of the previous plan at the middle of each new interval (its last one held)."""
        N = self.dts.shape[0]
        if self._prev is None:
            return np.zeros((N, self.nx))
        prev = self._prev
        if self._warm_kernel is not None:
            return self._warm_kernel(prev.t_nodes_s, prev.u_ff, t_nodes)
        mid = 0.5 * (t_nodes[:-1] + t_nodes[1:])
        k = np.searchsorted(prev.t_nodes_s, mid, side="right") - 1
        return prev.u_ff[np.clip(k, 0, prev.u_ff.shape[0] - 1)].copy()

    def _solve(self, t: float, sub: GNSubproblem) -> GNStep:
        s = self.settings
        try:
            if s.solver == "banded":
                return solve_banded_compiled(sub) if s.kernels == "numba" else solve_banded(sub)
            from armstone.control.reference_solvers import solve_qp, solve_riccati

            if s.solver == "riccati":
                return solve_riccati(sub)
            return solve_qp(sub, s.qp_backend)
        except (SolveFailed, np.linalg.LinAlgError) as exc:
            raise ControlDiverged(t, "solve", str(exc)) from exc

    def _line_search(self, t, x0, X, U, ev: CostEval, step: GNStep, ref, search: bool):
        """Armijo backtracking on the true cost; returns the accepted (X, U, cost, alpha).

        Without line search, or when the model predicts a negligible decrease (rounding would
        decide the test), the full step is taken without evaluating the new cost: the returned
        cost is then that of the trajectory the step was taken from.
        """
        s = self.settings
        full_U = U + step.du
        negligible = -step.model_change <= 1e-9 * (1.0 + abs(ev.total))
        if not search or negligible:
            return self._rollout(x0, full_U, self.dts), full_U, ev, 1.0
        alpha = 1.0
        best = (X, U, ev, 0.0)
        while alpha >= s.line_search_min_step:
            U_new = full_U if alpha == 1.0 else U + alpha * step.du
            X_new = self._rollout(x0, U_new, self.dts)
            ev_new = self.cost.evaluate(X_new, U_new, ref, self.dts)
            if np.isfinite(ev_new.total):
                if ev_new.total <= ev.total + s.armijo_c * alpha * step.model_change:
                    return X_new, U_new, ev_new, alpha
                if ev_new.total < best[2].total:
                    best = (X_new, U_new, ev_new, alpha)
            alpha *= 0.5
        return best

    def _check(self, t: float, X: np.ndarray, U: np.ndarray, step: GNStep, ev: CostEval) -> None:
        s = self.settings
        # One sum of everything: a NaN or an infinity anywhere makes it so (and finite values whose
        # sum overflows are exploding ones), without an isfinite array of the gains each update.
        add = np.add.reduce
        if not math.isfinite(float(add(X, axis=None)) + float(add(U, axis=None)) + float(add(step.K, axis=None))
                             + float(ev.total)):
            raise ControlDiverged(t, "solve", "the optimised trajectory or its gains are not finite")
        if ev.total > s.max_cost:
            raise ControlDiverged(t, "solve", f"the optimised cost {ev.total:.3g} exceeds max_cost {s.max_cost:.3g}")
        best = float(ev.ee_error_m[: self._window_nodes].min())
        if best > s.max_ee_error_m:
            raise ControlDiverged(
                t,
                "tracking",
                f"the optimised plan keeps the end effector at least {best * 1e3:.1f} mm from its "
                f"reference over the next {s.tracking_window_s:.2f} s (limit {s.max_ee_error_m * 1e3:.1f} mm, "
                f"now {ev.ee_error_m[0] * 1e3:.1f} mm): the "
                "reference cannot be followed from here (is the base reference within reach?)",
            )
