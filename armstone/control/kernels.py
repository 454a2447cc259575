"""Compiled kernels of the MPC update (numba, ``cache=True``): the same arithmetic as the numpy
reference modules, one loop over the nodes instead of hundreds of small numpy calls.

An update spent most of its time in numpy's call overhead (1.49 ms fixed against 11 us per node,
issue 16): here the whole-body kinematics and Jacobians (:mod:`armstone.robot.kinematics`), the
rollout and linearisation (:mod:`armstone.control.dynamics`), the cost model and its Gauss-Newton
terms (:mod:`armstone.control.costs`) and the banded solver with its feedback gains
(:mod:`armstone.control.gauss_newton`) are each one compiled call.
The numpy versions stay the reference: ``tests/unit/control/test_kernels.py`` holds both to
1e-9 on random states.

numba is imported here only, and this module only when the MPC's ``kernels`` setting is
``"numba"``. ``cache=True`` keeps the machine code in ``__pycache__`` between processes; the
first call of a fresh install compiles (:func:`warm_up`, run by the MPC's constructor and by
``scripts/setup.sh``, keeps that out of the 30 Hz loop).
"""

from __future__ import annotations

import math
import time

import numpy as np
from numba import njit

_SMALL = 1e-4


@njit(cache=True)
def _sinc_half(a):
    """``sin(a)/a`` and its derivative, series near 0 (as dynamics._sinc_half)."""
    if abs(a) < _SMALL:
        return 1.0 - a * a / 6.0, -a / 3.0
    return math.sin(a) / a, (a * math.cos(a) - math.sin(a)) / (a * a)


@njit(cache=True)
def _sinc(a):
    """``sin(a)/a`` as ``np.sinc(a / pi)`` (1 at 0)."""
    if a == 0.0:
        return 1.0
    y = math.pi * (a * (1.0 / math.pi))
    return math.sin(y) / y


@njit(cache=True)
def rollout(x0, U, dts):
    """:func:`armstone.control.dynamics.rollout`: states (N + 1, nx) from ``x0`` holding ``U``."""
    N, nx = U.shape
    X = np.empty((N + 1, nx))
    X[0] = x0
    for j in range(2, nx):
        acc = x0[j]
        for k in range(N):
            acc += U[k, j] * dts[k]
            X[k + 1, j] = acc
    px, py = x0[0], x0[1]
    for k in range(N):
        a = 0.5 * U[k, 2] * dts[k]
        s = _sinc(a)
        phi = X[k, 2] + a
        c, si = math.cos(phi), math.sin(phi)
        kk = dts[k] * s
        px += kk * (c * U[k, 0] - si * U[k, 1])
        py += kk * (si * U[k, 0] + c * U[k, 1])
        X[k + 1, 0] = px
        X[k + 1, 1] = py
    return X


@njit(cache=True)
def linearize(X, U, dts):
    """:func:`armstone.control.dynamics.linearize` on ``X`` (N, nx) (the interval starts)."""
    N, nx = X.shape
    A = np.zeros((N, nx, nx))
    B = np.zeros((N, nx, nx))
    Bi = np.zeros((N, nx, nx))
    for k in range(N):
        dt = dts[k]
        a = 0.5 * U[k, 2] * dt
        s, ds = _sinc_half(a)
        phi = X[k, 2] + a
        c, si = math.cos(phi), math.sin(phi)
        vx, vy = U[k, 0], U[k, 1]
        rv0, rv1 = c * vx - si * vy, si * vx + c * vy
        rj0, rj1 = -si * vx - c * vy, c * vx - si * vy
        for i in range(nx):
            A[k, i, i] = 1.0
        A[k, 0, 2] = (dt * s) * rj0
        A[k, 1, 2] = (dt * s) * rj1
        kk = dt * s
        B[k, 0, 0], B[k, 0, 1] = kk * c, -kk * si
        B[k, 1, 0], B[k, 1, 1] = kk * si, kk * c
        h = 0.5 * dt * dt
        B[k, 0, 2] = h * (ds * rv0 + s * rj0)
        B[k, 1, 2] = h * (ds * rv1 + s * rj1)
        for i in range(2, nx):
            B[k, i, i] = dt
            Bi[k, i, i] = 1.0 / dt
        ik = 1.0 / kk
        Bi[k, 0, 0], Bi[k, 0, 1] = ik * c, ik * si
        Bi[k, 1, 0], Bi[k, 1, 1] = -ik * si, ik * c
        Bi[k, 0, 2] = -(Bi[k, 0, 0] * B[k, 0, 2] + Bi[k, 0, 1] * B[k, 1, 2]) / dt
        Bi[k, 1, 2] = -(Bi[k, 1, 0] * B[k, 0, 2] + Bi[k, 1, 1] * B[k, 1, 2]) / dt
    return A, B, Bi


