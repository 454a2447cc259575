"""The MPC's clearance to the printed structure: a height map and a relaxed barrier on the nozzle.

The controller knows the print as a height map ``H(x, y)`` (the top of the material laid, or to be
laid, up to the current layer, floor at 0; built by :func:`armstone.sim.print_heights.print_height_map`
from the printed-volume model) and keeps the nozzle tip above it by ``clearance_m``. The margin of
a node is

    z_c = p_z - H(p_x, p_y) - clearance_m,    p the nozzle tip (world)

and its cost the relaxed log barrier of Eq. 4 (the joint limits' family, the paper's mu and
delta by default) *clipped at an activation distance* ``a``:

    f(z) = B(z) - B(a) - B'(a) (z - a)   for z < a,     0 for z >= a

so a nozzle riding ``a`` or more above its clearance feels nothing (the barrier's log would pull
on every node of every update otherwise: with mu = 5e-3 and 6 mm of margin that pull alone moves
the nozzle about 1.7 mm off its path against Q_ee = 250), while f is convex, once continuously
differentiable at ``a`` and relaxed (finite, quadratic) below ``delta``. ``H`` is bilinear on its
grid, so its gradient pushes the nozzle off a taller edge as well as up; the Gauss-Newton model
takes ``f''(z) (dz)(dz)^T`` with ``dz = J_z - H_x J_x - H_y J_y`` (the Jacobian rows of the tip's
position) and leaves out ``H``'s own curvature.

Only the nozzle tip is held off the print here: the links are at least the nozzle's length above
it (in this robot about 10 cm) and the structure a layered print leaves is never above the layer
being printed, so the tip is the body that can reach it; the plant checks the links as well
(:mod:`armstone.sim.print_clearance`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armstone.control.barrier import relaxed_log_barrier


@dataclass(frozen=True)
class PrintHeightMap:
    """Height of the printed structure on a regular grid.

    Attributes
    ----------
    origin_xy : ndarray, shape (2,)
        World position of cell ``[0, 0]``'s centre, m.
    cell_m : float
        Cell size, m.
    heights : ndarray, shape (nx, ny)
        Top of the material at each cell centre, m (0: floor).
    """

    origin_xy: np.ndarray
    cell_m: float
    heights: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "origin_xy", np.ascontiguousarray(self.origin_xy, dtype=np.float64).reshape(2))
        object.__setattr__(self, "heights", np.ascontiguousarray(self.heights, dtype=np.float64))
        if self.heights.ndim != 2 or min(self.heights.shape) < 2:
            raise ValueError(f"heights must have shape (nx >= 2, ny >= 2), got {self.heights.shape}")
        if not self.cell_m > 0:
            raise ValueError(f"cell_m must be positive, got {self.cell_m}")

    def sample(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Bilinear height and its gradient at world points, each shape as ``x``; held at the edge
        value (and flat) outside the grid."""
        nx, ny = self.heights.shape
        rx = (np.asarray(x, dtype=np.float64) - self.origin_xy[0]) / self.cell_m
        ry = (np.asarray(y, dtype=np.float64) - self.origin_xy[1]) / self.cell_m
        fx, fy = np.clip(rx, 0.0, nx - 1.0), np.clip(ry, 0.0, ny - 1.0)
        i = np.minimum(fx.astype(np.int64), nx - 2)
        j = np.minimum(fy.astype(np.int64), ny - 2)
        tx, ty = fx - i, fy - j
        H = self.heights
        h00, h10, h01, h11 = H[i, j], H[i + 1, j], H[i, j + 1], H[i + 1, j + 1]
        h = (1 - tx) * ((1 - ty) * h00 + ty * h01) + tx * ((1 - ty) * h10 + ty * h11)
        hx = np.where((rx > 0) & (rx < nx - 1.0), ((1 - ty) * (h10 - h00) + ty * (h11 - h01)) / self.cell_m, 0.0)
        hy = np.where((ry > 0) & (ry < ny - 1.0), ((1 - tx) * (h01 - h00) + tx * (h11 - h10)) / self.cell_m, 0.0)
        return h, hx, hy


def clipped_barrier(z: np.ndarray, mu: float, delta: float, activation: float):
    """``f``, ``f'``, ``f''`` of the module docstring, elementwise (``activation > delta``)."""
    B, dB, ddB = relaxed_log_barrier(z, mu, delta)
    Ba, dBa = -mu * np.log(activation), -mu / activation
    on = np.asarray(z) < activation
    return (np.where(on, B - Ba - dBa * (z - activation), 0.0), np.where(on, dB - dBa, 0.0),
            np.where(on, ddB, 0.0))


def clearance_terms(T: np.ndarray, J: np.ndarray | None, dts: np.ndarray, heights: PrintHeightMap,
                    clearance_m: float, activation_m: float, mu: float, delta: float,
                    g: np.ndarray | None = None, Q: np.ndarray | None = None) -> tuple[float, float, float]:
    """The clearance term over the horizon; with ``J`` its Gauss-Newton terms added into ``g``, ``Q``.

    Parameters
    ----------
    T : ndarray, shape (N + 1, 4, 4)
        Nozzle poses at the nodes.
    J : ndarray, shape (N + 1, 6, nx), or None
        Their Jacobians (rows ``[v; w]``), for the model.
    dts : ndarray, shape (N,)
    g, Q : ndarray, shapes (N, nx) and (N, nx, nx)
        The cost model's gradient and Hessian of nodes ``1..N``, updated in place.

    Returns
    -------
    total : float
        ``sum_k dt_k f(z_{k+1})``.
    node0 : float
        ``f`` at node 0 (the current state).
    margin0_m : float
        The nozzle's height above the print at node 0, ``p_z - H``, m.
    """
    p = T[:, :3, 3]
    h, hx, hy = heights.sample(p[:, 0], p[:, 1])
    above = p[:, 2] - h
    f, df, ddf = clipped_barrier(above - clearance_m, mu, delta, activation_m)
    if J is not None:
        dz = J[1:, 2, :] - hx[1:, None] * J[1:, 0, :] - hy[1:, None] * J[1:, 1, :]
        w1, w2 = dts * df[1:], dts * ddf[1:]
        g += w1[:, None] * dz
        Q += w2[:, None, None] * (dz[:, :, None] * dz[:, None, :])
    return float(dts @ f[1:]), float(f[0]), float(above[0])
