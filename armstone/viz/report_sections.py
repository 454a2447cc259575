"""The report's text sections: runs, findings, Table I beside the paper, disagreements, metrics, provenance."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from armstone.viz.report_data import RunView, TaskView, UpstreamView
from armstone.viz.report_html import config_block, esc, fmt, short, table

_COLUMNS = (("icp_mm", "ICP"), ("shift_mm", "best time shift"), ("mean_mm", "mean"), ("std_mm", "std"), ("max_mm", "max"))


def runs_section(runs: Sequence[RunView], task: TaskView | None) -> str:
    """What was run: one row per run with its layers, localisation, error sources and status."""
    rows = []
    for r in runs:
        states = sorted({str(lv.status.get("status") or "complete") for lv in r.layers.values()})
        msgs = [f"L{lv.number}: {lv.status.get('message')}" for lv in r.layers.values() if lv.status.get("message")]
        rows.append([
            esc(r.label), esc(r.mode), esc(r.localisation),
            esc(", ".join(str(lv.number) for lv in r.layers.values())),
            esc(", ".join(r.error_sources) or "none recorded"), esc(r.delay),
            esc(", ".join(states) + ("; " + "; ".join(msgs) if msgs else "")),
            " ".join(short(k) for k in r.eval_keys), " ".join(short(k) for k in r.sim_keys) or "-",
        ])
    head = "<h2>Runs</h2>"
    if task is not None:
        head += (f"<p>Task <b>{esc(task.name)}</b> ({len(task.layers)} layers, bead {1e3 * task.bead_width_m:.0f} mm, "
                 f"layer height {1e3 * task.layer_height_m:.0f} mm), artifact {short(task.key)}. "
                 "Layers are numbered from 1, as in the paper.</p>")
    return head + table(["run", "MPC mode", "localisation", "layers", "error sources on", "delay (sensing to acting)",
                         "status", "evaluation", "simulation"], rows, left=8)


def findings_section(findings: Sequence[Any]) -> str:
    """The paper's claims, each with holds / does not hold / not tested and its numbers."""
    items = []
    for f in findings:
        cls = "status-" + f.status.replace(" ", "-")
        items.append(f'<li><span class="{cls}">{esc(f.status)}</span>: {esc(f.text)} '
                     f"<br><small>{esc(f.detail)} Source: {esc(f.source)}</small></li>")
    return "<h2>The paper's findings, checked on this run</h2><ul>" + "".join(items) + "</ul>"


def _diff_cell(row: Mapping[str, Any], col: str, threshold_pct: float) -> tuple[str, str]:
    d = row.get(f"diff_pct_{col}")
    if d is None or d != d:
        return "-", "na"
    return f"{d:+.0f} %", "bad" if abs(d) > threshold_pct else "good"


def table1_section(rows: Sequence[Mapping[str, Any]], keys: Mapping[tuple[str, int], str], threshold_pct: float) -> str:
    """Table I as measured, the paper's value beside each number, and the difference."""
    headers = ["layer", "run", "localisation"]
    for _, name in _COLUMNS:
        headers += [f"{name} (mm)", "paper", "diff"]
    headers.append("evaluation")
    body = []
    for r in rows:
        cells: list[Any] = [f"L{r['layer']}", esc(r["run"]), esc(r["localisation"])]
        for col, _ in _COLUMNS:
            cells += [fmt(r.get(col)), fmt(r.get(f"paper_{col}")), _diff_cell(r, col, threshold_pct)]
        cells.append(short(keys.get((r["run"], r["layer"]))))
        body.append(cells)
    return ("<h2>Table I: end-effector error, simulated beside the paper</h2>"
            "<p>ICP: mean distance after point-to-point ICP of the executed path onto the design "
            "(open3d; started from the closed-form fit of the time-paired samples, nearest-neighbour matches "
            "after that; see <code>armstone.evaluate.icp</code>). Best time shift: the time-matched mean error "
            "after shifting the reference in time by the offset that minimises it (no paper counterpart; a "
            "synchronisation offset shows as a shift error well below the mean). Mean (std) and max: the error "
            "||p_ref(t) - p_true(t)|| at the same instant, over every simulated sample while extruding. "
            "The paper's rows are hardware runs localised by OptiTrack; rows of other localisations have no "
            f"counterpart. Differences beyond &plusmn;{threshold_pct:g} % are shaded red.</p>"
            + table(headers, body, left=3))