@njit(cache=True)
def arm_chain(qk, o, Ro, R, Rp, p, z, pj):
    """The arm chain at joints ``qk`` (n,), in the arm frame: ``R``, ``p`` become the last joint
    frame's rotation and origin, ``z[i]``, ``pj[i]`` joint i's axis and origin (``Rp`` is scratch)."""
    n = o.shape[0]
    for i in range(n):
        if i == 0:
            for a in range(3):
                p[a] = o[0, a]
                for b in range(3):
                    Rp[a, b] = Ro[0, a, b]
        else:
            for a in range(3):
                p[a] += R[a, 0] * o[i, 0] + R[a, 1] * o[i, 1] + R[a, 2] * o[i, 2]
            for a in range(3):
                for b in range(3):
                    Rp[a, b] = R[a, 0] * Ro[i, 0, b] + R[a, 1] * Ro[i, 1, b] + R[a, 2] * Ro[i, 2, b]
        ci, si = math.cos(qk[i]), math.sin(qk[i])
        for a in range(3):
            R[a, 0] = ci * Rp[a, 0] + si * Rp[a, 1]
            R[a, 1] = ci * Rp[a, 1] - si * Rp[a, 0]
            R[a, 2] = Rp[a, 2]
            z[i, a] = Rp[a, 2]
            pj[i, a] = p[a]


@njit(cache=True)
def world2nozzle_jacobian(base, q, o, Ro, tip_p, tip_R, b2a_R, b2a_p):
    """:meth:`armstone.robot.kinematics.WholeBodyKinematics.world2nozzle_jacobian` for a chain
    whose joint frames have their axis on z (``ArmKinematics._prepare``'s ``_o``, ``_Ro``).

    Returns ``T`` (m, 4, 4) and ``J`` (m, 6, 3 + n).
    """
    m, n = q.shape
    T = np.zeros((m, 4, 4))
    J = np.zeros((m, 6, 3 + n))
    R = np.empty((3, 3))
    Rp = np.empty((3, 3))
    p = np.empty(3)
    z = np.empty((n, 3))
    pj = np.empty((n, 3))
    for k in range(m):
        arm_chain(q[k], o, Ro, R, Rp, p, z, pj)
        pt = np.empty(3)
        Rt = np.empty((3, 3))
        for a in range(3):
            pt[a] = p[a] + R[a, 0] * tip_p[0] + R[a, 1] * tip_p[1] + R[a, 2] * tip_p[2]
            for b in range(3):
                Rt[a, b] = R[a, 0] * tip_R[0, b] + R[a, 1] * tip_R[1, b] + R[a, 2] * tip_R[2, b]
        # world2arm
        cy, sy = math.cos(base[k, 2]), math.sin(base[k, 2])
        Wr = np.empty((3, 3))
        Wp = np.empty(3)
        for b in range(3):
            Wr[0, b] = cy * b2a_R[0, b] - sy * b2a_R[1, b]
            Wr[1, b] = sy * b2a_R[0, b] + cy * b2a_R[1, b]
            Wr[2, b] = b2a_R[2, b]
        Wp[0] = cy * b2a_p[0] - sy * b2a_p[1] + base[k, 0]
        Wp[1] = sy * b2a_p[0] + cy * b2a_p[1] + base[k, 1]
        Wp[2] = b2a_p[2]
        for a in range(3):
            for b in range(3):
                T[k, a, b] = Wr[a, 0] * Rt[0, b] + Wr[a, 1] * Rt[1, b] + Wr[a, 2] * Rt[2, b]
            T[k, a, 3] = Wr[a, 0] * pt[0] + Wr[a, 1] * pt[1] + Wr[a, 2] * pt[2] + Wp[a]
        T[k, 3, 3] = 1.0
        J[k, 0, 0] = 1.0
        J[k, 1, 1] = 1.0
        J[k, 0, 2] = -(T[k, 1, 3] - base[k, 1])
        J[k, 1, 2] = T[k, 0, 3] - base[k, 0]
        J[k, 5, 2] = 1.0
        for i in range(n):
            r0, r1, r2 = pt[0] - pj[i, 0], pt[1] - pj[i, 1], pt[2] - pj[i, 2]
            z0, z1, z2 = z[i, 0], z[i, 1], z[i, 2]
            v0, v1, v2 = z1 * r2 - z2 * r1, z2 * r0 - z0 * r2, z0 * r1 - z1 * r0
            for a in range(3):
                J[k, a, 3 + i] = Wr[a, 0] * v0 + Wr[a, 1] * v1 + Wr[a, 2] * v2
                J[k, 3 + a, 3 + i] = Wr[a, 0] * z0 + Wr[a, 1] * z1 + Wr[a, 2] * z2
    return T, J


