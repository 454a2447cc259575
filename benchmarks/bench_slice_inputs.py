"""Real inputs to the slice stage: how fast a wrong unit is refused, and what slicing costs.

    python benchmarks/bench_slice_inputs.py [--repeats 5]

Prints medians (wall and CPU seconds, CPU = user + sys of this process or of the child) of:

- refusing the shipped 1.5 m slab (millimetres) read with ``unit: m``, through the command line,
  start-up included (the issue's target: under 5 s; before, it sliced for over 600 s);
- the same refusal in-process (``build_task``), which is the check itself;
- slicing the slab with the defaults, band (cross-hatch) and area fill, in-process, with the
  figures the stage reports (layers, contour displacement, trimmed features, raster lines);
- reading a long G-code file (lines a second).

Timings on a shared machine are noisy: read the medians; compare as ratios in one run.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SLAB = ROOT / "tasks" / "examples" / "slab.stl"


def _child_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def _median(fn, repeats: int) -> tuple[float, float, object]:
    walls, cpus, out = [], [], None
    for _ in range(repeats):
        c0, t0 = time.process_time(), time.perf_counter()
        out = fn()
        walls.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
    return statistics.median(walls), statistics.median(cpus), out


def cli_refusal(tmp: Path, repeats: int) -> None:
    import yaml

    task = tmp / "slab_m.yaml"
    task.write_text(yaml.safe_dump({"name": "slab", "source": {"kind": "mesh", "file": str(SLAB), "unit": "m",
                                                               "pattern": {"kind": "area_fill"}}}))
    pipe = tmp / "pipe.yaml"
    pipe.write_text(yaml.safe_dump({"name": "slab_m", "stages": {"task": {"uses": "slice", "config": str(task)}}}))
    env = {k: v for k, v in os.environ.items() if not k.startswith("ARMSTONE_")}
    walls, cpus, last = [], [], None
    for _ in range(repeats):
        c0, t0 = _child_cpu(), time.perf_counter()
        last = subprocess.run([sys.executable, "-m", "armstone", "pipeline", "run", str(pipe), "--store",
                               str(tmp / "store"), "--runs-dir", str(tmp / "runs"), "-q"], env=env, text=True,
                              capture_output=True)
        walls.append(time.perf_counter() - t0)
        cpus.append(_child_cpu() - c0)
    print(f"wrong unit through the CLI (exit {last.returncode}): wall {statistics.median(walls):.2f} s, "
          f"cpu {statistics.median(cpus):.2f} s (median of {repeats})")
    print(f"    {last.stderr.strip()[:160]}...")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()

    from armstone.errors import InputError
    from armstone.stages.slice import SliceConfig, build_task

    with tempfile.TemporaryDirectory() as d:
        cli_refusal(Path(d), args.repeats)

    def refuse() -> str:
        cfg = SliceConfig.model_validate({"name": "s", "source": {"kind": "mesh", "file": str(SLAB), "unit": "m",
                                                                  "pattern": {"kind": "area_fill"}}})
        try:
            build_task(cfg)
        except InputError as exc:
            return exc.message
        return "accepted"

    wall, cpu, _ = _median(refuse, args.repeats)
    print(f"wrong unit in-process (the check itself): wall {wall * 1e3:.2f} ms, cpu {cpu * 1e3:.2f} ms")

    for kind in ("cross_hatch", "area_fill"):
        cfg = SliceConfig.model_validate({"name": "s", "source": {"kind": "mesh", "file": str(SLAB), "unit": "mm",
                                                                  "pattern": {"kind": kind}}})
        wall, cpu, task = _median(lambda: build_task(cfg), max(1, args.repeats // 2))
        m = task.meta["metrics"]
        extra = (f"trimmed features {m['band.trimmed_features']:.0f}, reduced corners {m['fillets.reduced_corners']:.0f}"
                 if kind != "area_fill" else f"raster lines {m['fill.raster_lines']:.0f}, chains {m['fill.chains']:.0f}")
        print(f"slab, {kind} with the defaults: {task.n_layers} layers, {task.length_m:.0f} m, contour moved "
              f"<= {m['contour.displacement_max_m'] * 1e3:.2f} mm (bound {m['contour.tolerance_m'] * 1e3:.1f} mm), "
              f"{extra}: wall {wall:.2f} s, cpu {cpu:.2f} s")

    from armstone.task.gcode import parse_gcode

    text = (ROOT / "tasks" / "examples" / "rounded_wall.prusaslicer.gcode").read_text()
    head, body = text.split(";LAYER_CHANGE", 1)
    body, tail = body.rsplit("M107", 1)
    big = head + "".join(";LAYER_CHANGE" + body.replace(";Z:6", f";Z:{6 * (k + 1)}") for k in range(200)) + "M107" + tail
    n = big.count("\n")
    wall, cpu, prog = _median(lambda: parse_gcode(big, "big.gcode"), max(1, args.repeats // 2))
    print(f"G-code: {n} lines, {len(prog.layers)} layers: wall {wall:.2f} s, cpu {cpu:.2f} s "
          f"({n / cpu / 1e3:.0f} k lines per cpu second)")


if __name__ == "__main__":
    main()
