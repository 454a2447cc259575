"""The banded solver against the Riccati recursion and a QP solver on the same subproblem."""

from __future__ import annotations

import numpy as np
import pytest

from armstone.control.dynamics import linearize
from armstone.control.gauss_newton import GNSubproblem, SolveFailed, solve_banded
from armstone.control.reference_solvers import solve_qp, solve_riccati


def _subproblem(seed: int, N: int = 30, nx: int = 9, ill: bool = False) -> GNSubproblem:
    rng = np.random.default_rng(seed)
    x = rng.normal(size=(N, nx))
    u = rng.normal(size=(N, nx)) * 0.3
    dts = rng.uniform(0.02, 0.3, N)
    A, B, B_inv = linearize(x, u, dts)
    G = rng.normal(size=(N, 6, nx))  # a rank-6 Gauss-Newton term, as the end effector gives
    Q = np.swapaxes(G, 1, 2) @ G * rng.uniform(1, 300, (N, 1, 1))
    Q[:, range(nx), range(nx)] += rng.uniform(0, 1e-2, (N, nx))
    if ill:  # a violated region barrier: curvature ~ mu sigma^2 / delta^2
        Q[:, 0, 0] += 3e8 * dts
    R = np.zeros((N, nx, nx))
    R[:, range(nx), range(nx)] = rng.uniform(0.01, 2, (N, nx)) * dts[:, None]
    return GNSubproblem(A, B, B_inv, Q, rng.normal(size=(N, nx)), R, rng.normal(size=(N, nx)))


@pytest.mark.parametrize("seed", range(5))
def test_banded_equals_riccati(seed):
    sub = _subproblem(seed, ill=seed == 4)
    a, b = solve_banded(sub), solve_riccati(sub)
    scale = np.abs(b.du).max()
    np.testing.assert_allclose(a.du, b.du, atol=1e-9 * scale)
    np.testing.assert_allclose(a.dx, b.dx, atol=1e-9 * np.abs(b.dx).max())
    np.testing.assert_allclose(a.K, b.K, atol=1e-8 * np.abs(b.K).max())
    assert a.model_change == pytest.approx(b.model_change, rel=1e-9)
    assert a.model_change < 0


def test_step_is_the_model_minimum():
    """Any other step that satisfies the linear dynamics does worse on the model."""
    sub = _subproblem(7)
    step = solve_banded(sub)
    rng = np.random.default_rng(8)
    N, nx = sub.shape
    for _ in range(20):
        du = step.du + 1e-3 * rng.normal(size=(N, nx))
        dx = np.zeros((N + 1, nx))
        for k in range(N):
            dx[k + 1] = sub.A[k] @ dx[k] + sub.B[k] @ du[k]
        assert sub.model_change(dx, du) > step.model_change


def _dense_tail_first_input(sub: GNSubproblem, k: int, e: np.ndarray) -> np.ndarray:
    """Optimal du_k of the problem from node k on with dx_k = e, by dense condensing."""
    N, nx = sub.shape
    n = N - k
    # dx_{k+j} = Phi_j e + sum_{i<j} G[j, i] du_{k+i}, j = 1..n
    Phi = np.zeros((n + 1, nx, nx))
    Phi[0] = np.eye(nx)
    G = np.zeros((n + 1, n, nx, nx))
    for j in range(n):
        Phi[j + 1] = sub.A[k + j] @ Phi[j]
        G[j + 1] = np.einsum("ab,ibc->iac", sub.A[k + j], G[j])
        G[j + 1, j] = sub.B[k + j]
    H = np.zeros((n * nx, n * nx))
    g = np.zeros(n * nx)
    for j in range(1, n + 1):  # state cost of node k + j (row k + j - 1 of Q)
        Gj = np.concatenate(list(G[j]), axis=1)  # (nx, n nx)
        Qj = sub.Q[k + j - 1]
        H += Gj.T @ Qj @ Gj
        g += Gj.T @ (Qj @ (Phi[j] @ e) + sub.q[k + j - 1])
    for i in range(n):
        H[i * nx : (i + 1) * nx, i * nx : (i + 1) * nx] += sub.R[k + i]
        g[i * nx : (i + 1) * nx] += sub.r[k + i]
    return np.linalg.solve(H, -g)[:nx]


def test_gains_are_the_sensitivity_of_the_tail_solution():
    """K_k = d du_k / d dx_k for the problem from node k on, checked by dense condensing."""
    sub = _subproblem(9, N=12)
    step = solve_banded(sub)
    rng = np.random.default_rng(10)
    for k in (0, 4, 11):
        e = rng.normal(size=9)
        du0 = _dense_tail_first_input(sub, k, np.zeros(9))
        du1 = _dense_tail_first_input(sub, k, e)
        np.testing.assert_allclose(du1 - du0, step.K[k] @ e, rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(_dense_tail_first_input(sub, 0, np.zeros(9)), step.du[0], rtol=1e-8)


@pytest.mark.parametrize("backend", ["clarabel", "osqp"])
def test_qp_backends_agree(backend):
    import qpsolvers

    assert backend in qpsolvers.available_solvers  # both are dependencies (pyproject.toml)
    sub = _subproblem(11, N=15)
    a, c = solve_banded(sub), solve_qp(sub, backend)
    tol = 1e-6 if backend == "clarabel" else 1e-3
    np.testing.assert_allclose(c.du, a.du, atol=tol * np.abs(a.du).max())
    np.testing.assert_allclose(c.K, a.K, atol=1e-8 * np.abs(a.K).max())


def test_missing_backend_is_reported():
    with pytest.raises(SolveFailed, match="not installed"):
        solve_qp(_subproblem(0, N=3), "no-such-solver")


def test_non_finite_subproblem_fails_cleanly():
    sub = _subproblem(12, N=5)
    sub.Q[2, 0, 0] = np.nan
    with pytest.raises((SolveFailed, np.linalg.LinAlgError)):
        solve_banded(sub)