@njit(cache=True)
def lerp_series(t, inv_span, v, dv, tq):
    """``_Series.lerp`` of :mod:`armstone.control.reference` (at least two samples): the values
    ``v`` (k, d) at the query times ``tq`` (m,), held at the ends."""
    m, d = tq.shape[0], v.shape[1]
    out = np.empty((m, d))
    last = t.shape[0] - 2
    for a in range(m):
        i = np.searchsorted(t, tq[a], side="right") - 1
        i = min(max(i, 0), last)
        w = (tq[a] - t[i]) * inv_span[i]
        w = min(max(w, 0.0), 1.0)
        for c in range(d):
            out[a, c] = v[i, c] + w * dv[i, c]
    return out


@njit(cache=True)
def warm_start(prev_t, prev_u, t_nodes):
    """``WholeBodyMPC._warm_start``: the previous plan's inputs at the middle of each new interval
    (its last one held)."""
    N = t_nodes.shape[0] - 1
    out = np.empty((N, prev_u.shape[1]))
    last = prev_u.shape[0] - 1
    for i in range(N):
        k = np.searchsorted(prev_t, 0.5 * (t_nodes[i] + t_nodes[i + 1]), side="right") - 1
        out[i] = prev_u[min(max(k, 0), last)]
    return out


@njit(cache=True)
def policy_evaluate(t_nodes, x_nom, u_ff, K, u_lower, u_upper, t, x):
    """:meth:`armstone.control.policy.Policy.evaluate` (its checks stay in Python): the clipped
    ``u_k + K_k (x - x_nom(t))`` of the interval holding ``t``."""
    n = u_ff.shape[0]
    nx = x.shape[0]
    k = np.searchsorted(t_nodes, t, side="right") - 1
    k = min(max(k, 0), n - 1)
    tau = min(max(t - t_nodes[k], 0.0), t_nodes[k + 1] - t_nodes[k])
    a = 0.5 * u_ff[k, 2] * tau
    s = 1.0 - a * a / 6.0 if abs(a) < 1e-4 else math.sin(a) / a
    phi = x_nom[k, 2] + a
    c, si = math.cos(phi), math.sin(phi)
    dx = np.empty(nx)
    for i in range(nx):
        dx[i] = x[i] - (x_nom[k, i] + u_ff[k, i] * tau)
    dx[0] = x[0] - (x_nom[k, 0] + tau * s * (c * u_ff[k, 0] - si * u_ff[k, 1]))
    dx[1] = x[1] - (x_nom[k, 1] + tau * s * (si * u_ff[k, 0] + c * u_ff[k, 1]))
    dx[2] = (dx[2] + math.pi) % (2.0 * math.pi) - math.pi
    u = np.empty(nx)
    for i in range(nx):
        acc = 0.0
        for j in range(nx):
            acc += K[k, i, j] * dx[j]
        v = u_ff[k, i] + acc
        u[i] = min(max(v, u_lower[i]), u_upper[i])
    return u


@njit(cache=True)
def _matmul_into(out, a, b):
    """``out = a @ b`` for square blocks, the inner loop over contiguous columns."""
    n = a.shape[0]
    for i in range(n):
        for j in range(n):
            out[i, j] = 0.0
        for l in range(n):
            ail = a[i, l]
            if ail != 0.0:
                for j in range(n):
                    out[i, j] += ail * b[l, j]


@njit(cache=True)
def _matTmul_into(out, a, b):
    """``out = a^T @ b`` for square blocks."""
    n = a.shape[0]
    for i in range(n):
        for j in range(n):
            out[i, j] = 0.0
    for l in range(n):
        for i in range(n):
            ali = a[l, i]
            if ali != 0.0:
                for j in range(n):
                    out[i, j] += ali * b[l, j]


@njit(cache=True)
def _cholesky_into(L, S):
    """Lower Cholesky factor of the symmetric block ``S`` (its lower triangle); False if not
    positive definite."""
    n = S.shape[0]
    for j in range(n):
        d = S[j, j]
        for l in range(j):
            d -= L[j, l] * L[j, l]
        if not d > 0.0:
            return False
        d = math.sqrt(d)
        L[j, j] = d
        for i in range(j + 1, n):
            acc = S[i, j]
            for l in range(j):
                acc -= L[i, l] * L[j, l]
            L[i, j] = acc / d
        for i in range(j):
            L[i, j] = 0.0
    return True


