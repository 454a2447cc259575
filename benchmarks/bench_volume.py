"""Printed-volume speed and accuracy: the planner's footprint map over the paper's bowtie.

    python benchmarks/bench_volume.py [--repeats 3] [--poses 200000] [--exact 1500]

Prints medians over ``--repeats`` runs of: building the footprint map of the five-layer bowtie
(Armstone's 0.8 m x 0.62 m base) at two resolutions, vectorised queries (poses per second),
scalar queries (microseconds per call, OMPL's per-state path), the exact clearance (per pose),
and, against brute force (shapely: the exact rectangle against every bead segment's polygon) on
random poses near the print, the rate of false "collides" answers and of false "free" answers
(which must be 0). Also the slice stage's pieces: building the task, the mesh export.
Timings on a shared machine are noisy: read the medians, not single runs.
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import numpy as np


def _median_time(fn, repeats: int) -> tuple[float, object]:
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--poses", type=int, default=200_000)
    ap.add_argument("--exact", type=int, default=1500, help="poses checked against brute force")
    args = ap.parse_args()

    from armstone.task import PrintedVolume, bowtie_task, order
    from armstone.task.footprint import FootprintMap, exact_first_order
    from armstone.task.mesh_export import volume_mesh

    length, width = 0.8, 0.62
    t_task, task = _median_time(lambda: bowtie_task(), args.repeats)
    volume = PrintedVolume.from_task(task)
    print(f"bowtie task (5 layers, {task.length_m:.2f} m, {sum(l.n for l in task.layers)} samples): "
          f"build {t_task:.2f} s")
    t_mesh, mesh = _median_time(lambda: volume_mesh(volume), args.repeats)
    print(f"volume mesh (5 bodies, {mesh.n_faces} triangles): {t_mesh:.2f} s")

    rng = np.random.default_rng(0)
    (x0, y0), (x1, y1) = volume.bounds_xy()
    n = args.poses
    x = rng.uniform(x0 - 0.6, x1 + 0.6, n)
    y = rng.uniform(y0 - 0.6, y1 + 0.6, n)
    yaw = rng.uniform(-math.pi, math.pi, n)
    o = order(rng.integers(0, 5, n), rng.uniform(0, task.layers[0].length_m, n))
    m = args.exact
    exact = exact_first_order(volume, x[:m], y[:m], yaw[:m], length, width)
    hits = exact < o[:m]

    for resolution, bins in ((0.01, 90), (0.02, 45)):
        t_build, fm = _median_time(
            lambda: FootprintMap.build(volume, length, width, resolution_m=resolution, margin_m=1.0, yaw_bins=bins),
            args.repeats,
        )
        t_vec, first = _median_time(lambda: fm.first_order(x, y, yaw), args.repeats)
        k = 20_000
        xs, ys, ws = x[:k].tolist(), y[:k].tolist(), yaw[:k].tolist()
        scalar = fm.first_order_scalar

        def loop() -> None:
            for a, b, c in zip(xs, ys, ws):
                scalar(a, b, c)

        t_sca, _ = _median_time(loop, args.repeats)
        kc = 300
        t_cl, _ = _median_time(lambda: fm.clearance(x[:kc], y[:kc], yaw[:kc], o[:kc]), 1)
        mc = fm.collides(x[:m], y[:m], yaw[:m], o[:m])
        false_free = int(np.sum(~mc & hits))
        false_hit = mc & ~hits
        rate = false_hit.sum() / max(1, (~hits).sum())
        near = fm.clearance(x[:m][false_hit], y[:m][false_hit], yaw[:m][false_hit], o[:m][false_hit]) if false_hit.any() else np.zeros(1)
        print(
            f"footprint map {resolution * 100:.0f} cm, {bins} yaw bins: build {t_build:.2f} s, "
            f"{fm.nbytes / 1e6:.0f} MB; vectorised {n / t_vec / 1e6:.1f} M poses/s; "
            f"scalar {t_sca / k * 1e6:.2f} us/call; clearance {t_cl / kc * 1e3:.1f} ms/pose"
        )
        print(
            f"   vs brute force on {m} poses ({hits.mean() * 100:.0f} % colliding): false free {false_free}, "
            f"false collides {rate * 100:.1f} % of the free ones, their clearance median "
            f"{np.median(near) * 1000:.1f} mm, max {near.max() * 1000:.1f} mm (bound {fm.slack_m * 1000:.0f} mm)"
        )
        assert np.array_equal(first[:m] <= exact, np.ones(m, bool)), "not conservative"


if __name__ == "__main__":
    main()
