"""Heat maps of a reachability map: horizontal slices at print heights, and the arm's plane.

Both figures are drawn in the *base* frame (x forward, y left, metres) with the base footprint
outlined, so they read as "where around the robot can it print".
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from armstone.reach.map import ReachabilityMap


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_horizontal_slices(
    rm: ReachabilityMap,
    heights_m: list[float],
    path: str | Path,
    *,
    which: str = "print",
    footprint_xy: np.ndarray | None = None,
    ri_bound: float | None = None,
    dpi: int = 110,
) -> Path:
    """RI in horizontal slices of the map at heights above the floor.

    Parameters
    ----------
    rm : ReachabilityMap
    heights_m : list of float
        Heights above the floor (base frame z), m; each picks the voxel layer containing it.
    path : str or Path
        PNG to write.
    which : {"print", "all"}
    footprint_xy : ndarray, shape (k, 2), optional
        Base footprint polygon (base frame) to outline.
    ri_bound : float, optional
        Draw the ``RI = ri_bound`` contour.
    dpi : int
    """
    plt = _plt()
    n = len(heights_m)
    # constrained layout and one shared y axis: the panels' labels do not run into each other
    fig, axes = plt.subplots(1, n, figsize=(4.2 * n, 4.0), squeeze=False, sharey=True, layout="constrained")
    t = rm.base2arm[:3, 3]
    xs, ys = rm.voxel_centres(0) + t[0], rm.voxel_centres(1) + t[1]
    res = rm.resolution_m
    extent = (xs[0] - res / 2, xs[-1] + res / 2, ys[0] - res / 2, ys[-1] + res / 2)
    im = None
    for ax, h in zip(axes[0], heights_m):
        iz = int(np.floor((h - t[2] - rm.origin_m[2]) / res))
        grid = rm.ri[which][:, :, iz] if 0 <= iz < rm.shape[2] else np.zeros(rm.shape[:2])
        im = ax.imshow(grid.T, origin="lower", extent=extent, vmin=0.0, vmax=1.0, cmap="viridis")
        if ri_bound is not None and grid.max() > ri_bound:
            ax.contour(xs, ys, grid.T, levels=[ri_bound], colors="w", linewidths=0.8)
        if footprint_xy is not None:
            poly = np.vstack([footprint_xy, footprint_xy[:1]])
            ax.plot(poly[:, 0], poly[:, 1], "r-", lw=1.2)
        ax.plot(t[0], t[1], "r+", ms=8)
        ax.set_title(f"RI ({which}) at z = {h * 100:.1f} cm")
        ax.set_xlabel("x base (m)")
        ax.set_aspect("equal")
    axes[0][0].set_ylabel("y base (m)")
    fig.colorbar(im, ax=axes[0].tolist(), shrink=0.8, label="RI")
    path = Path(path)
    fig.savefig(path, dpi=dpi, bbox_inches="tight", pad_inches=0.1)
    plt.close(fig)
    return path


def plot_arm_plane(
    rm: ReachabilityMap,
    path: str | Path,
    *,
    footprint_height_m: float | None = None,
    base_length_m: float | None = None,
    dpi: int = 110,
) -> Path:
    """RI of both sets in the arm's vertical plane (the base's x-z plane through the arm axis).

    Parameters
    ----------
    rm : ReachabilityMap
    path : str or Path
        PNG to write.
    footprint_height_m, base_length_m : float, optional
        Outline the base box (from x = -L/2 to L/2, z = 0 to the height).
    dpi : int
    """
    plt = _plt()
    t = rm.base2arm[:3, 3]
    iy = int(np.floor((0.0 - rm.origin_m[1]) / rm.resolution_m))
    xs, zs = rm.voxel_centres(0) + t[0], rm.voxel_centres(2) + t[2]
    res = rm.resolution_m
    extent = (xs[0] - res / 2, xs[-1] + res / 2, zs[0] - res / 2, zs[-1] + res / 2)
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2), squeeze=False, sharey=True, layout="constrained")
    im = None
    for ax, which in zip(axes[0], ("all", "print")):
        grid = rm.ri[which][:, iy, :]
        im = ax.imshow(grid.T, origin="lower", extent=extent, vmin=0.0, vmax=1.0, cmap="viridis")
        if footprint_height_m is not None and base_length_m is not None:
            L, H = base_length_m / 2, footprint_height_m
            ax.plot([-L, L, L, -L, -L], [0, 0, H, H, 0], "r-", lw=1.2)
        ax.axhline(0.0, color="0.6", lw=0.8)
        ax.set_title(f"RI ({which}) in the arm's plane (y = 0)")
        ax.set_xlabel("x base (m)")
        ax.set_aspect("equal")
    axes[0][0].set_ylabel("z (m)")
    fig.colorbar(im, ax=axes[0].tolist(), shrink=0.8, label="RI")
    path = Path(path)
    fig.savefig(path, dpi=dpi, bbox_inches="tight", pad_inches=0.1)
    plt.close(fig)
    return path