@njit(cache=True)
def solve_band(A, M, R, Q, q, r):
    """The whole banded solve of :func:`armstone.control.gauss_newton.solve_banded` in one pass:
    assembly, block Cholesky of the reversed block-tridiagonal Hessian (the factor is unique: the
    same as LAPACK's ``dpbtrf`` to rounding), the two triangular solves and the gains.

    Returns ``ok`` (False: not positive definite), ``dx`` (N + 1, nx), ``du`` (N, nx), ``K``
    (N, nx, nx) and the model change ``0.5 g^T sol``.
    """
    N, nx, _ = A.shape
    W = np.empty((N, nx, nx))
    WA = np.empty((N, nx, nx))
    Mr = np.empty((N, nx))
    T1 = np.empty((nx, nx))
    for k in range(N):
        _matmul_into(T1, R[k], M[k])
        _matTmul_into(W[k], M[k], T1)
        _matmul_into(WA[k], W[k], A[k])
        for i in range(nx):
            acc = 0.0
            for l in range(nx):
                acc += M[k, l, i] * r[k, l]
            Mr[k, i] = acc
    # reversed blocks: block j is node N - j (row k = N - 1 - j)
    Lb = np.zeros((N, nx, nx))  # diagonal blocks of the factor
    Lo = np.zeros((N, nx, nx))  # Lo[j] = block (j + 1, j) of the factor
    g = np.empty((N, nx))  # reversed gradient
    S = np.empty((nx, nx))
    D = np.empty((nx, nx))
    for j in range(N):
        k = N - 1 - j
        for i in range(nx):
            gi = q[k, i] + Mr[k, i]
            if k < N - 1:
                for l in range(nx):
                    gi -= A[k + 1, l, i] * Mr[k + 1, l]
            g[j, i] = gi
        # diagonal block: Q_k + W_k (+ A_{k+1}^T W_{k+1} A_{k+1})
        if k < N - 1:
            _matTmul_into(D, A[k + 1], WA[k + 1])
            for a in range(nx):
                for b in range(nx):
                    D[a, b] += Q[k, a, b] + W[k, a, b]
        else:
            for a in range(nx):
                for b in range(nx):
                    D[a, b] = Q[k, a, b] + W[k, a, b]
        if j > 0:  # Schur complement: minus Lo[j-1] Lo[j-1]^T
            for a in range(nx):
                for b in range(a + 1):
                    acc = 0.0
                    for l in range(nx):
                        acc += Lo[j - 1, a, l] * Lo[j - 1, b, l]
                    D[a, b] -= acc
        for a in range(nx):
            for b in range(a + 1):
                S[a, b] = D[a, b]
        if not _cholesky_into(Lb[j], S):
            return False, np.zeros((N + 1, nx)), np.zeros((N, nx)), np.zeros((N, nx, nx)), 0.0
        if j < N - 1:
            # block (j + 1, j) of the Hessian couples node k + 1 (block j) with node k (block
            # j + 1): O = -(W_k A_k)^T; the factor's block is O Lb[j]^-T, one row at a time
            for a in range(nx):
                for c in range(nx):
                    acc = -WA[k, c, a]
                    for l in range(c):
                        acc -= Lo[j, a, l] * Lb[j, c, l]
                    Lo[j, a, c] = acc / Lb[j, c, c]
    # L y = -g, then L^T x = y
    y = np.empty((N, nx))
    for j in range(N):
        for a in range(nx):
            acc = -g[j, a]
            if j > 0:
                for l in range(nx):
                    acc -= Lo[j - 1, a, l] * y[j - 1, l]
            for l in range(a):
                acc -= Lb[j, a, l] * y[j, l]
            y[j, a] = acc / Lb[j, a, a]
    x = np.empty((N, nx))
    for j in range(N - 1, -1, -1):
        for a in range(nx - 1, -1, -1):
            acc = y[j, a]
            if j < N - 1:
                for l in range(nx):
                    acc -= Lo[j, l, a] * x[j + 1, l]
            for l in range(a + 1, nx):
                acc -= Lb[j, l, a] * x[j, l]
            x[j, a] = acc / Lb[j, a, a]
    change = 0.0
    for j in range(N):
        for a in range(nx):
            change += g[j, a] * x[j, a]
    dx = np.zeros((N + 1, nx))
    for k in range(N):
        for i in range(nx):
            dx[k + 1, i] = x[N - 1 - k, i]
    du = np.empty((N, nx))
    e = np.empty(nx)
    for k in range(N):
        for i in range(nx):
            acc = dx[k + 1, i]
            for l in range(nx):
                acc -= A[k, i, l] * dx[k, l]
            e[i] = acc
        for i in range(nx):
            acc = 0.0
            for l in range(nx):
                acc += M[k, i, l] * e[l]
            du[k, i] = acc
    # gains K_k = M_k (S^-1 W_k A_k - A_k), S = L L^T of node k + 1's block
    K = np.empty((N, nx, nx))
    Y = np.empty((nx, nx))
    for k in range(N):
        L = Lb[N - 1 - k]
        for i in range(nx):
            for c in range(nx):
                acc = WA[k, i, c]
                for l in range(i):
                    acc -= L[i, l] * Y[l, c]
                Y[i, c] = acc / L[i, i]
        for i in range(nx - 1, -1, -1):
            for c in range(nx):
                acc = Y[i, c]
                for l in range(i + 1, nx):
                    acc -= L[l, i] * Y[l, c]
                Y[i, c] = acc / L[i, i]
        for i in range(nx):
            for c in range(nx):
                Y[i, c] -= A[k, i, c]
        _matmul_into(K[k], M[k], Y)
    return True, dx, du, K, 0.5 * change


