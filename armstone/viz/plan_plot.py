"""Top views of a planned layer (like the paper's Fig. 6) and of a spot where planning got stuck.

Plain arrays in, a PNG out (through :func:`armstone.viz.mpl.figure`, byte-stable).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from armstone.viz.mpl import REFERENCE_COLOUR, REGION_COLOUR, figure

_EARLIER = "#c8c8c8"
_LAYER = "#7f7f7f"
_NODES = "#0072B2"
_SHORTCUT = "#E69F00"


def _rectangle(x: float, y: float, yaw: float, length_m: float, width_m: float) -> np.ndarray:
    """Corners (5, 2) of a base footprint at a pose, closed."""
    c, s = np.cos(yaw), np.sin(yaw)
    half = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1], [1, 1]]) * (length_m / 2, width_m / 2)
    return half @ np.array([[c, s], [-s, c]]) + (x, y)


def plot_layer_plan(
    path: str | Path,
    layer: int,
    layer_xyz_m: np.ndarray,
    earlier_xy_m: list[np.ndarray],
    nodes: np.ndarray,
    ref_xyyaw: np.ndarray | None = None,
    region_bounds: tuple[np.ndarray, np.ndarray] | None = None,
    raw_nodes: np.ndarray | None = None,
    footprint_m: tuple[float, float] = (0.8, 0.62),
    footprints: int = 8,
    region_every: int = 30,
    dpi: int = 150,
) -> Path:
    """Fig. 6-like top view of one layer.

    Parameters
    ----------
    path : str or Path
        PNG to write.
    layer : int
        0-based (the title prints it from 1).
    layer_xyz_m : ndarray, shape (n, 3)
        This layer's print path.
    earlier_xy_m : list of ndarray, shape (n_i, 2)
        Earlier layers' paths, drawn underneath.
    nodes : ndarray, shape (k, 4)
        Base path nodes ``x, y, theta, s``.
    ref_xyyaw : ndarray, shape (m, 3), optional
        Time-stamped base reference.
    region_bounds : (ndarray, ndarray), each shape (m, 3), optional
        Feasible region ``(r_minus, r_plus)`` of ``x, y, theta`` at each reference sample, world
        axes (drawn as the band ``x - r_minus_x .. x + r_plus_x``, likewise in ``y``).
    raw_nodes : ndarray, shape (j, 4), optional
        The path before smoothing, dashed.
    footprint_m : (float, float)
        Base footprint length and width, for the outlines drawn along the path.
    footprints : int
        Number of footprint outlines along the path.
    region_every : int
        Draw every n-th region rectangle.
    dpi : int
    """
    from matplotlib.collections import PolyCollection

    path = Path(path)
    with figure(path, 7.0, 4.6, dpi) as (fig, ax):
        for xy in earlier_xy_m:
            ax.plot(xy[:, 0], xy[:, 1], color=_EARLIER, lw=0.4)
        ax.plot(layer_xyz_m[:, 0], layer_xyz_m[:, 1], color=_LAYER, lw=0.4, label=f"print path, layer {layer + 1}")
        track = ref_xyyaw if ref_xyyaw is not None else nodes[:, :3]
        drew_regions = region_bounds is not None and ref_xyyaw is not None
        if drew_regions:
            sel = slice(None, None, max(1, region_every))
            cx, cy = ref_xyyaw[sel, 0], ref_xyyaw[sel, 1]
            lo, hi = region_bounds[0][sel], region_bounds[1][sel]
            x0, x1, y0, y1 = cx - lo[:, 0], cx + hi[:, 0], cy - lo[:, 1], cy + hi[:, 1]
            boxes = np.stack(
                [np.stack([x0, y0], 1), np.stack([x1, y0], 1), np.stack([x1, y1], 1), np.stack([x0, y1], 1)], axis=1
            )
            ax.add_collection(PolyCollection(boxes, facecolor=REGION_COLOUR, edgecolor="none", alpha=0.5,
                                             label=r"region $r_{xy}$"))
        if raw_nodes is not None:
            ax.plot(raw_nodes[:, 0], raw_nodes[:, 1], ls="--", lw=0.8, color=_SHORTCUT, label="TCPP path")
        ax.plot(track[:, 0], track[:, 1], color=REFERENCE_COLOUR, lw=1.0, label="base reference")
        ax.plot(nodes[:, 0], nodes[:, 1], "o", ms=2.5, color=_NODES, label="nodes")
        for i in np.linspace(0, len(track) - 1, max(footprints, 0)).astype(int):
            r = _rectangle(*track[i, :3], *footprint_m)
            ax.plot(r[:, 0], r[:, 1], color=_NODES, lw=0.5, alpha=0.6)
            ax.arrow(track[i, 0], track[i, 1], 0.15 * np.cos(track[i, 2]), 0.15 * np.sin(track[i, 2]),
                     width=0.004, color=_NODES, alpha=0.6, length_includes_head=True)
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        # the title promises only what is drawn (tcpp and smooth have no regions yet)
        ax.set_title(f"Layer {layer + 1}: base path" + (" and feasible region" if drew_regions else ""))
        fig.legend(loc="outside lower center", ncols=3)
    return path


def plot_stuck(
    path: str | Path,
    layer: int,
    s_m: float,
    reason: str,
    point_xyz_m: np.ndarray,
    layer_xyz_m: np.ndarray,
    layer_s_m: np.ndarray,
    earlier_xy_m: list[np.ndarray],
    samples: np.ndarray,
    flags: np.ndarray,
    footprint_m: tuple[float, float] = (0.8, 0.62),
    dpi: int = 150,
    view_m: float = 1.6,
) -> Path:
    """Top view of the spot where a layer got stuck.

    Draws the material printed before the spot (earlier layers, this layer up to ``s_m``), the
    print point, and the sampled base poses coloured by why they fail (``flags``: bit 1 reach,
    bit 2 collision; 0 valid), with a few footprints of the poses that reach.

    Parameters
    ----------
    samples : ndarray, shape (n, 4)
        Base states ``x, y, theta, s`` sampled at ``s_m``.
    flags : ndarray, shape (n,)
    """
    path = Path(path)
    with figure(path, 6.0, 5.0, dpi) as (fig, ax):
        for xy in earlier_xy_m:
            ax.plot(xy[:, 0], xy[:, 1], color="#999999", lw=0.5)
        done = layer_s_m <= s_m
        ax.plot(layer_xyz_m[~done, 0], layer_xyz_m[~done, 1], color=_EARLIER, lw=0.4, ls=":", label="still to print")
        ax.plot(layer_xyz_m[done, 0], layer_xyz_m[done, 1], color="#333333", lw=0.6, label="printed before s")
        groups = (
            ("reach fails", (flags & 1) != 0, "#bbbbbb"),
            ("reaches, on material", ((flags & 1) == 0) & ((flags & 2) != 0), "#D55E00"),
            ("valid", flags == 0, "#009E73"),
        )
        for label, mask, colour in groups:
            if np.any(mask):
                ax.plot(samples[mask, 0], samples[mask, 1], ".", ms=2, color=colour,
                        label=f"{label} ({int(mask.sum())})")
        reach_ok = np.flatnonzero((flags & 1) == 0)
        for i in reach_ok[:: max(1, len(reach_ok) // 6)][:6]:
            r = _rectangle(*samples[i, :3], *footprint_m)
            ax.plot(r[:, 0], r[:, 1], color="#D55E00" if flags[i] else "#009E73", lw=0.6)
        ax.plot([point_xyz_m[0]], [point_xyz_m[1]], "*", ms=12, color="#CC79A7", label="print point")
        ax.set_xlim(point_xyz_m[0] - view_m, point_xyz_m[0] + view_m)
        ax.set_ylim(point_xyz_m[1] - view_m, point_xyz_m[1] + view_m)
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_title(f"Layer {layer + 1} stuck at s = {s_m:.3f} m ({reason})")
        fig.legend(loc="outside lower center", ncols=3, fontsize=7)
    return path


def plot_layer_of_task(path: str | Path, task, L: int, nodes: np.ndarray, ref_xyyaw: np.ndarray | None,
                       region_bounds: tuple[np.ndarray, np.ndarray] | None, raw_nodes: np.ndarray | None,
                       base_size_m: np.ndarray, dpi: int) -> None:
    """:func:`plot_layer_plan` of layer ``L`` of ``task`` (a :class:`armstone.task.PrintTask`) over the
    layers printed before it; ``region_bounds`` is ``(r_minus, r_plus)`` on ``ref_xyyaw`` or None."""
    plot_layer_plan(path, L, task.layers[L].xyz_m, [task.layers[j].xyz_m[:, :2] for j in range(L)], nodes,
                    ref_xyyaw=ref_xyyaw, region_bounds=region_bounds, raw_nodes=raw_nodes,
                    footprint_m=(float(base_size_m[0]), float(base_size_m[1])), dpi=dpi)
