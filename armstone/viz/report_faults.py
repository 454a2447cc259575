"""The report's table of faults mid-print (issue 18): one row per faulted layer of a run.

Columns: the fault (kind and onset, from the simulation's config), how long until it was detected,
the re-plan's wall time, the seam (where printing resumed, ``s``), the mean nozzle error over
5 s of extrusion before the stop and after the resume, the share of the layer's path covered, the
share of extrusion with the base out of its region, and whether the layer completed. The re-plan
time is wall-clock: report.html points to timings.html, which shows it (report.html stays the same
for the same results).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from armstone.viz.report_data import RunView
from armstone.viz.report_html import esc, fmt, table


def fault_rows(runs: Sequence[RunView], sim_metrics: Mapping[str, Mapping[str, float]],
               sim_timings: Mapping[str, Mapping[str, float]] | None = None) -> list[dict[str, Any]]:
    """The table's rows as data: each layer of each run whose simulation injected faults."""
    rows = []
    for r in runs:
        for sim_key, cfg in zip(r.sim_keys, r.sim_configs):
            events = (cfg.get("faults") or {}).get("events") or [] if isinstance(cfg, dict) else []
            m = sim_metrics.get(sim_key, {})
            tim = (sim_timings or {}).get(sim_key, {})
            for L in sorted({int(e.get("layer", 0)) for e in events}):
                if L not in r.layers or f"layer{L}.faults" not in m:
                    continue
                ev = r.layers[L].metrics
                kinds = ", ".join(f"{e.get('kind')} at {float(e.get('t_s', 0.0)):.0f} s" for e in events
                                  if int(e.get("layer", 0)) == L)
                g = lambda k: m.get(f"layer{L}.{k}")  # noqa: E731
                rows.append({
                    "run": r.label, "layer": L, "fault": kinds, "detected_after_s": g("detected_after_s"),
                    "replan_s": tim.get(f"layer{L}.replan_time_s"), "seam_s_m": g("seam_s_m"),
                    "ee_before_mm": g("ee_before_mm"), "ee_after_mm": g("ee_after_mm"),
                    "recoveries": g("recoveries"), "s_covered_share": ev.get("s_covered_share"),
                    "extruding_outside_region_share": g("extruding_outside_region_share"),
                    "complete": ev.get("complete"),
                })
    return rows


def faults_section(rows: Sequence[Mapping[str, Any]], with_timings: bool = False) -> str:
    """The HTML section (empty without rows); ``with_timings``: show the re-plan wall times."""
    if not rows:
        return ""
    body = []
    for x in rows:
        done = x.get("complete") == 1.0
        body.append([esc(x["run"]), str(int(x["layer"]) + 1), esc(x["fault"]), fmt(x["detected_after_s"]),
                     fmt(x["replan_s"], 3) if with_timings else '<a href="timings.html">timings</a>',
                     fmt(x["seam_s_m"], 3), fmt(x["ee_before_mm"]), fmt(x["ee_after_mm"]), fmt(x["recoveries"], 0),
                     fmt(x["s_covered_share"], 3), fmt(x["extruding_outside_region_share"], 3),
                     f'<span class="status-{"holds" if done else "does-not-hold"}">{"yes" if done else "no"}</span>'])
    note = ("<p>Each fault was injected into the layer, detected (extrusion stops at that tick), and the layer "
            "recovered: held until the fault cleared, re-planned from where the robot stood (TCPP, smoothing, "
            "regions), and resumed at the last well-printed s less the overlap (the seam). EE error: mean over 5 s "
            "of extrusion before the stop and after the resume.</p>")
    return ("<h2>Faults mid-print</h2>" + note
            + table(["run", "layer", "fault", "detected after (s)", "re-plan (s, wall)", "seam s (m)",
                     "EE before (mm)", "EE after (mm)", "recoveries", "s covered", "extruding out of region",
                     "completed"], body, left=3))