@njit(cache=True)
def _barrier(z, mu, delta):
    """:func:`armstone.control.barrier.relaxed_log_barrier` of one margin."""
    if z > delta:
        return -mu * math.log(z), -mu / z, mu / (z * z)
    t = (z - 2.0 * delta) / delta
    return mu * (0.5 * (t * t - 1.0) - math.log(delta)), mu * t / delta, mu / (delta * delta)


@njit(cache=True)
def _nozzle_quat_error(T, Rd, e, M):
    """:func:`armstone.control.orientation_error.nozzle_frame_quat_error` of one node: ``e`` (3,)
    and ``d e / d omega`` into ``M`` (3, 3). Shepperd's rule as the numpy reference picks it."""
    m = np.empty(9)
    for i in range(3):
        for j in range(3):
            m[3 * i + j] = T[0, i] * Rd[0, j] + T[1, i] * Rd[1, j] + T[2, i] * Rd[2, j]
    f = np.empty(10)
    f[0] = 1.0 + m[0] + m[4] + m[8]
    f[1] = 1.0 + m[0] - m[4] - m[8]
    f[2] = 1.0 - m[0] + m[4] - m[8]
    f[3] = 1.0 - m[0] - m[4] + m[8]
    f[4] = m[7] - m[5]
    f[5] = m[2] - m[6]
    f[6] = m[3] - m[1]
    f[7] = m[1] + m[3]
    f[8] = m[2] + m[6]
    f[9] = m[5] + m[7]
    best = 0
    for i in range(1, 4):
        if f[i] > f[best]:
            best = i
    if best == 0:
        w, x, y, z = f[0], f[4], f[5], f[6]
    elif best == 1:
        w, x, y, z = f[4], f[1], f[7], f[8]
    elif best == 2:
        w, x, y, z = f[5], f[7], f[2], f[9]
    else:
        w, x, y, z = f[6], f[8], f[9], f[3]
    d = 2.0 * math.sqrt(f[best])
    w, x, y, z = w / d, x / d, y / d, z / d
    if w < 0.0:
        w, x, y, z = -w, -x, -y, -z
    e[0], e[1], e[2] = x, y, z
    # ([v]x - w I) / 2, times R_e^T
    S = np.empty((3, 3))
    S[0, 0], S[0, 1], S[0, 2] = -w, -z, y
    S[1, 0], S[1, 1], S[1, 2] = z, -w, -x
    S[2, 0], S[2, 1], S[2, 2] = -y, x, -w
    for i in range(3):
        for j in range(3):
            M[i, j] = 0.5 * (S[i, 0] * T[j, 0] + S[i, 1] * T[j, 1] + S[i, 2] * T[j, 2])