def disagreements_section(rows: Sequence[Mapping[str, Any]], runs: Sequence[RunView], threshold_pct: float) -> tuple[str, int]:
    """Every number further from the paper than the threshold, said plainly; and how many."""
    lines = []
    for r in rows:
        for col, name in _COLUMNS:
            d = r.get(f"diff_pct_{col}")
            if d is None or d != d or abs(d) <= threshold_pct:
                continue
            word = "higher" if d > 0 else "lower"
            lines.append(f"L{r['layer']} {r['run']}, {name}: simulated {r[col]:.2f} mm against the paper's "
                         f"{r[f'paper_{col}']:.2f} mm, {abs(d):.0f} % {word}.")
    sources = sorted({s for run in runs for s in run.error_sources})
    html = "<h2>Where the simulation disagrees with the paper</h2>"
    if not any("paper_mean_mm" in r for r in rows):
        return html + "<p>No run of this report has a counterpart in Table I (it holds OptiTrack runs only).</p>", 0
    if lines:
        html += "<ul>" + "".join(f"<li>{esc(x)}</li>" for x in lines) + "</ul>"
    else:
        html += f"<p>Every Table I number is within &plusmn;{threshold_pct:g} % of the paper's.</p>"
    html += ("<p class=\"note\">The simulation reproduces the paper's error sources only as far as they are "
             f"modelled. On in these runs: {esc(', '.join(sources) or 'none recorded in the simulations configs')}. "
             "Anything the hardware had and the model lacks (measurement synchronisation, the real friction, "
             "the real firmware) is a reason for a difference, not a tuning target.</p>")
    return html, len(lines)


_MORE = (
    ("roll_mean_rad", "roll (rad)", 4), ("pitch_mean_rad", "pitch (rad)", 4),
    ("ee_along_mean_mm", "along (mm)", 2), ("ee_cross_mean_mm", "across (mm)", 2),
    ("ee_vertical_mean_mm", "vertical (mm)", 2),
    ("base_dev_mean_m", "base dev mean (m)", 3), ("base_dev_max_m", "base dev max (m)", 3),
    ("base_path_dev_mean_m", "off planned path (m)", 3),
    ("base_lag_turns_mean_m", "lag on turns (m)", 3), ("region_outside_share", "outside region", 3),
    ("region_excess_max_xy_m", "max violation (m)", 3), ("line_spacing_mean_mm", "line spacing (mm)", 2),
    ("line_spacing_min_mm", "min spacing (mm)", 2), ("bead_overlap_share", "beads overlap", 3),
    ("misalign_mean_mm", "layer misreg. (mm)", 2), ("loc_err_max_m", "loc. err max (m)", 3),
    ("s_covered_share", "covered", 3),
)
_TIMINGS = (("solve_time_median_ms", "solve median (ms)", 2), ("solve_time_p95_ms", "solve p95 (ms)", 2),
            ("solve_time_max_ms", "solve max (ms)", 2))


