"""The clearance of a nozzle and link balls to the print, as a layer's measurement takes it (issue 17).

    python benchmarks/bench_print_clearance.py                 # 20k ticks over 4 layers below
    python benchmarks/bench_print_clearance.py --ticks 173103 --repeats 1   # a bowtie layer's ticks

The print is ``--layers`` layers of 6 mm-wide beads laid as a zigzag infill 6 mm apart over a
1.2 m by 0.4 m bowtie-sized patch, cut into the 1 mm pieces the measurement uses; the nozzle runs
over the top layer 4 mm above it at ``--ticks`` moments (the bowtie has 173,103 a layer; the
default is fewer, as the former way takes minutes for them), printing a
layer of its own. Two ways to take the same figure: ``pruned``, armstone's (each ball's nearest
pieces as a bound, then only the pieces that could be nearer), and ``within cap``, every piece
within the 5 cm cap of every ball (what it did before). Printed: the medians of wall and CPU time
of ``--repeats`` runs each, their ratio, and whether the two agree (they must, to 1e-12 m).
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from armstone.sim.print_clearance import CLEARANCE_CAP_M, BeadCells, _distances_into, signed_clearance
from armstone.task.layer import ORDER_STRIDE

W = H = 0.006  # the bowtie's bead (tasks/bowtie: 6 mm by 6 mm)


def _infill(layers: int) -> BeadCells:
    """Zigzag lines 6 mm apart over 1.2 m x 0.4 m, each layer in 1 mm pieces, in print order."""
    xy, xe, zb, zt, order = [], [], [], [], []
    for L in range(layers):
        ys = np.arange(0.0, 0.4, W)
        x = np.arange(0.0, 1.2, 0.001)
        for i, y in enumerate(ys):
            xs = x if i % 2 == 0 else x[::-1]
            a = np.column_stack([xs[:-1], np.full(len(xs) - 1, y)])
            b = np.column_stack([xs[1:], np.full(len(xs) - 1, y)])
            xy.append(a), xe.append(b)
            zb.append(np.full(len(a), L * H)), zt.append(np.full(len(a), (L + 1) * H))
            order.append(L * ORDER_STRIDE + (i + np.linspace(0, 1, len(a), endpoint=False)) / len(ys))
    return BeadCells(np.concatenate(xy), np.concatenate(xe), np.concatenate(zb), np.concatenate(zt),
                     np.concatenate(order), W / 2)


def _within_cap(cells: BeadCells, p, r, now, cap: float) -> np.ndarray:
    """Every piece within ``cap`` of every ball, a thousand balls at a time (the former measurement)."""
    from scipy.spatial import cKDTree

    out = np.full(len(p), cap)
    mid = 0.5 * (cells.xy + cells.xy_end)
    half = 0.5 * float(np.max(np.linalg.norm(cells.xy_end - cells.xy, axis=1)))
    tree = cKDTree(mid)
    for lo in range(0, len(p), 1024):
        ball = np.arange(lo, min(lo + 1024, len(p)))
        lists = tree.query_ball_point(p[ball, :2], r=cells.radius_m + half + r[ball] + cap)
        lens = np.fromiter((len(x) for x in lists), dtype=np.int64, count=len(lists))
        idx = np.concatenate([np.asarray(x, dtype=np.int64) for x in lists if x])
        _distances_into(cells, idx, np.repeat(ball, lens), p, r, now, out)  # the same distance, every piece
    return np.minimum(out, cap)


def _timed(fn, repeats: int):
    walls, cpus, out = [], [], None
    for _ in range(repeats):
        w, c = time.perf_counter(), time.process_time()
        out = fn()
        walls.append(time.perf_counter() - w)
        cpus.append(time.process_time() - c)
    return statistics.median(walls), statistics.median(cpus), out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ticks", type=int, default=20_000, help="nozzle positions (a bowtie layer has 173,103)")
    ap.add_argument("--layers", type=int, default=4, help="layers below the one printed")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    rng = np.random.default_rng(a.seed)
    cells = _infill(a.layers + 1)
    top = a.layers  # the layer being printed: its pieces count once laid
    u = np.linspace(0.0, 1.0, a.ticks, endpoint=False)
    line = np.floor(u * len(np.arange(0.0, 0.4, W)))
    p = np.column_stack([rng.uniform(0.0, 1.2, a.ticks), line * W + rng.normal(0, 0.001, a.ticks),
                         np.full(a.ticks, (top + 1) * H + 0.004)])
    r = np.zeros(a.ticks)
    now = top * ORDER_STRIDE + u
    print(f"{len(cells):,} pieces in {a.layers + 1} layers, {a.ticks:,} nozzle positions, medians of {a.repeats}")
    w_new, c_new, new = _timed(lambda: signed_clearance(cells, p, r, now), a.repeats)
    w_old, c_old, old = _timed(lambda: _within_cap(cells, p, r, now, CLEARANCE_CAP_M), a.repeats)
    agree = bool(np.allclose(new, old, rtol=0, atol=1e-12))
    print(f"pruned      wall {w_new:8.2f} s  CPU {c_new:8.2f} s  min {new.min() * 1e3:.3f} mm")
    print(f"within cap  wall {w_old:8.2f} s  CPU {c_old:8.2f} s  min {old.min() * 1e3:.3f} mm")
    print(f"ratio pruned / within cap: wall {w_new / w_old:.3f}, CPU {c_new / c_old:.3f}; agree: {agree}")
    if not agree:
        raise SystemExit("the two measurements differ")


if __name__ == "__main__":
    main()