@njit(cache=True)
def cost_model(X, U, dts, T, J, ee_xyz, ee_R, base_ref, r_minus, r_plus, w_res, w_base, r_diag, q_lower, q_upper,
               qd_max, mu, delta, sig, quadratic, regions, form_abs, frame_reference, model):
    """:meth:`armstone.control.costs.WholeBodyCost._run` in one pass over the nodes.

    ``base_ref``, ``r_minus``, ``r_plus`` (N + 1, 3) are read only when ``quadratic`` or
    ``regions``; ``J`` only when ``model``. Returns ``sums`` (7,) of :data:`costs.TERMS`, per-node
    ``ee_err`` and ``tilt`` (N + 1,), ``node0`` (6,): base_region, its margin, joint_position, its
    margin, joint_velocity, its margin; and, when ``model``, ``Q``, ``g``, ``R``, ``r``.
    """
    N, nx = U.shape
    n = nx - 3
    nz_r = 0 if not regions else (3 if form_abs else 6)
    sums = np.zeros(7)
    ee_err = np.empty(N + 1)
    tilt = np.empty(N + 1)
    node0 = np.full(6, np.nan)
    Q = np.zeros((N, nx, nx))
    g = np.zeros((N, nx))
    R = np.zeros((N, nx, nx))
    r = np.zeros((N, nx))
    e = np.empty(3)
    Mq = np.empty((3, 3))
    res = np.empty(6)
    Jr = np.empty((6, nx))
    eb = np.zeros(3)
    er = np.zeros(3)
    zr = np.empty(6)
    dzde = np.empty(6)
    for k in range(N + 1):
        row = k - 1  # Q, g row of node k (k >= 1)
        dt = dts[row] if k >= 1 else 0.0
        _nozzle_quat_error(T[k], ee_R[k], e, Mq)
        for a in range(3):
            res[a] = T[k, a, 3] - ee_xyz[k, a]
            res[3 + a] = e[a]
        ee_err[k] = math.sqrt(res[0] * res[0] + res[1] * res[1] + res[2] * res[2])
        tilt[k] = math.sqrt(e[0] * e[0] + e[1] * e[1])
        c_pos = res[0] * res[0] * w_res[0] + res[1] * res[1] * w_res[1] + res[2] * res[2] * w_res[2]
        c_ori = res[3] * res[3] * w_res[3] + res[4] * res[4] * w_res[4] + res[5] * res[5] * w_res[5]
        if model and k >= 1:
            for j in range(nx):
                for a in range(3):
                    Jr[a, j] = J[k, a, j]
                for a in range(3):
                    Jr[3 + a, j] = Mq[a, 0] * J[k, 3, j] + Mq[a, 1] * J[k, 4, j] + Mq[a, 2] * J[k, 5, j]
            for i in range(nx):
                acc_g = 0.0
                for a in range(6):
                    acc_g += (2.0 * dt) * w_res[a] * Jr[a, i] * res[a]
                g[row, i] = acc_g
                for j in range(nx):
                    acc = 0.0
                    for a in range(6):
                        acc += (2.0 * dt) * w_res[a] * Jr[a, i] * Jr[a, j]
                    Q[row, i, j] = acc
        # base error, in the world and in the regions' frame
        c_base = 0.0
        cD = 1.0
        sD = 0.0
        if quadratic or regions:
            eb[0] = X[k, 0] - base_ref[k, 0]
            eb[1] = X[k, 1] - base_ref[k, 1]
            eb[2] = ((X[k, 2] - base_ref[k, 2]) + math.pi) % (2.0 * math.pi) - math.pi
            er[0], er[1], er[2] = eb[0], eb[1], eb[2]
            if frame_reference:
                cD, sD = math.cos(base_ref[k, 2]), math.sin(base_ref[k, 2])
                er[0] = cD * eb[0] + sD * eb[1]
                er[1] = -sD * eb[0] + cD * eb[1]
            if quadratic:
                c_base = eb[0] * eb[0] * w_base[0] + eb[1] * eb[1] * w_base[1] + eb[2] * eb[2] * w_base[2]
                if model and k >= 1:
                    for a in range(3):
                        wb = 2.0 * dt * w_base[a]
                        g[row, a] += wb * eb[a]
                        Q[row, a, a] += wb
        # the region's barrier
        c_region = 0.0
        if regions:
            for a in range(3):
                if form_abs:
                    zr[a] = sig * (r_plus[k, a] - abs(er[a]))
                    dzde[a] = -sig * (1.0 if er[a] > 0 else (-1.0 if er[a] < 0 else 0.0))
                else:
                    zr[a] = sig * (r_plus[k, a] - er[a])
                    zr[3 + a] = sig * (r_minus[k, a] + er[a])
                    dzde[a] = -sig
                    dzde[3 + a] = sig
            gz = np.zeros(3)
            hz = np.zeros(3)
            for c in range(nz_r):
                B, dB, ddB = _barrier(zr[c], mu, delta)
                c_region += B
                a = c % 3
                gz[a] += dt * dB * dzde[c]
                hz[a] += dt * ddB * dzde[c] * dzde[c]
            if k == 0:
                node0[0] = c_region
                mm = np.inf
                for a in range(3):
                    mm = min(mm, r_plus[0, a] - er[a], r_minus[0, a] + er[a])
                node0[1] = mm
            if model and k >= 1:
                g[row, 2] += gz[2]
                Q[row, 2, 2] += hz[2]
                if not frame_reference:
                    g[row, 0] += gz[0]
                    g[row, 1] += gz[1]
                    Q[row, 0, 0] += hz[0]
                    Q[row, 1, 1] += hz[1]
                else:
                    # D = [[c, s], [-s, c]]: g += D^T gz, Q += D^T diag(hz) D
                    g[row, 0] += cD * gz[0] - sD * gz[1]
                    g[row, 1] += sD * gz[0] + cD * gz[1]
                    Q[row, 0, 0] += cD * hz[0] * cD + sD * hz[1] * sD
                    Q[row, 0, 1] += cD * hz[0] * sD - sD * hz[1] * cD
                    Q[row, 1, 0] += sD * hz[0] * cD - cD * hz[1] * sD
                    Q[row, 1, 1] += sD * hz[0] * sD + cD * hz[1] * cD
        # joint position limits
        c_joint = 0.0
        zmin = np.inf
        for j in range(n):
            zl = X[k, 3 + j] - q_lower[j]
            zu = q_upper[j] - X[k, 3 + j]
            Bl, dBl, ddBl = _barrier(zl, mu, delta)
            Bu, dBu, ddBu = _barrier(zu, mu, delta)
            c_joint += Bl + Bu
            zmin = min(zmin, zl, zu)
            if model and k >= 1:
                g[row, 3 + j] += dt * dBl - dt * dBu
                Q[row, 3 + j, 3 + j] += dt * ddBl + dt * ddBu
        if k == 0:
            node0[2] = c_joint
            node0[3] = zmin
        if k >= 1:
            sums[0] += dt * c_pos
            sums[1] += dt * c_ori
            sums[2] += dt * c_base
            sums[3] += dt * c_region
            sums[4] += dt * c_joint
        # inputs of interval k: joint velocity barriers and u^T R u
        if k < N:
            dti = dts[k]
            c_vel = 0.0
            c_in = 0.0
            vmin = np.inf
            for j in range(n):
                qd = U[k, 3 + j]
                zu = qd_max[j] - qd
                zl = qd + qd_max[j]
                Bu, dBu, ddBu = _barrier(zu, mu, delta)
                Bl, dBl, ddBl = _barrier(zl, mu, delta)
                c_vel += Bu + Bl
                vmin = min(vmin, zu, zl)
                if model:
                    r[k, 3 + j] += dti * dBl - dti * dBu
                    R[k, 3 + j, 3 + j] += dti * ddBu + dti * ddBl
            for j in range(nx):
                c_in += U[k, j] * U[k, j] * r_diag[j]
                if model:
                    r[k, j] += 2.0 * dti * r_diag[j] * U[k, j]
                    R[k, j, j] += 2.0 * dti * r_diag[j]
            if k == 0:
                node0[4] = c_vel
                node0[5] = vmin
            sums[5] += dti * c_vel
            sums[6] += dti * c_in
    return sums, ee_err, tilt, node0, Q, g, R, r


