"""Assemble the report: compare with the paper, draw every figure, write one HTML page.

``build_report`` takes :mod:`armstone.viz.report_data` views (plain arrays) and a directory (or a
function naming where a relative file goes), and writes ``report.html`` and ``fig/*.png``. It reads nothing else, so the same views give the
same bytes. Wall-clock figures (solve and planning times) are apart: ``timings.html`` and
``timings/*.png``; ``report.html`` only names them, so it is the same for the same results.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from armstone.evaluate.paper import MeasuredLayer, check_claims, paper_reference, table1_comparison
from armstone.viz import report_sections as sections
from armstone.viz.report_data import RunView, TaskView, UpstreamView
from armstone.viz.report_html import figure_html, page


@dataclass(frozen=True)
class ReportSettings:
    """Tunables of the report (the report stage's config documents each).

    Attributes
    ----------
    title : str
    dpi : int
    closeup_size_m : float
    closeup_layer : int or None
        0-based; None: the first layer of each run.
    closeup_center_m : tuple of 2 float or None
    disagree_pct : float
    bin_s : float
    """

    title: str
    dpi: int
    closeup_size_m: float
    closeup_layer: int | None
    closeup_center_m: tuple[float, float] | None
    disagree_pct: float
    bin_s: float
    anomaly_factor: float = 2.0


@dataclass
class ReportResult:
    """What was written: the HTML file, the figures (names relative to the page), and counts."""

    html: Path
    figures: list[str]
    metrics: dict[str, float]
    timings_html: Path | None = None


def measured_rows(runs: Sequence[RunView]) -> list[MeasuredLayer]:
    """One :class:`MeasuredLayer` per run and layer (layers from 1), with its simulation's seed."""
    out = []
    for r in runs:
        seeds = {k: c.get("seed") for k, c in zip(r.sim_keys, r.sim_configs)}
        for lv in r.layers.values():
            seed = seeds.get(lv.sim_key) if lv.sim_key is not None else None
            out.append(MeasuredLayer(r.label, lv.number, r.mode, r.localisation, lv.metrics,
                                     int(seed) if isinstance(seed, int) else None))
    return out


def build_report(runs: Sequence[RunView], task: TaskView | None, upstream: Sequence[UpstreamView],
                 out: str | Path | Callable[[str], Path], settings: ReportSettings,
                 report_config: Mapping[str, Any],
                 sim_metrics: Mapping[str, Mapping[str, float]] | None = None,
                 sim_timings: Mapping[str, Mapping[str, float]] | None = None) -> ReportResult:
    """Write ``report.html`` and its PNGs under ``out_dir``.

    Parameters
    ----------
    runs : sequence of RunView
        In the order the report shows them.
    task : TaskView or None
    upstream : sequence of UpstreamView
        Planning artifacts (shown for provenance; their per-layer times are plotted).
    out : path or callable
        A directory, or ``name -> Path`` for each relative file name (``"fig/table1.png"``).
    settings : ReportSettings
    report_config : mapping
        The report's own resolved config, printed in the provenance section.
    sim_metrics : mapping, optional
        Simulation key -> its metrics (joint-limit hits and penetration for the anomalies list, the
        clearance and bead-width section, the faults table).
    sim_timings : mapping, optional
        Simulation key -> its wall-clock timings (the faults table's re-plan times, on timings.html).
    """
    from armstone.viz.report_anomalies import anomalies_section, find_anomalies
    from armstone.viz.report_print_checks import print_checks_section
    from armstone.viz.figures_base import base_paths_figure
    from armstone.viz.figures_closeup import closeup_figure
    from armstone.viz.figures_localisation import ee_error_figure
    from armstone.viz.figures_print import print_figure
    from armstone.viz.figures_table1 import table1_figure
    from armstone.viz.figures_timing import planning_figure, solve_time_figure

    if callable(out):
        path_for = out
    else:
        base = Path(out)

        def path_for(name: str) -> Path:
            p = base / name
            p.parent.mkdir(parents=True, exist_ok=True)
            return p

    class _Figs:
        def __truediv__(self, name: str) -> Path:
            return path_for(f"fig/{name}")

    fig_dir = _Figs()
    ref = paper_reference()
    rows = measured_rows(runs)
    comparison = table1_comparison(rows, ref)
    findings = check_claims(rows, ref)
    keys = {(r.label, lv.number): lv.eval_key for r in runs for lv in r.layers.values()}
    colours = {r.label: r.colour for r in runs}
    figs: list[tuple[str, str]] = []

    def add(result, caption: str, folder: str = "fig") -> None:
        if result is None:
            return
        p, extra = result if isinstance(result, tuple) else (result, "")
        figs.append((f"{folder}/{Path(p).name}", caption + (f"; {extra}." if extra else ".")))

    anomalies = find_anomalies(runs, sim_metrics or {}, settings.anomaly_factor)
    body: list[str] = [anomalies_section(anomalies, settings.anomaly_factor),
                       sections.runs_section(runs, task), sections.findings_section(findings),
                       sections.table1_section(comparison, keys, settings.disagree_pct)]
    disagree_html, n_disagree = sections.disagreements_section(comparison, runs, settings.disagree_pct)
    body.append(disagree_html)
    from armstone.viz.report_faults import fault_rows, faults_section

    faults = fault_rows(runs, sim_metrics or {}, sim_timings)
    body.append(faults_section(faults))

    def figure_block(title: str, start: int, intro: str = "") -> None:
        html = "".join(figure_html(name, c) for name, c in figs[start:])
        if html:
            body.append(f"<h2>{title}</h2>" + (f"<p>{intro}</p>" if intro else "") + html)

    n = len(figs)
    add(table1_figure(comparison, colours, fig_dir / "table1.png", dpi=settings.dpi),
        "Table I per layer: simulated mean (std), ICP and max EE error, the paper's values hollow beside them")
    figure_block("Table I as a figure", n)

    n = len(figs)
    layers = sorted({L for r in runs for L in r.layers})
    task_xy = task if task is not None else None
    for L in layers:
        add(base_paths_figure(L, runs, task_xy, fig_dir / f"base_layer{L}.png", dpi=settings.dpi),
            f"Fig. 6, layer {L + 1}: base reference (dashed), the feasible region around it (green; from "
            "x_ref - r_minus to x_ref + r_plus in x and y), and the base path of each run")
    figure_block("Base paths (Fig. 6)", n)

    n = len(figs)
    bead_w = task.bead_width_m if task is not None else 0.006
    for k, r in enumerate(runs):
        L = settings.closeup_layer if settings.closeup_layer is not None else min(r.layers, default=None)
        if L is None or L not in r.layers:
            continue
        add(closeup_figure(r.layers[L], r.label, r.colour, bead_w, fig_dir / f"closeup_run{k}.png",
                           size_m=settings.closeup_size_m, dpi=settings.dpi, centre=settings.closeup_center_m),
            f"Fig. 7, {r.label}, layer {L + 1}: the executed path as a bead of the task's width, dark red where "
            "the beads of two infill lines overlap, against the reference lines (dashed)")
    figure_block("Close-up of the traced path (Fig. 7)", n)

    n = len(figs)
    has_slam = any(r.localisation == "slam" for r in runs)
    add(ee_error_figure(runs, fig_dir / "ee_error.png", bin_s=settings.bin_s, dpi=settings.dpi,
                        bound_m=float(ref["slam_ee_bound_m"]["value"]) if has_slam else None),
        "Fig. 9: translational EE error over time per run" + (" with the paper's 0.1 m SLAM bound" if has_slam else ""))
    figure_block("End-effector error over time (Fig. 9)", n)

    n = len(figs)
    for k, r in enumerate(runs):
        add(print_figure(r, task, fig_dir / f"print_run{k}.png", dpi=settings.dpi),
            f"Printed result of {r.label}: each layer's deposited bead (the true nozzle path while extruding)")
    figure_block("The printed result (Fig. 8, Fig. 10)", n)
    from armstone.viz.report_view3d import view3d_section

    body.append(view3d_section(runs, task))

    n = len(figs)
    add(solve_time_figure(runs, path_for("timings/solve_time.png"), dpi=settings.dpi),
        "MPC solve wall time and iterations per solve, pooled over layers; wall times depend on the machine "
        "that ran the simulation and on its load at the time", folder="timings")
    add(planning_figure(upstream, path_for("timings/planning.png"), dpi=settings.dpi),
        "Per-layer wall-clock times reported by the planning stages", folder="timings")
    timing_figs = figs[n:]
    figure_block("Planning and solve times", n, sections.timings_note())

    body.append(sections.metrics_section(runs))
    body.append(print_checks_section(runs, sim_metrics or {}))
    body.append(sections.provenance_section(runs, task, upstream, report_config))
    html_path = path_for("report.html")
    html_path.write_text(page(settings.title, body))
    timings_path = path_for("timings.html")
    timings_path.write_text(page(f"{settings.title}: wall-clock times",
                                 ['<p><a href="report.html">Back to the results.</a></p>',
                                  "".join(figure_html(name, c) for name, c in timing_figs),
                                  faults_section(faults, with_timings=True),
                                  sections.timings_section(runs, upstream)]))
    status = [f.status for f in findings]
    metrics = {
        "runs": float(len(runs)),
        "figures": float(len(figs)),
        "claims_hold": float(status.count("holds")),
        "claims_fail": float(status.count("does not hold")),
        "claims_inconclusive": float(status.count("inconclusive")),
        "claims_not_tested": float(status.count("not tested")),
        "paper_disagreements": float(n_disagree),
        "anomalies": float(len(anomalies)),
    }
    if faults:
        metrics["fault_layers"] = float(len(faults))
        metrics["fault_layers_complete"] = float(sum(1 for x in faults if x.get("complete") == 1.0))
    return ReportResult(html=html_path, figures=[p for p, _ in figs], metrics=metrics, timings_html=timings_path)
