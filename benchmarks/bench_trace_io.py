"""Writing and reading a simulated layer's trace, bead and timings files: size, CPU and wall time
(issue 16: the simulate stage writes its layers' files in its main process, serially).

    .venv/bin/python benchmarks/bench_trace_io.py [LAYER_DIR] [--repeat 3]

LAYER_DIR is a simulate artifact's ``layer<L>`` folder (its ``trace.npz``, ``timings.npz`` and
``bead.npz``); it defaults to layer 0 of the newest simulate artifact of ``./.armstone`` (run smoke
first: ``armstone pipeline run pipelines/smoke.yaml --until simulate``). The trace is read with
:meth:`SimTrace.load` and written again in this version's format (trace/7: grid steps as int32
differences, deflated at level 1) and, to compare, as format /6 wrote it (the float32 values in LZMA
members) and as /7 deflated at level 6; the bead's and timings' arrays with LZMA and with deflate at
level 1. Each line gives the file's size and the median CPU and wall seconds to write it and to read
it back over ``--repeat`` runs (2 shared cores: wall times vary with load, CPU times less). The trace
read back from /7 is checked against /6 bit for bit (every float32 field) and the run stops if not.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
from bench_log_size import newest_simulate  # beside this file: run as a script

ROOT = Path(__file__).resolve().parents[1]


def _timed(fn: Callable[[], object], repeat: int) -> tuple[float, float]:
    """Median CPU and wall seconds of ``fn()``."""
    cpu, wall = [], []
    for _ in range(repeat):
        c, w = time.process_time(), time.perf_counter()
        fn()
        cpu.append(time.process_time() - c)
        wall.append(time.perf_counter() - w)
    return statistics.median(cpu), statistics.median(wall)


def _row(label: str, path: Path, write: Callable[[], object], read: Callable[[], object], repeat: int) -> None:
    wc, ww = _timed(write, repeat)
    rc, rw = _timed(read, repeat)
    print(f"  {label:34s} {path.stat().st_size / 1e6:8.3f} {wc:9.2f} {ww:9.2f} {rc:9.2f} {rw:9.2f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("layer_dir", nargs="?", type=Path)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    from armstone.io.artifact_files import open_npz, save_npz_deflate, save_npz_lzma
    from armstone.sim.trace import FLOAT32, SimTrace

    src = args.layer_dir or newest_simulate(ROOT / ".armstone", "layer0/trace.npz") / "layer0"
    timings_src = src / SimTrace.TIMINGS_FILE
    tr = SimTrace.load(src / SimTrace.FILE, timings_src if timings_src.is_file() else None)
    print(f"{src}: {len(tr)} ticks ({tr.duration_s:.1f} simulated s), format read "
          f"{str(np.load(src / SimTrace.FILE)['format'])}, {args.repeat} runs each")
    print(f"  {'file':34s} {'MB':>8s} {'write CPU':>9s} {'wall':>9s} {'read CPU':>9s} {'wall':>9s}")
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        p7, p6, p7d6 = out / "trace7.npz", out / "trace6.npz", out / "trace7_d6.npz"
        v6 = {**tr.to_arrays(), "format": np.asarray("armstone.sim.trace/6")}
        _row("trace.npz /7 (steps, deflate 1)", p7, lambda: tr.save(p7), lambda: SimTrace.load(p7), args.repeat)
        _row("trace.npz /7 steps, deflate 6", p7d6, lambda: save_npz_deflate(p7d6, tr.file_arrays(), level=6),
             lambda: SimTrace.load(p7d6), args.repeat)
        _row("trace.npz /6 (floats, LZMA)", p6, lambda: save_npz_lzma(p6, v6), lambda: SimTrace.load(p6), args.repeat)
        a, b = SimTrace.load(p7), SimTrace.load(p6)
        for name in FLOAT32:
            x, y = getattr(a, name).astype(np.float32), getattr(b, name).astype(np.float32)
            if not np.array_equal(x.view(np.uint32), y.view(np.uint32)):
                raise SystemExit(f"trace/7's {name} differs from trace/6's")
        if timings_src.is_file():
            tim = tr.timing_arrays()
            for label, save in (("timings.npz deflate 1", save_npz_deflate), ("timings.npz LZMA", save_npz_lzma)):
                p = out / "timings.npz"
                _row(label, p, lambda: save(p, tim), lambda: open_npz(p, "timings"), args.repeat)
        bead_src = src / "bead.npz"
        if bead_src.is_file():
            bead = dict(open_npz(bead_src, "the bead"))
            for label, save in (("bead.npz LZMA", save_npz_lzma), ("bead.npz deflate 1", save_npz_deflate)):
                p = out / "bead.npz"
                _row(label, p, lambda: save(p, bead), lambda: open_npz(p, "the bead"), args.repeat)
    print("  trace/7 read back equals trace/6 bit for bit (every float32 field)")


if __name__ == "__main__":
    main()