@njit(cache=True)
def print_clearance_terms(T, J, dts, heights, x0, y0, inv_cell, clearance, activation, mu, delta, model, g, Q):
    """:func:`armstone.control.print_clearance.clearance_terms` in one pass: the term's total, its
    value at node 0 and the nozzle's height above the print there; ``g``, ``Q`` updated in place
    when ``model``."""
    N = dts.shape[0]
    nx = J.shape[2]
    gx, gy = heights.shape
    Ba, dBa = -mu * math.log(activation), -mu / activation
    total, f0, above0 = 0.0, 0.0, 0.0
    dz = np.empty(nx)
    for k in range(N + 1):
        px, py, pz = T[k, 0, 3], T[k, 1, 3], T[k, 2, 3]
        rx, ry = (px - x0) * inv_cell, (py - y0) * inv_cell
        fx, fy = min(max(rx, 0.0), gx - 1.0), min(max(ry, 0.0), gy - 1.0)
        i, j = min(int(fx), gx - 2), min(int(fy), gy - 2)
        tx, ty = fx - i, fy - j
        h00, h10, h01, h11 = heights[i, j], heights[i + 1, j], heights[i, j + 1], heights[i + 1, j + 1]
        h = (1 - tx) * ((1 - ty) * h00 + ty * h01) + tx * ((1 - ty) * h10 + ty * h11)
        above = pz - h
        z = above - clearance
        if k == 0:
            above0 = above
        if z >= activation:
            continue
        B, dB, ddB = _barrier(z, mu, delta)
        f = B - Ba - dBa * (z - activation)
        if k == 0:
            f0 = f
            continue
        dt = dts[k - 1]
        total += dt * f
        if not model:
            continue
        hx = ((1 - ty) * (h10 - h00) + ty * (h11 - h01)) * inv_cell if 0.0 < rx < gx - 1.0 else 0.0
        hy = ((1 - tx) * (h01 - h00) + tx * (h11 - h10)) * inv_cell if 0.0 < ry < gy - 1.0 else 0.0
        for a in range(nx):
            dz[a] = J[k, 2, a] - hx * J[k, 0, a] - hy * J[k, 1, a]
        w1, w2 = dt * (dB - dBa), dt * ddB
        row = k - 1
        for a in range(nx):
            g[row, a] += w1 * dz[a]
            if dz[a] != 0.0:
                for b in range(nx):
                    Q[row, a, b] += w2 * dz[a] * dz[b]
    return total, f0, above0


