"""The cost L of Eq. 1 over the horizon, its value and its Gauss-Newton quadratic model.

Per node ``k`` the integrand of Eq. 1 is summed with the interval's length (rectangle rule):
state terms at nodes ``1..N`` (node 0 is the measured state, a constant), input terms on
intervals ``0..N-1``::

    C_ee  = e_xyz^T Q_xyz e_xyz + e_q^T Q_q e_q                  (Eq. 3; e_q: Siciliano, nozzle frame)
    C_b   = e_b^T Q_b e_b,  e_b = (x - x^, y - y^, wrap(yaw - yaw^))   (Eq. 6; quadratic, hybrid)
    B_b   = sum_axes B(sigma (r+ - e_b)) + B(sigma (r- + e_b))     (Eq. 8; barrier, hybrid)
    B_q   = sum_j B(q_j - q_lo_j) + B(q_hi_j - q_j)              (joint position limits, Eq. 4)
    B_qd  = sum_j B(qd_max_j - qd_j) + B(qd_j + qd_max_j)         (joint velocity limits, Eq. 4)
    u^T R u
    B_c   = f(p_z - H(p_x, p_y) - c)                             (clearance to the print, clipped Eq. 4;
                                                                  armstone.control.print_clearance)

Least-squares terms are linearised (Gauss-Newton: Hessian ``2 J^T Q J``); barrier terms of a
linear margin have their exact Hessian ``B''(z) (dz)^2``.

The region is ``-r- <= e_b <= r+`` per axis (``r-``, ``r+``: the reference's ``regions_r_minus``
and ``regions_r_plus``; Eq. 8's ``|e_b| <= r`` when both are ``r``), written as two smooth margins
per axis by default (``region_form="two_sided"``): for a symmetric region the same region and the
same barrier at its edge as Eq. 8, without the kink ``|e_b|`` has at the region's centre, where
the base sits in hybrid mode: Gauss-Newton steps straddle that kink and chatter (the model
over-predicts each step's decrease ten-fold, measured). ``region_form="abs"`` keeps Eq. 8
literally (its Hessian is then exact except at ``e_b = 0``); it is defined for symmetric bounds
only, and a reference with ``r- != r+`` anywhere is refused with a ``ValueError`` (rather than
silently shrunk to ``min(r-, r+)``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armstone.control.barrier import relaxed_log_barrier, relaxed_log_barrier_value
from armstone.control.orientation_error import nozzle_frame_quat_error
from armstone.control.print_clearance import PrintHeightMap, clearance_terms
from armstone.control.reference import ReferenceSample
from armstone.control.limits import RobotLimits
from armstone.control.settings import MPCSettings

TERMS = ("ee_position", "ee_orientation", "base_tracking", "base_region", "joint_position", "joint_velocity", "input",
         "print_clearance")
_TERM_ORDER = TERMS  # the order _run sums them in: five state terms, two input terms, the print clearance (a state term)


def wrap_angle(a: np.ndarray) -> np.ndarray:
    """Angles wrapped to [-pi, pi). Shape as ``a``."""
    return (np.asarray(a) + np.pi) % (2.0 * np.pi) - np.pi


def _c(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64)


@dataclass
class CostEval:
    """The cost of one trajectory.

    Attributes
    ----------
    total : float
    terms : dict of str to float
        Each term of :data:`TERMS`, summed over the horizon with the interval lengths.
    ee_error_m : ndarray, shape (N + 1,)
        End-effector position error at every node (node 0: the measured state).
    ee_tilt_error : ndarray, shape (N + 1,)
        Norm of the quaternion error's roll-pitch part, ``sin(tilt / 2)``.
    node0 : dict of str to float
        Barrier values and smallest margins at node 0 (the current state) and on interval 0.
    """

    total: float
    terms: dict[str, float]
    ee_error_m: np.ndarray
    ee_tilt_error: np.ndarray
    node0: dict[str, float]


@dataclass
class Quadratization:
    """Gauss-Newton model of the cost around a trajectory.

    Attributes
    ----------
    Q : ndarray, shape (N, nx, nx)
        Hessian of the state terms at nodes ``1..N`` (row ``k`` is node ``k + 1``).
    q : ndarray, shape (N, nx)
    R : ndarray, shape (N, nx, nx)
        Hessian of the input terms on intervals ``0..N-1`` (diagonal, positive definite).
    r : ndarray, shape (N, nx)
    """

    Q: np.ndarray
    q: np.ndarray
    R: np.ndarray
    r: np.ndarray


class WholeBodyCost:
    """The cost of the whole-body MPC for one robot, set of limits and settings.

    Parameters
    ----------
    kinematics : object
        Has ``world2nozzle(base_xyyaw (m, 3), q (m, n)) -> (m, 4, 4)`` and
        ``world2nozzle_jacobian(base_xyyaw, q) -> ((m, 4, 4), J (m, 6, 3 + n))`` with world-frame
        rows ``[v; w]`` and columns ``(x, y, yaw, q_1 .. q_n)``
        (:class:`armstone.robot.kinematics.WholeBodyKinematics`).
    limits : RobotLimits
    settings : MPCSettings
    print_heights : PrintHeightMap, optional
        The printed structure; the clearance term is on when it is given and
        ``settings.print_clearance`` is set.
    """

    def __init__(self, kinematics, limits: RobotLimits, settings: MPCSettings,
                 print_heights: PrintHeightMap | None = None) -> None:
        self.kin = kinematics
        self.heights = print_heights if settings.print_clearance else None
        self.limits = limits
        self.s = settings
        n = limits.n_joints
        self.nx = 3 + n
        self.w_res = np.array([settings.ee_position_weight] * 3 + [settings.ee_roll_pitch_weight] * 2 + [settings.ee_yaw_weight])
        self.w_base = np.asarray(settings.w_base, dtype=np.float64)
        self.r_diag = np.concatenate([np.full(3, settings.base_input_weight), np.full(n, settings.arm_velocity_weight)])
        self._zv_off = np.concatenate([limits.qd_max, limits.qd_max])
        sig = settings.region_sigma
        self._two_sided_dz = np.array([-sig] * 3 + [sig] * 3)
        #: The compiled kernel of :meth:`_run` (armstone.control.kernels.cost_model), or None.
        self._kernel = None
        if settings.kernels == "numba":
            from armstone.control.kernels import cost_model

            self._kernel = cost_model

    def _check_ref(self, ref: ReferenceSample) -> None:
        if self.s.uses_base_quadratic and ref.base_xyyaw is None:
            raise ValueError(f"mode {self.s.mode!r} needs a base reference (t_base_s, base_xyyaw)")
        if self.s.uses_base_regions and (ref.base_xyyaw is None or ref.regions_r_minus is None):
            raise ValueError(f"mode {self.s.mode!r} needs a base reference and feasible regions")
        if self.s.uses_base_regions and self.s.region_form == "abs" and not ref.regions_symmetric:
            raise ValueError(
                "region_form 'abs' (Eq. 8's sigma (r - |e|)) needs symmetric regions, but the reference's "
                "r_minus and r_plus differ: use region_form 'two_sided', or symmetric regions"
            )

    def _base_error(self, X: np.ndarray, ref: ReferenceSample) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """Base error in the world ``(x, y, wrapped yaw)`` (m, 3), the same in the regions' frame,
        and, when that is the reference's frame, the rotation ``D`` (m, 2, 2) with ``e_xy = D dp``."""
        b = ref.base_xyyaw
        e = np.empty((X.shape[0], 3))
        e[:, :2] = X[:, :2] - b[:, :2]
        e[:, 2] = wrap_angle(X[:, 2] - b[:, 2])
        if ref.region_frame == "reference":
            c, s = np.cos(b[:, 2]), np.sin(b[:, 2])
            D = np.empty((X.shape[0], 2, 2))
            D[:, 0, 0], D[:, 0, 1], D[:, 1, 0], D[:, 1, 1] = c, s, -s, c
            e_r = e.copy()
            e_r[:, :2] = np.einsum("mij,mj->mi", D, e[:, :2])
            return e, e_r, D
        return e, e, None

    # ------------------------------------------------------------------ value (and model)
    def evaluate(
        self, X: np.ndarray, U: np.ndarray, ref: ReferenceSample, dts: np.ndarray, T: np.ndarray | None = None
    ) -> CostEval:
        """Cost of states ``X`` (N + 1, nx) and inputs ``U`` (N, nx) against ``ref`` at the N + 1 nodes.

        ``T`` (N + 1, 4, 4): the nozzle poses of ``X`` if already known.
        """
        if T is None:
            T = self.kin.world2nozzle(X[:, :3], X[:, 3:])
        return self._run(X, U, ref, dts, T, None)[0]

    def quadratize(
        self, X: np.ndarray, U: np.ndarray, ref: ReferenceSample, dts: np.ndarray
    ) -> tuple[Quadratization, CostEval]:
        """Gauss-Newton model of the cost at ``(X, U)`` and the cost there (one batched FK + Jacobian)."""
        T, J = self.kin.world2nozzle_jacobian(X[:, :3], X[:, 3:])
        ev, quad = self._run(X, U, ref, dts, T, J)
        return quad, ev

    def _run_compiled(self, X, U, ref: ReferenceSample, dts, T, J):
        """:meth:`WholeBodyCost._run` through the compiled kernel: the same values to rounding."""
        s, lim = self.s, self.limits
        model = J is not None
        quadratic, regions = s.uses_base_quadratic, s.uses_base_regions
        m = X.shape[0]
        zeros = np.zeros((m, 3))
        base = _c(ref.base_xyyaw) if (quadratic or regions) else zeros
        r_lo = _c(ref.regions_r_minus) if regions else zeros
        r_hi = _c(ref.regions_r_plus) if regions else zeros
        T = _c(T)
        J = _c(J) if model else None
        sums, ee_err, tilt, n0, Q, g, R, r = self._kernel(
            _c(X), _c(U), _c(dts), T, J if model else np.zeros((1, 6, self.nx)), _c(ref.ee_xyz_m), _c(ref.ee_R),
            base, r_lo, r_hi, self.w_res, self.w_base, self.r_diag, _c(lim.q_lower), _c(lim.q_upper), _c(lim.qd_max),
            float(s.barrier_mu), float(s.barrier_delta), float(s.region_sigma), bool(quadratic), bool(regions),
            s.region_form == "abs", ref.region_frame == "reference", bool(model))
        node0: dict[str, float] = {}
        if regions:
            node0["base_region"], node0["base_region_margin"] = float(n0[0]), float(n0[1])
        node0["joint_position"], node0["joint_position_margin_rad"] = float(n0[2]), float(n0[3])
        node0["joint_velocity"], node0["joint_velocity_margin_radps"] = float(n0[4]), float(n0[5])
        terms = sums.tolist() + [0.0]
        hm = self.heights
        if hm is not None:
            from armstone.control.kernels import print_clearance_terms

            terms[7], node0["print_clearance"], node0["print_clearance_margin_m"] = print_clearance_terms(
                T, J if model else np.zeros((1, 6, self.nx)), _c(dts), hm.heights, float(hm.origin_xy[0]),
                float(hm.origin_xy[1]), 1.0 / hm.cell_m, float(s.print_clearance_m),
                float(s.print_clearance_activation_m), float(s.print_clearance_mu), float(s.barrier_delta),
                bool(model), g, Q)
        ev = CostEval(total=float(sum(terms)), terms=dict(zip(_TERM_ORDER, terms)), ee_error_m=ee_err,
                      ee_tilt_error=tilt, node0=node0)
        if not model:
            return ev, None
        return ev, Quadratization(Q=Q, q=g, R=R, r=r)

    def _run(self, X, U, ref: ReferenceSample, dts, T, J):
        """The cost at ``(X, U)`` from the nozzle poses ``T`` (N + 1, 4, 4), and, when the Jacobians
        ``J`` (N + 1, 6, nx) are given, its Gauss-Newton model; every node at once."""
        self._check_ref(ref)
        if self._kernel is not None:
            return self._run_compiled(X, U, ref, dts, T, J)
        s = self.s
        mu, delta = s.barrier_mu, s.barrier_delta
        model = J is not None
        nx, N, n = self.nx, U.shape[0], self.nx - 3
        node0: dict[str, float] = {}
        # end effector: residual (N + 1, 6) = [e_xyz, e_q]
        e_q, de_dw = nozzle_frame_quat_error(T[:, :3, :3], ref.ee_R, jacobian=model)
        res = np.empty((N + 1, 6))
        res[:, :3] = T[:, :3, 3] - ref.ee_xyz_m
        res[:, 3:] = e_q
        c_ee = res * res * self.w_res
        if model:
            Jr = np.empty((N, 6, nx))
            Jr[:, :3] = J[1:, :3]
            Jr[:, 3:] = de_dw[1:] @ J[1:, 3:]
            WJt = np.swapaxes((2.0 * dts)[:, None, None] * self.w_res[None, :, None] * Jr, 1, 2)
            Q = WJt @ Jr
            g = (WJt @ res[1:, :, None])[..., 0]
            Qd = Q.reshape(N, nx * nx)[:, :: nx + 1]  # a view of the diagonals
        # every barrier margin in one array (N + 1, m): joint positions, the base region, and
        # the joint velocities (interval k on row k; the last row is padding)
        regions = s.uses_base_regions
        e_b = e_r = D = None
        if s.uses_base_quadratic or regions:
            e_b, e_r, D = self._base_error(X, ref)
        nz_q, nz_r = 2 * n, (0 if not regions else (3 if s.region_form == "abs" else 6))
        Z = np.empty((N + 1, nz_q + nz_r + 2 * n))
        qj = X[:, 3:]
        Z[:, :n] = qj - self.limits.q_lower
        Z[:, n:nz_q] = self.limits.q_upper - qj
        if regions:
            sig = s.region_sigma
            r_lo, r_hi = ref.regions_r_minus, ref.regions_r_plus
            if s.region_form == "abs":  # Eq. 8 as written: z = sigma (r - |e|), r = r_minus = r_plus
                Z[:, nz_q : nz_q + 3] = sig * (r_hi - np.abs(e_r))
                dz_de = -sig * np.sign(e_r[1:])
            else:  # two smooth margins per axis: sigma (r_plus - e), sigma (r_minus + e)
                Z[:, nz_q : nz_q + 3] = sig * (r_hi - e_r)
                Z[:, nz_q + 3 : nz_q + 6] = sig * (r_lo + e_r)
                dz_de = self._two_sided_dz
        v0 = nz_q + nz_r
        qd = U[:, 3:]
        Z[:-1, v0 : v0 + n] = self.limits.qd_max - qd
        Z[:-1, v0 + n :] = qd + self.limits.qd_max
        Z[-1, v0:] = self._zv_off
        if model:
            Bz, dB, ddB = relaxed_log_barrier(Z, mu, delta)
        else:
            Bz = relaxed_log_barrier_value(Z, mu, delta)
        # per-node values: five state terms (N + 1, 5) and two input terms (N, 2)
        state_c = np.zeros((N + 1, 5))  # ee_position, ee_orientation, base_tracking, base_region, joint_position
        state_c[:, 0] = c_ee[:, :3].sum(axis=1)
        state_c[:, 1] = c_ee[:, 3:].sum(axis=1)
        if s.uses_base_quadratic:
            state_c[:, 2] = e_b * e_b @ self.w_base
        if regions:
            state_c[:, 3] = Bz[:, nz_q:v0].sum(axis=1)
            node0["base_region"] = float(state_c[0, 3])
            margin0 = np.minimum(ref.regions_r_plus[0] - e_r[0], ref.regions_r_minus[0] + e_r[0])
            node0["base_region_margin"] = float(np.min(margin0))
        state_c[:, 4] = Bz[:, :nz_q].sum(axis=1)
        input_c = np.empty((N, 2))
        input_c[:, 0] = Bz[:-1, v0:].sum(axis=1)
        input_c[:, 1] = (U * U) @ self.r_diag
        sums = np.concatenate([dts @ state_c[1:], dts @ input_c]).tolist() + [0.0]
        if self.heights is not None:
            sums[7], node0["print_clearance"], node0["print_clearance_margin_m"] = clearance_terms(
                T, J, dts, self.heights, s.print_clearance_m, s.print_clearance_activation_m, s.print_clearance_mu,
                delta, g if model else None, Q if model else None)
        node0["joint_position"] = float(state_c[0, 4])
        node0["joint_position_margin_rad"] = float(Z[0, :nz_q].min())
        node0["joint_velocity"] = float(input_c[0, 0])
        node0["joint_velocity_margin_radps"] = float(Z[0, v0:].min())
        ev = CostEval(
            total=float(sum(sums)),
            terms=dict(zip(_TERM_ORDER, sums)),
            ee_error_m=np.sqrt(np.sum(res[:, :3] ** 2, axis=1)),
            ee_tilt_error=np.sqrt(np.sum(e_q[:, :2] ** 2, axis=1)),
            node0=node0,
        )
        if not model:
            return ev, None
        dtc = dts[:, None]
        dBv, ddBv = dtc * dB[:-1, v0:], dtc * ddB[:-1, v0:]  # input margins: intervals 0..N-1
        dB, ddB = dtc * dB[1:, :v0], dtc * ddB[1:, :v0]  # state margins: nodes 1..N
        if s.uses_base_quadratic:
            wb = 2.0 * dtc * self.w_base
            g[:, :3] += wb * e_b[1:]
            Qd[:, :3] += wb
        if regions:
            gz = dB[:, nz_q:v0] * dz_de
            hz = ddB[:, nz_q:v0] * (dz_de * dz_de)
            if nz_r == 6:
                gz = gz[:, :3] + gz[:, 3:]
                hz = hz[:, :3] + hz[:, 3:]
            g[:, 2] += gz[:, 2]
            Qd[:, 2] += hz[:, 2]
            if D is None:
                g[:, :2] += gz[:, :2]
                Qd[:, :2] += hz[:, :2]
            else:
                Ds = D[1:]
                g[:, :2] += np.einsum("mij,mi->mj", Ds, gz[:, :2])
                Q[:, :2, :2] += np.einsum("mki,mk,mkj->mij", Ds, hz[:, :2], Ds)
        # joint positions: d z / d q = +1 (lower), -1 (upper)
        g[:, 3:] += dB[:, :n] - dB[:, n:nz_q]
        Qd[:, 3:] += ddB[:, :n] + ddB[:, n:nz_q]
        # inputs: R u^T u plus joint velocities, d z / d qd = -1 (upper), +1 (lower)
        r = 2.0 * dtc * self.r_diag * U
        r[:, 3:] += dBv[:, n:] - dBv[:, :n]
        R = np.zeros((N, nx, nx))
        Rd = R.reshape(N, nx * nx)[:, :: nx + 1]
        Rd[:] = 2.0 * dtc * self.r_diag
        Rd[:, 3:] += ddBv[:, :n] + ddBv[:, n:]
        return ev, Quadratization(Q=Q, q=g, R=R, r=r)

