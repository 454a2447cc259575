"""The Gauss-Newton subproblem of the MPC and its banded solver.

Around a trajectory ``(X, U)`` that satisfies the model, the step ``(dx, du)`` minimises the
quadratic model of the cost subject to the linearised dynamics::

    min  sum_k 1/2 du_k^T R_k du_k + r_k^T du_k + sum_{k>=1} 1/2 dx_k^T Q_k dx_k + q_k^T dx_k
    s.t. dx_{k+1} = A_k dx_k + B_k du_k,  dx_0 = 0

The model is fully actuated (``B_k`` is square and invertible), so the inputs can be eliminated,
``du_k = B_k^-1 (dx_{k+1} - A_k dx_k)``, leaving an unconstrained problem in ``dx_1 .. dx_N``
whose Hessian is block tridiagonal and positive definite (``R_k`` is). It is stored as one band
and solved with a single LAPACK banded Cholesky (``dpbtrf``/``dpbtrs``), with the nodes in reverse
order so that the factor's diagonal blocks are the Schur complements of the tail problems:
``S_{k+1} = V_{k+1} + B_k^-T R_k B_k^-1``, with ``V`` the Riccati cost-to-go. They give the same
time-varying feedback gains a Riccati (SLQ/iLQR) backward pass gives,
``K_k = B_k^-1 (S_{k+1}^-1 W_k A_k - A_k)``, ``W_k = B_k^-T R_k B_k^-1``, with no Python loop
over the nodes.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np


@dataclass
class GNSubproblem:
    """Linearised dynamics and quadratic cost model over N intervals.

    Attributes
    ----------
    A, B, B_inv : ndarray, shape (N, nx, nx)
        ``dx_{k+1} = A_k dx_k + B_k du_k``.
    Q : ndarray, shape (N, nx, nx)
        State Hessian at node ``k + 1`` (row ``k``).
    q : ndarray, shape (N, nx)
    R : ndarray, shape (N, nx, nx)
        Input Hessian on interval ``k``; positive definite.
    r : ndarray, shape (N, nx)
    """

    A: np.ndarray
    B: np.ndarray
    B_inv: np.ndarray
    Q: np.ndarray
    q: np.ndarray
    R: np.ndarray
    r: np.ndarray

    @property
    def shape(self) -> tuple[int, int]:
        return self.A.shape[0], self.A.shape[1]

    def model_change(self, dx: np.ndarray, du: np.ndarray) -> float:
        """Change of the quadratic model for a step ``dx`` (N + 1, nx), ``du`` (N, nx)."""
        d1 = dx[1:]
        return float(
            np.sum(self.q * d1)
            + 0.5 * np.einsum("ni,nij,nj->", d1, self.Q, d1)
            + np.sum(self.r * du)
            + 0.5 * np.einsum("ni,nij,nj->", du, self.R, du)
        )


@dataclass
class GNStep:
    """A solved subproblem.

    Attributes
    ----------
    dx : ndarray, shape (N + 1, nx)
        State step (``dx[0] = 0``).
    du : ndarray, shape (N, nx)
        Input step.
    K : ndarray, shape (N, nx, nx)
        Feedback gains: the optimal ``du_k`` changes by ``K_k e`` when ``dx_k`` changes by ``e``.
    model_change : float
        Change of the quadratic model along the step (negative unless already optimal).
    """

    dx: np.ndarray
    du: np.ndarray
    K: np.ndarray
    model_change: float


@lru_cache(maxsize=16)
def _band_indices(N: int, nx: int) -> tuple[np.ndarray, ...]:
    """Where the blocks of the reversed block-tridiagonal Hessian go in LAPACK's lower band."""
    r, c = np.tril_indices(nx)
    rows_d = np.broadcast_to(r - c, (N, r.size))
    cols_d = np.arange(N)[:, None] * nx + c[None, :]
    rr, cc = np.meshgrid(np.arange(nx), np.arange(nx), indexing="ij")
    rr, cc = rr.ravel(), cc.ravel()
    rows_o = np.broadcast_to(nx + rr - cc, (N - 1, rr.size))
    cols_o = np.arange(N - 1)[:, None] * nx + cc[None, :]
    return rows_d.ravel(), cols_d.ravel(), r, c, rows_o.ravel(), cols_o.ravel(), rr, cc


