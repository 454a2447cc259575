"""Every extruder flow's bead width on one run's simulated traces, with the layer's print clearance.

    .venv/bin/python scripts/bead_widths.py RUN_DIR [SIMULATE_STAGE] [--task TASK_STAGE] [--store STORE]

RUN_DIR is a pipeline run's folder (``runs/<pipeline>/<id>``); SIMULATE_STAGE (default ``simulate``)
and TASK_STAGE (default ``task``) name its stages; STORE is the artifact store (default: the
``.armstone`` folder beside ``runs``). The extruder (armstone/sim/extrusion.py) does not move the
robot, so each flow's bead is computed from the same traces, with the extruder's default settings
and the flow changed: ``fixed``, ``coupled`` (measured speed), ``coupled_plan`` (the MPC's planned
speed, recorded in the trace from simulate version 10) and ``coupled_ideal`` (the true future
speed, an oracle). Per layer it prints the simulation's ``print_penetration_max_mm`` and
``print_clearance_min_mm`` (its metrics) and each flow's bead-width mean and std (mm), the std
against the fixed flow's, and the shares more than 20 % under and over the design width.
"""

from __future__ import annotations

import json
import sys
from dataclasses import replace
from pathlib import Path

FLOWS = ("fixed", "coupled", "coupled_plan", "coupled_ideal")


def _args(argv: list[str]) -> tuple[Path, str, str, Path | None]:
    pos, opts = [], {}
    it = iter(argv)
    for a in it:
        if a in ("--task", "--store"):
            opts[a] = next(it, None)
            if opts[a] is None:
                raise SystemExit(f"{a} needs a value")
        else:
            pos.append(a)
    if not 1 <= len(pos) <= 2:
        raise SystemExit(__doc__)
    store = Path(opts["--store"]) if "--store" in opts else None
    return Path(pos[0]), pos[1] if len(pos) == 2 else "simulate", opts.get("--task", "task"), store


def main(argv: list[str]) -> int:
    run, sim_stage, task_stage, store = _args(argv)
    status = run / "status.json"
    if not status.is_file():
        print(f"{run}: no status.json: give a pipeline run's folder (runs/<pipeline>/<id>)", file=sys.stderr)
        return 2
    keys = json.loads(status.read_text())["keys"]
    for stage in (sim_stage, task_stage):
        if stage not in keys:
            print(f"{run}: no stage {stage!r} (stages: {', '.join(sorted(keys))})", file=sys.stderr)
            return 2
    store = store or run.parents[2] / ".armstone"
    sim_dir, task_dir = (store / "artifacts" / keys[s] for s in (sim_stage, task_stage))

    from armstone.io.artifact_files import layers_in
    from armstone.sim.extruder_settings import ExtruderSettings
    from armstone.sim.extrusion import bead_width_metrics
    from armstone.sim.trace import SimTrace
    from armstone.task import PrintTask

    task = PrintTask.load(task_dir / PrintTask.FILE)
    manifest = sim_dir / "manifest.json"
    metrics = json.loads(manifest.read_text()).get("metrics", {}) if manifest.is_file() else {}
    base = ExtruderSettings()
    print(f"{sim_dir}: extruder tau {base.tau_s} s, dead time {base.delay_s} s, bins {base.bin_m * 1e3} mm; "
          f"design width {task.bead_width_m * 1e3:.2f} mm, speed {task.speed_mps * 1e3:.1f} mm/s")
    for L in layers_in(sim_dir, SimTrace.FILE):
        tr = SimTrace.load_layer(sim_dir, L)
        pen = [v for k, v in metrics.items() if k.startswith(f"layer{L}.") and k.endswith("print_penetration_max_mm")]
        clr = [v for k, v in metrics.items() if k.startswith(f"layer{L}.") and k.endswith("print_clearance_min_mm")]
        print(f"layer{L}: {tr.duration_s:.0f} s, {tr.meta.get('status')}; print_penetration_max_mm "
              f"{pen[0] if pen else 'n/a'}, print_clearance_min_mm {clr[0] if clr else 'n/a'}")
        fixed_std = None
        for flow in FLOWS:
            try:
                m = bead_width_metrics(tr, replace(base, flow=flow), task.bead_width_m, task.layer_height_m,
                                       task.speed_mps)
            except ValueError as exc:
                print(f"  {flow:14s} -: {exc}")
                continue
            std = m["bead_width_std_mm"]
            fixed_std = std if flow == "fixed" else fixed_std
            rel = f"{std / fixed_std - 1:+.0%}" if fixed_std else ""
            print(f"  {flow:14s} mean {m['bead_width_mean_mm']:.3f}  std {std:.3f} mm {rel:>6s}  "
                  f"under {m['bead_under_share']:.1%}  over {m['bead_over_share']:.1%}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