def metrics_section(runs: Sequence[RunView]) -> str:
    """Orientation, base, region, print-quality and localisation numbers per layer."""
    rows = []
    for r in runs:
        for lv in r.layers.values():
            rows.append([f"L{lv.number}", esc(r.label)] + [fmt(lv.metrics.get(k), d) for k, _, d in _MORE]
                        + [short(lv.eval_key)])
    return ("<h2>More measures per layer</h2><p>Roll and pitch: of the nozzle axis, yaw about it ignored. "
            "Along / across / vertical: the time-matched error split along the path (negative: behind), across "
            "it, and in z. Base dev: from the reference pose at the same instant; off planned path: from the "
            "planned base path wherever the base was, as Fig. 6 shows it. Lag on turns: how far the base fell behind its reference where the reference turns "
            "fastest (Fig. 5a). Outside region: share of time the base spent outside its feasible region, "
            "x_ref - r_minus <= x <= x_ref + r_plus per axis (r_minus = r_plus = r for the paper's symmetric region); max violation: how "
            "far outside it the base got in x or y. Line "
            "spacing: between neighbouring infill lines where the design puts them 1 line apart (Fig. 7); beads "
            "overlap: share of those places where the gap is below the bead width. Layer misregistration: how "
            "far a layer's material sits from where it should relative to the layer below (Fig. 10).</p>"
            + table(["layer", "run"] + [h for _, h, _ in _MORE] + ["evaluation"], rows, left=2))


def provenance_section(runs: Sequence[RunView], task: TaskView | None, upstream: Sequence[UpstreamView],
                       report_config: Mapping[str, Any]) -> str:
    """Every artifact behind the numbers, with its full key and resolved config."""
    parts = ["<h2>Provenance: the artifacts and configs behind every number</h2>",
             "<p>Keys are content addresses in the artifact store (<code>armstone</code> prints the same ones). "
             "The configs are the resolved ones the stages ran with.</p>"]
    for r in runs:
        parts.append(f"<h3>{esc(r.label)}</h3>")
        for key, cfg in zip(r.eval_keys, r.eval_configs, strict=False):
            parts.append(config_block(f"evaluate <code>{esc(key)}</code>", cfg))
        for key, cfg in zip(r.sim_keys, r.sim_configs, strict=False):
            parts.append(config_block(f"simulate <code>{esc(key)}</code>", cfg))
    if upstream:
        parts.append("<h3>Upstream</h3>")
        for up in upstream:
            parts.append(config_block(f"{esc(up.stage)} <code>{esc(up.key)}</code>",
                                      {"config": up.config,
                                       "metrics": {k: v for k, v in up.metrics.items() if k not in up.timings}}))
    if task is not None:
        parts.append(f"<p>Task artifact <code>{esc(task.key)}</code>.</p>")
    parts.append(config_block("this report's config", report_config))
    return "".join(parts)


def timings_note() -> str:
    """What the results page says about where the wall-clock numbers are (HTML, no paragraph)."""
    return ("Wall-clock times depend on the machine and its load, so they are kept apart from the results: "
            "the numbers behind these figures (solve times per layer, planning times per stage) are on "
            '<a href="timings.html">timings.html</a>, beside this page.')


def timings_section(runs: Sequence[RunView], upstream: Sequence[UpstreamView]) -> str:
    """The wall-clock numbers: MPC solve times per run and layer, every upstream stage's timings."""
    rows = [[f"L{lv.number}", esc(r.label)] + [fmt(lv.timings.get(k), d) for k, _, d in _TIMINGS] + [short(lv.eval_key)]
            for r in runs for lv in r.layers.values()]
    parts = ["<h2>MPC solve times per layer</h2><p>Wall time of each solve on the machine that ran the "
             "simulation, at the load it had then.</p>",
             table(["layer", "run"] + [h for _, h, _ in _TIMINGS] + ["evaluation"], rows, left=2)]
    timed = [up for up in upstream if up.timings]
    if timed:
        parts.append("<h2>Upstream stages' timings (s)</h2>")
        parts.append(table(["stage", "key", "timing", "value"],
                           [[esc(up.stage), short(up.key), esc(k), fmt(v, 3)] for up in timed
                            for k, v in sorted(up.timings.items())], left=3))
    return "".join(parts)