_lapack = None


def lapack_module():
    """``scipy.linalg.lapack``, imported on first use (keeps ``import armstone.control`` light)."""
    global _lapack
    if _lapack is None:
        from scipy.linalg import lapack

        _lapack = lapack
    return _lapack


class SolveFailed(RuntimeError):
    """The subproblem's Hessian was not positive definite (non-finite data upstream)."""


def solve_banded_compiled(sub: GNSubproblem) -> GNStep:
    """:func:`solve_banded` in one compiled kernel (armstone.control.kernels.solve_band): the same
    assembly, a block Cholesky of the same band (the factor is unique), the same gains."""
    from armstone.control.kernels import solve_band

    ok, dx, du, K, change = solve_band(sub.A, sub.B_inv, sub.R, sub.Q, sub.q, sub.r)
    if not ok:
        raise SolveFailed("banded Cholesky failed: the Hessian is not positive definite")
    if not (np.isfinite(dx).all() and np.isfinite(du).all()):
        raise SolveFailed("banded solve failed: non-finite data in the subproblem")
    return GNStep(dx=dx, du=du, K=K, model_change=float(change))


def solve_banded(sub: GNSubproblem) -> GNStep:
    """Solve the subproblem by input elimination and one banded Cholesky; see the module doc."""
    lapack = lapack_module()
    A, M, R = sub.A, sub.B_inv, sub.R
    N, nx = sub.shape
    MT = np.swapaxes(M, -1, -2)
    W = MT @ R @ M  # (N, nx, nx)
    WA = W @ A
    Hd = sub.Q + W
    Hd[:-1] += np.swapaxes(A[1:], -1, -2) @ WA[1:]
    Mr = np.einsum("nji,nj->ni", M, sub.r)
    g = sub.q + Mr
    g[:-1] -= np.einsum("nji,nj->ni", A[1:], Mr[1:])
    # reversed order: block j is node N - j; off-diagonal block (j + 1, j) = H[N-j-1, N-j]
    Hd_rev = Hd[::-1]
    Ho_rev = -np.swapaxes(WA[1:][::-1], -1, -2)
    rows_d, cols_d, r, c, rows_o, cols_o, rr, cc = _band_indices(N, nx)
    ab = np.zeros((2 * nx, N * nx), order="F")
    ab[rows_d, cols_d] = Hd_rev[:, r, c].ravel()
    if N > 1:
        ab[rows_o, cols_o] = Ho_rev[:, rr, cc].ravel()
    cfac, info = lapack.dpbtrf(ab, lower=1)
    if info != 0:
        raise SolveFailed(f"banded Cholesky failed (info = {info}): the Hessian is not positive definite")
    g_rev = g[::-1].ravel()
    sol, info = lapack.dpbtrs(cfac, -g_rev, lower=1)
    if info != 0 or not np.isfinite(sol).all():
        raise SolveFailed(f"banded solve failed (info = {info}): non-finite data in the subproblem")
    dx = np.zeros((N + 1, nx))
    dx[1:] = sol.reshape(N, nx)[::-1]
    du = np.einsum("nij,nj->ni", M, dx[1:] - np.einsum("nij,nj->ni", A, dx[:-1]))
    # gains from the factor's diagonal blocks: S_{node} = L_jj L_jj^T
    L = np.zeros((N, nx, nx))
    L[:, r, c] = cfac[rows_d, cols_d].reshape(N, r.size)
    L = L[::-1]  # node 1 .. N
    S = L @ np.swapaxes(L, -1, -2)
    K = M @ (np.linalg.solve(S, WA) - A)
    return GNStep(dx=dx, du=du, K=K, model_change=0.5 * float(g_rev @ sol))
