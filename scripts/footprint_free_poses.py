"""Count base poses near a print point whose footprint is off earlier material, rectangle vs perimeter.

    .venv/bin/python scripts/footprint_free_poses.py TASK_ARTIFACT_DIR LAYER:S [LAYER:S ...]

TASK_ARTIFACT_DIR is a ``slice`` stage's artifact folder (task.npz, volume.npz). For each
``LAYER:S`` (0-based layer, arc length in metres) it draws poses whose arm mount stands 0.2 to
0.65 m from ``p(s)`` (uniform in area, heading uniform; seeded) and prints how many have a footprint
free of material printed before ``(LAYER, S)`` under each check. Collision only: reach is not asked.
Box and mount as configs/robot/armstone.yaml with configs/tcpp/paper.yaml's margin (0.95 x 0.77 m,
mount 0.17499 m ahead of the centre); perimeter points 3 cm apart.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

MOUNT_X_M = 0.17499
LENGTH_M, WIDTH_M = 0.8 + 0.15, 0.62 + 0.15
N = 65536


def main(argv: list[str]) -> int:
    if len(argv) < 2:
        print(__doc__, file=sys.stderr)
        return 2
    from armstone.task import PrintedVolume, PrintTask, order
    from armstone.task.footprint import FootprintMap
    from armstone.task.footprint_perimeter import PerimeterFootprint

    folder = Path(argv[0])
    task = PrintTask.load(folder / PrintTask.FILE)
    vol = PrintedVolume.load(folder / PrintedVolume.FILE)
    rect = FootprintMap.build(vol, LENGTH_M, WIDTH_M)
    per = PerimeterFootprint.build(vol, LENGTH_M, WIDTH_M, 0.03, 0.1005)
    rng = np.random.default_rng(0)
    for spot in argv[1:]:
        layer_s, s_s = spot.split(":")
        layer, s = int(layer_s), float(s_s)
        lay = task.layers[layer]
        p = lay.xyz_m[min(np.searchsorted(lay.s_m, s), len(lay.s_m) - 1), :2]
        r = np.sqrt(rng.uniform(0.2**2, 0.65**2, N))
        a = rng.uniform(0, 2 * math.pi, N)
        yaw = rng.uniform(-math.pi, math.pi, N)
        bx = p[0] + r * np.cos(a) - MOUNT_X_M * np.cos(yaw)
        by = p[1] + r * np.sin(a) - MOUNT_X_M * np.sin(yaw)
        o = order(layer, s)
        n_rect = int(np.sum(~rect.collides(bx, by, yaw, o)))
        n_per = int(np.sum(~per.collides(bx, by, yaw, o)))
        print(f"layer {layer} s = {s} m: footprint free for {n_rect} of {N} poses (rectangle), {n_per} (perimeter)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
