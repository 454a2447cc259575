"""Size of a simulate artifact per simulated second, and what it makes for the bowtie (issue 16's
target: one bowtie simulate artifact under 250 MB; 766 MB before).

    .venv/bin/python benchmarks/bench_log_size.py [ARTIFACT_DIR] [--simulated-s 8655]

ARTIFACT_DIR defaults to the newest simulate artifact of ``./.armstone`` (run smoke first). Each
file kind's bytes are summed over the layers and divided by the simulated seconds the artifact
holds (its layers' trace length); ``--simulated-s`` scales that to another run (the bowtie's five
layers: 8,655 s). Sizes are deterministic: no load caveat.
"""

from __future__ import annotations

import argparse
import json
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _newest_simulate(store: Path) -> Path:
    found = []
    for manifest in (store / "artifacts").glob("*/manifest.json"):
        try:
            m = json.loads(manifest.read_text())
        except (OSError, ValueError):
            continue
        if m.get("stage") == "simulate":
            found.append((manifest.stat().st_mtime, manifest.parent))
    if not found:
        raise SystemExit(f"no simulate artifact in {store}: run `armstone pipeline run smoke --until simulate`")
    return max(found)[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("artifact", nargs="?", type=Path)
    ap.add_argument("--simulated-s", type=float, default=8655.0, help="simulated seconds to scale to (bowtie: 8655)")
    args = ap.parse_args()
    art = args.artifact or _newest_simulate(ROOT / ".armstone")
    from armstone.sim.trace import SimTrace

    simulated = 0.0
    sizes: dict[str, int] = defaultdict(int)
    for layer in sorted(art.glob("layer*/")):
        simulated += SimTrace.load(layer / "trace.npz").duration_s
        for f in layer.iterdir():
            if f.is_file():
                sizes[f.name] += f.stat().st_size
    total = sum(sizes.values())
    print(f"{art.name[:12]}: {simulated:.1f} simulated s, {total / 1e6:.2f} MB")
    print(f"  {'file':14s} {'kB per sim s':>12s} {'at ' + format(args.simulated_s, '.0f') + ' s, MB':>16s}")
    for name, b in sorted(sizes.items(), key=lambda kv: -kv[1]):
        print(f"  {name:14s} {b / simulated / 1e3:12.2f} {b / simulated * args.simulated_s / 1e6:16.1f}")
    print(f"  {'all':14s} {total / simulated / 1e3:12.2f} {total / simulated * args.simulated_s / 1e6:16.1f}"
          "   (target < 250 MB for the bowtie)")


if __name__ == "__main__":
    main()
