"""Size of a simulate artifact per layer and per simulated second, and what it makes for the bowtie
(issue 16's target: one bowtie simulate artifact under 250 MB; 766 MB at simulate version 6, 355 MB
at version 10: bowtie layer 0 was trace 24.0, log 28.1, commands 16.1, bead 3.5, timings 1.4 MB; at
version 13 it is 48.2 MB: trace 13.0, log 16.8, commands 16.1, bead 2.1, timings 0.20 MB, and the bowtie
241.2 MB scaled from it, 244.8 MB on its five layers; writing times: benchmarks/bench_trace_io.py).

    .venv/bin/python benchmarks/bench_log_size.py [ARTIFACT_DIR] [--simulated-s 8655]

ARTIFACT_DIR defaults to the newest simulate artifact of ``./.armstone`` (run smoke first:
``armstone pipeline run pipelines/smoke.yaml --until simulate``). It prints each layer's files (MB)
and simulated seconds; then each file kind's bytes summed over the layers and divided by the
simulated seconds the artifact holds (its layers' trace length); ``--simulated-s`` scales that to
another run (the bowtie's five layers: 8,655 s). A last line scales only what grows with time and
counts each log's once-written topics (the arm's meshes, the reference paths, earlier beads) once a
layer, ``--layers`` of them. Sizes are deterministic: no load caveat.
"""

from __future__ import annotations

import argparse
import json
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def newest_simulate(store: Path, holding: str = "") -> Path:
    """The newest simulate artifact's folder in ``store`` (one whose folder holds ``holding``, if given)."""
    found = []
    for manifest in (store / "artifacts").glob("*/manifest.json"):
        try:
            m = json.loads(manifest.read_text())
        except (OSError, ValueError):
            continue
        if m.get("stage") == "simulate" and (not holding or (manifest.parent / holding).exists()):
            found.append((manifest.stat().st_mtime, manifest.parent))
    if not found:
        raise SystemExit(f"no simulate artifact in {store}: run `armstone pipeline run smoke --until simulate`")
    return max(found)[1]


#: Topics a layer's log writes once, whatever the layer's length: the URDF, the arm's meshes, the
#: reference paths and the earlier layers' beads (about 1.2 MB a smoke layer, most of it the meshes).
ONCE = ("/robot_description", "/scene/robot", "/scene/reference", "/scene/earlier_beads")


def _once_bytes(mcap_path: Path) -> int:
    """Bytes of a log's once-written topics, each topic's messages zstd-compressed together (level 3,
    the writer's): what the log holds that does not grow with simulated time."""
    import zstandard
    from mcap.reader import make_reader

    blobs: dict[str, list[bytes]] = defaultdict(list)
    with mcap_path.open("rb") as f:
        for _, channel, message in make_reader(f).iter_messages(topics=list(ONCE)):
            blobs[channel.topic].append(message.data)
    c = zstandard.ZstdCompressor(level=3)
    return sum(len(c.compress(b"".join(v))) for v in blobs.values())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("artifact", nargs="?", type=Path)
    ap.add_argument("--simulated-s", type=float, default=8655.0, help="simulated seconds to scale to (bowtie: 8655)")
    ap.add_argument("--layers", type=int, default=5, help="layers of the run scaled to (bowtie: 5)")
    args = ap.parse_args()
    art = args.artifact or newest_simulate(ROOT / ".armstone")
    from armstone.sim.trace import SimTrace

    simulated = 0.0
    sizes: dict[str, int] = defaultdict(int)
    rows = []
    for layer in sorted(art.glob("layer*/"), key=lambda p: int(p.name[5:]) if p.name[5:].isdigit() else -1):
        dur = SimTrace.load(layer / "trace.npz").duration_s
        simulated += dur
        files = {f.name: f.stat().st_size for f in layer.iterdir() if f.is_file()}
        for name, b in files.items():
            sizes[name] += b
        rows.append((layer.name, dur, files))
    total = sum(sizes.values())
    print(f"{art.name[:12]}: {simulated:.1f} simulated s, {total / 1e6:.2f} MB")
    names = sorted(sizes, key=lambda n: -sizes[n])
    print(f"  {'layer':8s} {'sim s':>8s} " + " ".join(f"{n:>13s}" for n in names) + f" {'all, MB':>9s}")
    for name, dur, files in rows:
        print(f"  {name:8s} {dur:8.1f} " + " ".join(f"{files.get(n, 0) / 1e6:13.2f}" for n in names)
              + f" {sum(files.values()) / 1e6:9.2f}")
    print(f"  {'file':14s} {'kB per sim s':>12s} {'at ' + format(args.simulated_s, '.0f') + ' s, MB':>16s}")
    for name, b in sorted(sizes.items(), key=lambda kv: -kv[1]):
        print(f"  {name:14s} {b / simulated / 1e3:12.2f} {b / simulated * args.simulated_s / 1e6:16.1f}")
    print(f"  {'all':14s} {total / simulated / 1e3:12.2f} {total / simulated * args.simulated_s / 1e6:16.1f}"
          "   (target < 250 MB for the bowtie)")
    # A layer's one-off messages do not grow with its length: scaling them by simulated time
    # overstates a run of longer layers (smoke's 272 s layers against the bowtie's 1,731 s).
    once = sum(_once_bytes(art / name / "log.mcap") for name, _, files in rows if "log.mcap" in files)
    per_layer = once / len(rows)
    est = (total - once) / simulated * args.simulated_s + per_layer * args.layers
    print(f"  the logs' once-written topics ({', '.join(ONCE)}): {per_layer / 1e6:.2f} MB a layer; "
          f"{args.layers} layers of {args.simulated_s:.0f} s in all, the rest scaled by time: {est / 1e6:.1f} MB"
          "   (target < 250 MB for the bowtie)")


if __name__ == "__main__":
    main()
