"""Planning and solve-time figures: how long the controller's solves took, and the planner's times."""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from armstone.viz.mpl import CYCLE, figure
from armstone.viz.report_data import RunView, UpstreamView


def solve_time_figure(runs: Sequence[RunView], path: str | Path, *, dpi: int) -> Path | None:
    """Distribution of MPC solve wall times and iterations per run (all layers pooled).

    The dashed line is the period at which that run's solves were made (its real-time budget);
    solve times are wall times on the machine that ran the simulation. Counts are on a log scale,
    so the rare slow solves show.
    """
    have = [r for r in runs if any(lv.solve_time_s.size for lv in r.layers.values())]
    if not have:
        return None
    with figure(path, 7.0, 3.0, dpi, nrows=1, ncols=2) as (fig, (ax_t, ax_i)):
        all_ms = np.concatenate([1e3 * lv.solve_time_s for r in have for lv in r.layers.values()])
        all_ms = all_ms[np.isfinite(all_ms)]
        hi = float(np.percentile(all_ms, 99.5)) if all_ms.size else 1.0
        bins = np.linspace(0.0, max(hi, 1e-3) * 1.05, 60)
        max_it = max(int(lv.iterations.max()) for r in have for lv in r.layers.values() if lv.iterations.size)
        for run in have:
            ms = np.concatenate([1e3 * lv.solve_time_s for lv in run.layers.values()])
            ms = ms[np.isfinite(ms)]
            it = np.concatenate([lv.iterations for lv in run.layers.values()])
            ax_t.hist(np.clip(ms, 0, bins[-1]), bins=bins, histtype="step", color=run.colour, label=run.label)
            ax_i.hist(it, bins=np.arange(-0.5, max_it + 1.5), histtype="step", color=run.colour, label=run.label)
            rate = run.summary.get("solve_rate_hz")
            if rate is None:
                rates = [lv.metrics.get("solve_rate_hz") for lv in run.layers.values()]
                rates = [x for x in rates if x is not None and np.isfinite(x)]
                rate = float(np.mean(rates)) if rates else None
            if rate:
                ax_t.axvline(1e3 / rate, color=run.colour, ls="--", lw=0.8)
        ax_t.set_xlabel("solve wall time (ms); dashed: solve period")
        ax_t.set_ylabel("solves (log scale)")
        ax_t.set_yscale("log")
        ax_i.set_yscale("log")
        ax_t.set_title("MPC solve time")
        ax_t.legend(loc="upper right")
        ax_i.set_xlabel("iterations per solve")
        ax_i.set_title("Iterations")
    return Path(path)


_LAYER_TIME = re.compile(r"^layer(\d+)\.(.+_s)$")


def planning_figure(upstream: Sequence[UpstreamView], path: str | Path, *, dpi: int) -> Path | None:
    """Per-layer wall-clock times the planning stages report (timings named ``layer<L>.<name>_s``)."""
    series: dict[str, dict[int, float]] = {}
    for up in upstream:
        for name, value in sorted(up.timings.items()):
            m = _LAYER_TIME.match(name)
            if m and value is not None and np.isfinite(value):
                series.setdefault(f"{up.stage}: {m.group(2)}", {})[int(m.group(1))] = float(value)
    if not series:
        return None
    layers = sorted({L for s in series.values() for L in s})
    names = sorted(series)
    width = 0.8 / len(names)
    with figure(path, 7.0, 3.0, dpi) as (fig, ax):
        for k, name in enumerate(names):
            xs = [L + 1 + (k - (len(names) - 1) / 2) * width for L in layers if L in series[name]]
            ys = [series[name][L] for L in layers if L in series[name]]
            ax.bar(xs, ys, width=width, color=CYCLE[k % len(CYCLE)], label=name)
        ax.set_xticks([L + 1 for L in layers])
        ax.set_xlabel("layer")
        ax.set_ylabel("time (s)")
        ax.set_title("Planning times per layer (as the planning stages report them)")
        ax.legend(loc="upper right", fontsize=7)
    return Path(path)