def warm_up() -> float:
    """Compile (or load from the cache) every kernel on tiny inputs; the seconds it took."""
    t0 = time.perf_counter()
    nx, N, n = 9, 3, 6
    x0 = np.zeros(nx)
    U = np.full((N, nx), 0.01)
    dts = np.full(N, 0.05)
    X = rollout(x0, U, dts)
    A, B, Bi = linearize(X[:-1], U, dts)
    eye = np.broadcast_to(np.eye(nx), (N, nx, nx)).copy()
    world2nozzle_jacobian(X[:, :3].copy(), X[:, 3:].copy(), np.zeros((n, 3)), np.broadcast_to(np.eye(3), (n, 3, 3)).copy(),
                          np.zeros(3), np.eye(3), np.eye(3), np.zeros(3))
    solve_band(A, Bi, eye, eye, np.zeros((N, nx)), np.zeros((N, nx)))
    lerp_series(dts.cumsum(), np.ones(N), X[:N], np.ones((N, nx)), dts)
    warm_start(dts.cumsum(), U, dts.cumsum())
    policy_evaluate(np.concatenate((np.zeros(1), dts.cumsum())), X, U, A, -np.ones(nx), np.ones(nx), 0.01, x0)
    T = np.broadcast_to(np.eye(4), (N + 1, 4, 4)).copy()
    Jz = np.zeros((N + 1, 6, nx))
    b = np.zeros((N + 1, 3))
    for flags in ((True, True, False, False, True), (False, False, False, False, False), (True, True, True, True, True)):
        cost_model(X, U, dts, T, Jz, b, T[:, :3, :3].copy(), b, b + 1.0, b + 1.0, np.ones(6), np.ones(3), np.ones(nx),
                   -np.ones(n), np.ones(n), np.ones(n), 0.005, 1e-4, 25.0, *flags)
    for model in (True, False):
        print_clearance_terms(T, Jz, dts, np.zeros((3, 3)), 0.0, 0.0, 200.0, 0.004, 0.003, 0.005, 1e-4, model,
                              np.zeros((N, nx)), np.zeros((N, nx, nx)))
    return time.perf_counter() - t0


class CompiledKinematics:
    """:class:`armstone.robot.kinematics.WholeBodyKinematics` through :func:`world2nozzle_jacobian`
    (the same chain constants, the same results to rounding)."""

    def __init__(self, kinematics) -> None:
        arm = kinematics.arm
        self.n = arm.n
        self._args = (np.ascontiguousarray(arm._o), np.ascontiguousarray(arm._Ro), np.ascontiguousarray(arm._tip_p),
                      np.ascontiguousarray(arm._tip_R), np.ascontiguousarray(kinematics.base2arm[:3, :3]),
                      np.ascontiguousarray(kinematics.base2arm[:3, 3]))

    def world2nozzle_jacobian(self, base_xyyaw: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Poses (m, 4, 4) and Jacobians (m, 6, 3 + n) of ``base_xyyaw`` (m, 3), ``q`` (m, n)."""
        return world2nozzle_jacobian(np.ascontiguousarray(base_xyyaw, dtype=np.float64),
                                     np.ascontiguousarray(q, dtype=np.float64), *self._args)

    def world2nozzle(self, base_xyyaw: np.ndarray, q: np.ndarray) -> np.ndarray:
        """Poses only, (m, 4, 4)."""
        return self.world2nozzle_jacobian(base_xyyaw, q)[0]


if __name__ == "__main__":  # scripts/setup.sh: compile into numba's cache
    print(f"armstone.control.kernels: compiled or loaded in {warm_up():.2f} s")
